"""Young's modulus and the other record quantities of an RT-DC dataset
(dclab's ``RTDCBase``)

Settings come, in this order, from the arguments, from
``ds.config["calculation"]`` (dclab's "emodulus ..." keys) and from the
measurement's metadata (setup, imaging) and features (``temp``).
"""
from __future__ import annotations

import pathlib
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from .catalog import default_lut, load_table
from .compute import QUANTITY_TABLE, get_emodulus, get_quantity
from .errors import DatasetError
from .quantities import QUANTITIES
from .table import LookupTable
from .viscosity import (KNOWN_MEDIA, PowerLaw, ViscosityModel,
                        canonical_medium, temperature_problem)

if TYPE_CHECKING:
    import pandas as pd

#: Viscosity model when neither the caller nor the dataset names one
#: (DCscope's default; dclab's ancillary falls back to herold-2017)
DEFAULT_VISC_MODEL = "buyukurganci-2022"


def _config(ds, section: str, key: str):
    try:
        return ds.config[section][key]
    except KeyError:
        return None


def require_features(ds, features=("area_um", "deform")) -> None:
    """Raise :class:`DatasetError` naming the first missing feature"""
    for feat in features:
        if feat not in ds:
            raise DatasetError(f"the measurement has no '{feat}' feature")


def _name(ds) -> str:
    return getattr(ds, "path", None) or getattr(ds, "identifier", "dataset")


def _calculation(ds) -> Any:
    """The dataset's ``[calculation]`` section (empty without one)"""
    return ds.config["calculation"] if "calculation" in ds.config else {}


def is_reservoir(ds) -> bool:
    """Whether `ds` was measured in the reservoir (``[setup] chip
    region``), where no table applies"""
    region = _config(ds, "setup", "chip region")
    return region is not None and str(region).lower() == "reservoir"


def resolve_scene(ds, lut_data=None, channel_width=None, flow_rate=None,
                  px_um=None, default_table=None) -> dict[str, Any]:
    """The table, channel width, flow rate and pixel size of a dataset
    (the keyword arguments of :func:`get_quantity` for a quantity that
    does not depend on the medium)

    The table: `lut_data`, else ``[calculation] emodulus lut``, else
    `default_table` (None: :func:`dclab_hyperlut.default_lut`).

    Raises
    ------
    DatasetError
        For a reservoir measurement, or when a setting is missing from
        both the arguments and the dataset
    """
    name = _name(ds)
    if is_reservoir(ds):
        raise DatasetError(
            f"{name}: reservoir measurement: the Young's modulus is only "
            "defined for channel measurements (as in dclab)!")
    lut_data = (lut_data or _calculation(ds).get("emodulus lut")
                or default_table or default_lut())
    out = {"lut_data": lut_data}
    for key, value, section, meta_key, unit in (
            ("channel_width", channel_width, "setup", "channel width", "µm"),
            ("flow_rate", flow_rate, "setup", "flow rate", "µL/s"),
            ("px_um", px_um, "imaging", "pixel size", "µm")):
        if value is None:
            value = _config(ds, section, meta_key)
        if value is None:
            raise DatasetError(f"{name}: [{section}] '{meta_key}' [{unit}] "
                               "is not in the metadata; give it explicitly!")
        out[key] = value
    return out


def resolve_settings(ds, lut_data=None, medium=None, temperature=None,
                     visc_model=None, channel_width=None, flow_rate=None,
                     px_um=None, default_table=None) -> dict[str, Any]:
    """The keyword arguments of :func:`get_emodulus` for a dataset

    Also returns, under "temperature_source", where the temperature
    came from ("argument", "calculation", "temp feature",
    "setup:temperature" or None for a viscosity given directly).

    Raises
    ------
    DatasetError
        For a reservoir measurement, when something needed is missing
        from both the arguments and the dataset, or for a single
        temperature (argument, ``[calculation]`` or ``[setup]``) that
        is not a number, not finite, at or below absolute zero or in a
        frozen medium (see
        :func:`dclab_hyperlut.viscosity.temperature_problem`); 0.0 °C
        is a temperature. A per-event ``temp`` feature is returned as
        it is: its bad events become NaN in :func:`get_emodulus`, with
        an :class:`~dclab_hyperlut.errors.InvalidTemperatureWarning`
    """
    name = _name(ds)
    out = resolve_scene(ds, lut_data=lut_data, channel_width=channel_width,
                        flow_rate=flow_rate, px_um=px_um,
                        default_table=default_table)
    calc = _calculation(ds)
    if medium is None:
        if calc.get("emodulus viscosity") is not None and \
                str(calc.get("emodulus medium", "other")).lower() == "other":
            medium = float(calc["emodulus viscosity"])
        else:
            medium = calc.get("emodulus medium") or \
                _config(ds, "setup", "medium")
    if medium is None or (isinstance(medium, str)
                          and medium not in KNOWN_MEDIA):
        raise DatasetError(
            f"{name}: medium {medium!r} is unknown: give a known medium "
            f"({', '.join(KNOWN_MEDIA)}), its viscosity in mPa s, or a "
            "power law!")

    if isinstance(medium, (PowerLaw, int, float)):
        out.update(medium=medium, temperature=None, visc_model=None,
                   temperature_source=None)
        return out
    source = "argument"
    if temperature is None and calc.get("emodulus temperature") is not None:
        temperature, source = calc["emodulus temperature"], "calculation"
    if temperature is None and "temp" in ds:
        temperature, source = np.asarray(ds["temp"]), "temp feature"
    if temperature is None and \
            _config(ds, "setup", "temperature") is not None:
        # 0.0 degC is a temperature
        temperature = _config(ds, "setup", "temperature")
        source = "setup:temperature"
    if temperature is None:
        raise DatasetError(f"{name}: no temperature (no 'temp' feature, no "
                           "[setup] 'temperature'); give it explicitly!")
    visc_model = visc_model or calc.get("emodulus viscosity model") \
        or DEFAULT_VISC_MODEL
    if np.ndim(temperature) == 0:
        _check_scalar_temperature(name, medium, visc_model, temperature,
                                  source)
    out.update(medium=medium, temperature=temperature,
               visc_model=visc_model, temperature_source=source)
    return out


def _check_scalar_temperature(name, medium: str, visc_model: str,
                              temperature, source: str) -> None:
    """DatasetError for one temperature [°C] that gives no viscosity

    A single temperature (argument, ``[calculation]`` or ``[setup]``)
    that is not finite, at or below absolute zero or in a frozen medium
    would make every event NaN: that is a failure naming the value and
    where it came from. Per-event temperatures (the ``temp`` feature)
    give NaN for the bad events only, with a warning.
    """
    where = {"argument": "`temperature` argument",
             "calculation": "[calculation] 'emodulus temperature'",
             "setup:temperature": "[setup] 'temperature'"}.get(source, source)
    try:
        value = float(temperature)
    except (TypeError, ValueError):
        raise DatasetError(f"{name}: the {where} must be a number [degC], "
                           f"got {temperature!r}!") from None
    model = "kestin-1978" if canonical_medium(medium) == "water" \
        else visc_model
    problem = temperature_problem(model, value)
    if problem is not None:
        raise DatasetError(f"{name}: the {where} of {value!r} degC is "
                           f"{problem}: no viscosity, no Young's modulus!")


def emodulus(ds, lut_data: str | pathlib.Path | LookupTable | None = None,
             medium: str | float | PowerLaw | None = None,
             temperature: float | npt.ArrayLike | None = None,
             visc_model: ViscosityModel | None = None,
             channel_width: float | None = None,
             flow_rate: float | None = None,
             px_um: float | None = None,
             extrapolate: bool = False,
             method: Literal["bilinear", "exact"] = "bilinear"
             ) -> npt.NDArray:
    """Young's modulus [kPa] of every event of an RT-DC dataset

    Parameters
    ----------
    ds
        A dclab dataset (``dclab.new_dataset(...)``)
    lut_data
        Table (default: ``[calculation] emodulus lut``, else
        :func:`dclab_hyperlut.default_lut`)
    medium
        Medium name, viscosity [mPa s] or
        :class:`~dclab_hyperlut.viscosity.PowerLaw` (default:
        ``[calculation]``, else ``[setup] medium``)
    temperature
        Temperature [°C] (default: ``[calculation] emodulus
        temperature``, else the ``temp`` feature, else ``[setup]
        temperature``)
    visc_model
        Viscosity model (default: ``[calculation]``, else
        "buyukurganci-2022")
    channel_width, flow_rate, px_um
        Override the metadata [µm, µL/s, µm]
    extrapolate, method
        See :func:`dclab_hyperlut.get_emodulus`

    Returns
    -------
    emodulus
        One value per event (unfiltered), NaN outside the table
    """
    kw = resolve_settings(ds, lut_data=lut_data, medium=medium,
                          temperature=temperature, visc_model=visc_model,
                          channel_width=channel_width, flow_rate=flow_rate,
                          px_um=px_um)
    kw.pop("temperature_source")
    require_features(ds)
    return get_emodulus(deform=np.asarray(ds["deform"]),
                        area_um=np.asarray(ds["area_um"]),
                        extrapolate=extrapolate, method=method, **kw)


def event_quantities(ds, names: list[str] | None = None,
                     lut_data: str | pathlib.Path | LookupTable | None = None,
                     medium: str | float | PowerLaw | None = None,
                     temperature: float | npt.ArrayLike | None = None,
                     visc_model: ViscosityModel | None = None,
                     channel_width: float | None = None,
                     flow_rate: float | None = None,
                     px_um: float | None = None,
                     method: Literal["bilinear", "exact"] = "bilinear"
                     ) -> "pd.DataFrame":
    """The record quantities of a table at every event of a dataset

    Parameters
    ----------
    ds
        A dclab dataset
    names
        Record quantities (default: all the table carries but its axes,
        the Young's modulus included)
    lut_data
        Table (default: ``[calculation] emodulus lut``, else
        ``HE-3D-NGS-26``); one of this package's (dclab's carry the
        modulus alone)
    medium, temperature, visc_model, channel_width, flow_rate, px_um, method
        As in :func:`emodulus` (the medium, the temperature and the
        viscosity model only matter for stresses)

    Returns
    -------
    quantities
        One row per event (unfiltered), one column per quantity, NaN
        outside the table; ``attrs["units"]`` maps each column to its
        unit, ``attrs["lut"]`` names the table
    """
    import pandas as pd
    scene = dict(channel_width=channel_width, flow_rate=flow_rate,
                 px_um=px_um)
    kw = resolve_scene(ds, lut_data=lut_data, default_table=QUANTITY_TABLE,
                       **scene)
    table = load_table(kw["lut_data"])
    names = list(table.quantities() if names is None else names)
    if any(QUANTITIES.get(n) and QUANTITIES[n].law == "stress"
           for n in names):
        kw = resolve_settings(ds, lut_data=table, medium=medium,
                              temperature=temperature,
                              visc_model=visc_model, **scene)
        kw.pop("temperature_source")
    kw["lut_data"] = table
    require_features(ds)
    deform, area = np.asarray(ds["deform"]), np.asarray(ds["area_um"])
    frame = pd.DataFrame({n: get_quantity(n, deform, area, method=method,
                                          **kw) for n in names})
    frame.attrs["units"] = {n: QUANTITIES[n].unit for n in names}
    frame.attrs["lut"] = table.identifier
    return frame

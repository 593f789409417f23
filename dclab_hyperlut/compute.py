"""Young's modulus and the other record quantities from deformation and
area: the drop-in `get_emodulus`, and `get_quantity`

The steps, each in its own module: pixelation correction
(:mod:`.pxcorr`), apparent viscosity (:mod:`.viscosity`), Mietke scaling
(:mod:`.scale`) and the bilinear lookup (:mod:`.grid`, :mod:`.lookup`).
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
import numbers
import pathlib
from typing import Callable, Literal
import warnings

import numpy as np
import numpy.typing as npt

from . import errors, pxcorr, scale
from .catalog import load_table
from .errors import LUTError
from .lookup import bilinear_lookup, exact_lookup
from .quantities import ScalingLaw, get_quantity_info
from .table import LookupTable
from .viscosity import PowerLaw, ViscosityModel, get_viscosity

#: Fraction of NaN results above which
#: :class:`YoungsModulusLookupTableExceededWarning` is issued (dclab's)
NAN_WARNING_FRACTION = 0.1

#: Like dclab's ``INACCURATE_SPLINE_EXTRAPOLATION``: default of the
#: `extrapolate` argument
INACCURATE_SPLINE_EXTRAPOLATION = False


def _as_events(name: str, data, size: int | None = None) -> npt.NDArray:
    """Input feature as a flat contiguous float64 array

    A scalar is repeated to `size` events.
    """
    try:
        arr = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be numeric, got "
                        f"{type(data).__name__}!") from None
    if arr.ndim == 0 and size is not None:
        return np.full(size, float(arr))
    return np.ascontiguousarray(arr.reshape(-1))


def _event_shape(**inputs) -> tuple[int, ...]:
    """Common shape of the per-event inputs, as dclab broadcasts them

    Scalars (0-d) broadcast against arrays, as in dclab (e.g. one
    `area_um` for many `deform`); arrays must have the same shape (a
    length-1 array does not stretch to many events).
    """
    shape, first = (), None
    for name, value in inputs.items():
        this = np.shape(value)
        if this == ():
            continue
        if first is None:
            shape, first = this, name
        elif this != shape:
            raise ValueError(f"`{name}` has shape {this}, but `{first}` has "
                             f"shape {shape}!")
    return shape


def _positive(name: str, value, unit: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a number [{unit}], got "
                        f"{value!r}!") from None
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"`{name}` must be positive and finite [{unit}], "
                         f"got {value!r}!")
    return value


def get_viscosity_for(medium: float | str | PowerLaw, channel_width: float,
                      flow_rate: float,
                      temperature: float | npt.NDArray | None,
                      visc_model: ViscosityModel | None
                      ) -> float | npt.NDArray:
    """Viscosity [mPa s] of `medium` as `get_emodulus` interprets it

    A number is a viscosity [mPa s]; then `temperature` must be None and
    a `visc_model` gives a DeprecationWarning, as in dclab.
    """
    if isinstance(medium, numbers.Number) and not isinstance(medium, bool):
        if temperature is not None:
            raise ValueError("If `medium` is given in mPa s, then "
                             "`temperature` must be set to None!")
        if visc_model is not None:
            warnings.warn("If `medium` is given in mPa s, then `visc_model`"
                          " must be set to None.", DeprecationWarning,
                          stacklevel=3)
        return _positive("medium", medium, "mPa s")
    if isinstance(medium, PowerLaw):
        if temperature is not None:
            raise ValueError("A PowerLaw medium is defined at one "
                             "temperature: `temperature` must be None!")
        return medium.apparent_viscosity(channel_width, flow_rate)
    return get_viscosity(medium=medium, channel_width=channel_width,
                         flow_rate=flow_rate, temperature=temperature,
                         model=visc_model)


def get_emodulus(deform: float | npt.ArrayLike,
                 area_um: float | npt.ArrayLike | None = None,
                 volume: float | npt.ArrayLike | None = None,
                 medium: float | str | PowerLaw = "0.49% MC-PBS",
                 channel_width: float = 20.0,
                 flow_rate: float = 0.16,
                 px_um: float = 0.34,
                 temperature: float | npt.ArrayLike | None = 23.0,
                 lut_data: (str | pathlib.Path | tuple | LookupTable
                            ) = "LE-2D-FEM-19",
                 visc_model: ViscosityModel | None = "herold-2017-fallback",
                 extrapolate: bool = INACCURATE_SPLINE_EXTRAPOLATION,
                 copy: bool = True,
                 method: Literal["bilinear", "exact"] = "bilinear"
                 ) -> npt.NDArray:
    """Apparent Young's modulus [kPa] from a look-up table

    A drop-in for ``dclab.features.emodulus.get_emodulus``: the same
    parameters, units, defaults and results (to 1e-3 relative, see the
    README), much faster, and also for this package's tables and for
    power-law media.

    Parameters
    ----------
    deform
        Deformation (1 - circularity) of the event(s) [-]
    area_um
        Projected area of the event(s) [µm²]; a scalar applies to every
        `deform` (and a scalar `deform` to every `area_um`), as in dclab
    volume
        Volume of the event(s) [µm³], instead of `area_um`, for tables
        with a volume axis
    medium
        A medium name (see :const:`dclab_hyperlut.viscosity.KNOWN_MEDIA`),
        a viscosity [mPa s] (then `temperature` must be None) or a
        :class:`~dclab_hyperlut.viscosity.PowerLaw` (m [Pa s^n], n; then
        `temperature` must be None)
    channel_width
        Channel width [µm]
    flow_rate
        Flow rate [µL/s]
    px_um
        Detector pixel size [µm] for the pixelation correction; 0
        disables it
    temperature
        Temperature [°C], a number or one per event; NaN, ±inf, at or
        below absolute zero or a frozen medium give NaN (see
        :func:`dclab_hyperlut.viscosity.invalid_temperature`)
    lut_data
        Table: identifier (ours or dclab's), path (HDF5 or dclab text),
        :class:`~dclab_hyperlut.table.LookupTable` or tuple (array,
        metadata)
    visc_model
        "buyukurganci-2022", "herold-2017", "kestin-1978" (water) or
        "herold-2017-fallback" (herold-2017 with a DeprecationWarning,
        dclab's default)
    extrapolate
        Fill events outside the table with dclab's spline extrapolation
        (deformations above 0.05 only; discouraged, warns with
        :class:`~dclab_hyperlut.errors.ExtrapolationWarning`)
    copy
        Kept for compatibility with dclab; inputs are never modified
    method
        "bilinear" (default): regular-grid lookup, within 1e-3 of dclab
        for more than 99.9 % of the events (see the Notes); "exact":
        dclab's piecewise linear interpolant for every event (slower)

    Returns
    -------
    emodulus
        Young's modulus [kPa], shaped like `deform` or, if that is a
        scalar, like `area_um` (`volume`) or the per-event
        `temperature` (a 0-d array if all are scalars); NaN for events
        outside the table, with NaN input or an invalid temperature

    Warns
    -----
    YoungsModulusLookupTableExceededWarning
        More than 10 % of the events are NaN for a reason other than
        their temperature
    TemperatureOutOfRangeWarning
        The temperature is outside the viscosity model's range
    InvalidTemperatureWarning
        Some temperatures give no viscosity (a subclass of the above):
        those events are NaN

    Notes
    -----
    dclab triangulates the scattered table on every call. Here the same
    piecewise linear interpolant is sampled once per table on a regular
    grid (uniform in area and in log-deformation, 1024x1024 nodes) and
    looked up bilinearly; cells where that differs from the exact
    interpolant by more than 3e-4, and cells on the convex hull, are
    evaluated exactly. The support is the convex hull of the table, as
    in dclab.
    """
    del copy  # inputs are never modified
    table = load_table(lut_data)
    look = _lookup(table, "emodulus", deform, area_um, volume, medium,
                   channel_width, flow_rate, px_um, temperature, visc_model,
                   method)
    emod = look.values
    if extrapolate:
        _extrapolate(table, look.abscissa, look.x, look.y, emod,
                     look.x_factor, look.y_delta, look.factor)
    _warn_outside(emod, look.factor, table,
                  "YoungsModulusLookupTableExceededWarning",
                  "The Young's modulus")
    return emod.reshape(look.shape)


#: The default table of :func:`get_quantity` (dclab's tables carry the
#: Young's modulus alone)
QUANTITY_TABLE = "HE-3D-NGS-26"


def get_quantity(quantity: str, deform: float | npt.ArrayLike,
                 area_um: float | npt.ArrayLike | None = None,
                 volume: float | npt.ArrayLike | None = None,
                 medium: float | str | PowerLaw = "0.49% MC-PBS",
                 channel_width: float = 20.0,
                 flow_rate: float = 0.16,
                 px_um: float = 0.34,
                 temperature: float | npt.ArrayLike | None = 23.0,
                 lut_data: (str | pathlib.Path | tuple | LookupTable
                            ) = QUANTITY_TABLE,
                 visc_model: ViscosityModel | None = "herold-2017-fallback",
                 method: Literal["bilinear", "exact"] = "bilinear"
                 ) -> npt.NDArray:
    """Any record quantity of a table at the events' (area, deformation)

    The lookup of :func:`get_emodulus` (its pixelation correction, grid
    and support) for another column of the table's records, scaled to
    the events' scene by the quantity's own law
    (:mod:`dclab_hyperlut.quantities`): stresses like the modulus,
    strains and ratios not at all, a volume with W^3, a speed with
    Q/W^2.

    Parameters
    ----------
    quantity
        A column of the table's records other than the abscissa and
        ``deform`` (:meth:`LookupTable.quantities`), with a scaling law
        in :data:`dclab_hyperlut.quantities.QUANTITIES`
    deform, area_um, volume, medium, channel_width, flow_rate, px_um, temperature, visc_model, method
        As in :func:`get_emodulus`; the medium and the temperature only
        matter for stresses
    lut_data
        One of this package's tables (dclab's carry no other quantity)

    Returns
    -------
    values
        The quantity in its unit (``QUANTITIES[quantity].unit``), shaped
        as :func:`get_emodulus`'s result; NaN outside the quantity's
        support (the convex hull of the records that carry it), for NaN
        input, and for stresses also where the viscosity is undefined

    Warns
    -----
    LookupTableExceededWarning
        More than 10 % of the events are NaN for a reason other than
        their temperature

    Raises
    ------
    KeyError
        `quantity` is not a record quantity
    LUTError
        The table does not carry `quantity`
    """
    info = get_quantity_info(quantity)
    table = load_table(lut_data)
    look = _lookup(table, quantity, deform, area_um, volume, medium,
                   channel_width, flow_rate, px_um, temperature, visc_model,
                   method, law=info.law)
    _warn_outside(look.values, look.factor, table,
                  "LookupTableExceededWarning", f"'{quantity}'")
    return look.values.reshape(look.shape)


@dataclass
class _Lookup:
    """One lookup's events and result (flat), for the callers' own
    post-processing"""
    values: npt.NDArray
    shape: tuple[int, ...]
    abscissa: str
    x: npt.NDArray
    y: npt.NDArray
    x_factor: float
    y_delta: Callable | None
    factor: float | npt.NDArray


def _lookup(table: LookupTable, quantity: str, deform, area_um, volume,
            medium, channel_width, flow_rate, px_um, temperature,
            visc_model, method, law: ScalingLaw = "stress") -> _Lookup:
    """Check the events and the scene, look `quantity` up and scale it
    by `law`"""
    if area_um is not None and volume is not None:
        raise ValueError("Give `area_um` or `volume`, not both!")
    if area_um is None and volume is None:
        raise ValueError("Give the events' `area_um` (or `volume`)!")
    abscissa = "area_um" if area_um is not None else "volume"
    if abscissa not in table.abscissae:
        raise LUTError(f"Table '{table.identifier}' has no '{abscissa}' "
                       f"axis; pass {' or '.join(table.abscissae)}!")
    xdata = area_um if area_um is not None else volume
    per_event_temp = temperature is not None and np.ndim(temperature) > 0
    shape = _event_shape(deform=deform, **{abscissa: xdata},
                         **({"temperature": temperature}
                            if per_event_temp else {}))
    size = int(np.prod(shape))
    y = _as_events("deform", deform, size)
    x = _as_events(abscissa, xdata, size)
    channel_width = _positive("channel_width", channel_width, "µm")
    flow_rate = _positive("flow_rate", flow_rate, "µL/s")
    if px_um is None or px_um == 0:
        px_um = 0
    else:
        px_um = _positive("px_um", px_um, "µm")
    if per_event_temp:
        temperature = _as_events("temperature", temperature)
    if method not in ("bilinear", "exact"):
        raise ValueError(f"`method` must be 'bilinear' or 'exact', got "
                         f"{method!r}!")
    grid = table.grid(abscissa, quantity=quantity)

    if law == "stress":
        visco = get_viscosity_for(medium, channel_width, flow_rate,
                                  temperature, visc_model)
    else:
        visco = table.reference_viscosity  # no viscosity needed
    factor = scale.quantity_factor(
        law, channel_width_in=table.channel_width,
        channel_width_out=channel_width,
        flow_rate_in=table.flow_rate, flow_rate_out=flow_rate,
        viscosity_in=table.reference_viscosity, viscosity_out=visco)
    x_factor = scale.length_factor(abscissa, channel_width,
                                   table.channel_width)
    y_delta = functools.partial(pxcorr.get_pixelation_delta, "deform",
                                abscissa, px_um=px_um) if px_um else None
    lookup = bilinear_lookup if method == "bilinear" else exact_lookup
    values = lookup(grid, x, y, x_factor=x_factor, y_delta=y_delta,
                    factor=factor)
    return _Lookup(values, shape, abscissa, x, y, x_factor, y_delta, factor)


def _warn_outside(values, factor, table: LookupTable, category: str,
                  what: str) -> None:
    """The warning `category` (a name in :mod:`.errors`, whose classes
    import dclab: only when it is issued) if more than
    :data:`NAN_WARNING_FRACTION` of the events are NaN for a reason
    other than an undefined viscosity (an invalid temperature, reported
    by its own warning)"""
    no_visco = ~np.isfinite(factor)
    if np.ndim(no_visco):
        nans = np.count_nonzero(np.isnan(values) & ~no_visco)
    else:
        nans = 0 if no_visco else np.count_nonzero(np.isnan(values))
    if values.size and nans / values.size > NAN_WARNING_FRACTION:
        warnings.warn(
            f"{what} could not be computed for "
            f"{nans / values.size * 100:.0f}% of the data. This is because "
            f"they are not covered by the look-up table "
            f"'{table.identifier}'.", getattr(errors, category),
            stacklevel=3)


def _extrapolate(table: LookupTable, abscissa: str, x, y, emod, x_factor,
                 y_delta, factor) -> None:
    """dclab's spline extrapolation of the NaN events, in place"""
    from dclab.features.emodulus import extrapolate_emodulus

    # only events with a viscosity (a finite scale factor)
    todo = np.flatnonzero(np.isnan(emod) & np.isfinite(factor))
    if not todo.size:
        return
    grid = table.grid(abscissa)
    # dclab fits the spline to the scaled table for one viscosity and to
    # the unscaled one for per-event viscosities
    zscale = factor if np.ndim(factor) == 0 else 1.0
    lut = np.column_stack([table.column(abscissa) / grid.x_norm,
                           table.column("deform") / grid.y_norm,
                           table.column("emodulus") * zscale])
    xs = x[todo] * x_factor / grid.x_norm
    ys = y[todo] - (y_delta(x[todo]) if y_delta else 0)
    ys = ys / grid.y_norm
    sub = np.full(todo.size, np.nan)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        extrapolate_emodulus(lut=lut, datax=xs, deform=ys, emod=sub,
                             deform_norm=grid.y_norm, inplace=True)
    if caught:
        warnings.warn("LUT extrapolation is barely tested and may yield "
                      "unphysical values!", errors.ExtrapolationWarning,
                      stacklevel=3)
    emod[todo] = sub * (factor[todo] / zscale if np.ndim(factor) else 1.0)

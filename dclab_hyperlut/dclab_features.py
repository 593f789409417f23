"""The record quantities as dclab plugin features (``ds["lut_volume"]``)

``import dclab_hyperlut`` registers them with dclab when dclab is
imported (with the tables, :mod:`._dclab_hook`). Like dclab's
``emodulus`` they are computed from the dataset's ``[calculation]
emodulus lut``, ``[setup]`` channel width and flow rate and
``[imaging]`` pixel size, through :func:`~dclab_hyperlut.get_quantity`;
the stresses (``lut_peak_pressure``, ``lut_peak_shear``) also from the
medium, its viscosity model and temperature, as ``emodulus`` (and are
unavailable where dclab's ``emodulus`` would lack them). The table is
the dataset's ``emodulus lut`` where that is one of this package's
tables, else :data:`FALLBACK_TABLE` (dclab's tables carry the
modulus alone, and DCscope offers only dclab's built-in tables as
``emodulus lut``).

DCscope loads plugin features from recipe files, one availability check
each: :data:`RECIPE` (``dclab_hyperlut/recipes/dclab_hyperlut_features.py``,
the quantities that do not depend on the medium) and
:data:`STRESS_RECIPE` (``.../dclab_hyperlut_stresses.py``); each hands its
features to dclab anew.
"""
from __future__ import annotations

import hashlib
import pathlib

#: dclab feature name -> (record quantity, label)
FEATURES = {
    "lut_volume": ("volume", "Volume from the LUT [µm³]"),
    "lut_inert_ratio": ("inert_ratio", "Inertia ratio from the LUT"),
    "lut_cell_speed": ("cell_speed", "Cell speed from the LUT [m/s]"),
    "lut_radius": ("radius", "Stress-free radius from the LUT [µm]"),
    "lut_volume_rotational": ("volume_rotational",
                              "Rotational volume from the LUT [µm³]"),
    "lut_strain_along": ("strain_along", "Strain along the flow (LUT)"),
    "lut_strain_across": ("strain_across", "Strain across the flow (LUT)"),
    "lut_peak_pressure": ("peak_pressure",
                          "Peak surface pressure from the LUT [Pa]"),
    "lut_peak_shear": ("peak_shear",
                       "Peak surface shear stress from the LUT [Pa]"),
}

#: The recipe files for DCscope's "Plugin features" preferences: the
#: quantities that do not depend on the medium, and the stresses
RECIPE = pathlib.Path(__file__).parent / "recipes" \
    / "dclab_hyperlut_features.py"
STRESS_RECIPE = RECIPE.with_name("dclab_hyperlut_stresses.py")

#: The table of a dataset whose ``emodulus lut`` is none of ours: the
#: square channel's (RT-DC's channels are square)
FALLBACK_TABLE = "HE-3D-NGS-26"

_CONFIG = [["setup", ["channel width", "flow rate"]],
           ["imaging", ["pixel size"]]]


def _table_of(ds):
    """The dataset's ``[calculation] emodulus lut`` if it carries every
    feature's quantity, else :data:`FALLBACK_TABLE`; None for a
    reservoir measurement"""
    from .catalog import load_table
    from .dataset import is_reservoir
    from .errors import LUTError
    if is_reservoir(ds):
        return None
    needed = {q for q, _ in FEATURES.values()}
    try:
        table = load_table(ds.config["calculation"]["emodulus lut"])
        if needed <= set(table.quantities()):
            return table
    except (KeyError, LUTError):
        pass
    return load_table(FALLBACK_TABLE)


def needs_medium(name: str) -> bool:
    """Whether the feature `name` is a stress (scaled with the medium's
    viscosity, like the modulus)"""
    from .quantities import QUANTITIES
    return QUANTITIES[FEATURES[name][0]].law == "stress"


def recipe_of(name: str) -> pathlib.Path:
    """The recipe file of the feature `name`"""
    return STRESS_RECIPE if needs_medium(name) else RECIPE


def recipe_names(recipe: str | pathlib.Path) -> list[str]:
    """The features of a recipe file (:data:`RECIPE` or
    :data:`STRESS_RECIPE`)"""
    return [n for n in FEATURES
            if recipe_of(n).name == pathlib.Path(recipe).name]


def available(ds, medium: bool = False):
    """dclab's availability check: the table's identifier, with `medium`
    also the dataset's medium settings (hashable, for dclab's cache of
    computed features), or False"""
    table = _table_of(ds)
    if table is None:
        return False
    if not medium:
        return table.identifier
    settings = _medium_settings(ds, table)
    return False if settings is None else f"{table.identifier}|{settings}"


def _medium_settings(ds, table) -> str | None:
    """The medium, viscosity model and temperature the stresses are
    scaled with (:func:`~dclab_hyperlut.dataset.resolve_settings`), as a
    string (per-event temperatures by their digest); None where they are
    missing or invalid"""
    import numpy as np

    from .dataset import resolve_settings
    from .errors import DatasetError
    try:
        kw = resolve_settings(ds, lut_data=table)
    except DatasetError:
        return None
    temp = kw["temperature"]
    if np.ndim(temp):
        temp = hashlib.md5(np.ascontiguousarray(temp).tobytes()).hexdigest()
    return f"{kw['medium']}|{kw['visc_model']}|{temp}"


def compute(ds, names: list[str] | None = None) -> dict:
    """The features `names` (default: all of :data:`FEATURES`) for every
    event of `ds`"""
    from .dataset import event_quantities
    names = list(FEATURES) if names is None else names
    frame = event_quantities(ds, names=[FEATURES[n][0] for n in names],
                             lut_data=_table_of(ds))
    return {n: frame[FEATURES[n][0]].to_numpy() for n in names}


def _method(names: list[str]):
    """:func:`compute` of `names`, as the plain function dclab expects
    (it hashes the method's code)"""
    def method(ds):
        return compute(ds, names)
    return method


def _check(names: list[str]):
    """:func:`available` for `names` (with the medium if one of them is
    a stress)"""
    medium = any(needs_medium(n) for n in names)

    def check(ds):
        return available(ds, medium)
    return check


def recipe_info(names: list[str] | None = None) -> dict:
    """dclab's plugin ``info`` dictionary for the features `names`
    (default: all of :data:`FEATURES`), whose method computes them all"""
    from ._version import __version__
    from .quantities import QUANTITIES
    names = list(FEATURES) if names is None else list(names)
    return {
        "method": _method(names),
        "description": "Quantities of the cell's steady state from a "
                       "dclab-hyperlut lookup table",
        "long description": "\n".join(
            f"{n}: {QUANTITIES[FEATURES[n][0]].description}"
            for n in names),
        "feature names": names,
        "feature labels": [FEATURES[n][1] for n in names],
        "features required": ["area_um", "deform"],
        "config required": _CONFIG,
        "method check required": _check(names),
        "scalar feature": [True] * len(names),
        "version": __version__,
    }


def register() -> list:
    """Register the features with dclab (idempotent)

    Returns
    -------
    features
        The ``PlugInFeature`` instances of this module's features
    """
    from dclab.rtdc_dataset.feat_anc_plugin import PlugInFeature
    mine = _registered()
    if mine:
        return mine
    # one recipe each: a feature asked for computes only its own
    # quantity (one grid), not all of them; the recipe's path, as for a
    # recipe file (DCscope compares every plugin feature's path)
    return [PlugInFeature(name, recipe_info([name]),
                          plugin_path=recipe_of(name))
            for name in FEATURES]


def unregister(names: list[str] | None = None) -> None:
    """Remove this module's features `names` (default: all) from dclab
    (before a recipe file registers them again)"""
    from dclab.rtdc_dataset.feat_anc_plugin.plugin_feature import (
        remove_plugin_feature)
    for feature in _registered():
        if names is None or feature.feature_name in names:
            remove_plugin_feature(feature)


def recipe(path: str | pathlib.Path) -> dict:
    """What a recipe file does: its features removed from dclab, and the
    ``info`` dictionary from which dclab makes them anew"""
    names = recipe_names(path)
    unregister(names)
    return recipe_info(names)


def _registered() -> list:
    """This module's features among dclab's plugin features"""
    from dclab.rtdc_dataset.feat_anc_plugin import PlugInFeature
    return [f for f in PlugInFeature.features
            if isinstance(f, PlugInFeature) and f.feature_name in FEATURES]

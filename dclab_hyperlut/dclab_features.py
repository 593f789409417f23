"""The record quantities as dclab plugin features (``ds["lut_volume"]``)

``import dclab_hyperlut`` registers them with dclab when dclab is
imported (with the tables, :mod:`._dclab_hook`). Like dclab's
``emodulus`` they are computed from the dataset's ``[calculation]
emodulus lut``, ``[setup]`` channel width and flow rate and
``[imaging]`` pixel size, through :func:`~dclab_hyperlut.get_quantity`.
The table is the dataset's ``emodulus lut`` where that is one of this
package's tables, else :data:`FALLBACK_TABLE` (dclab's tables carry the
modulus alone, and DCscope offers only dclab's built-in tables as
``emodulus lut``).

DCscope loads plugin features from a recipe file
(:data:`RECIPE`, ``dclab_hyperlut/recipes/dclab_hyperlut_features.py``),
which hands this module's features to dclab anew.
"""
from __future__ import annotations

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
}

#: The recipe file for DCscope's "Plugin features" preferences
RECIPE = pathlib.Path(__file__).parent / "recipes" \
    / "dclab_hyperlut_features.py"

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


def available(ds):
    """dclab's availability check: the table's identifier (hashable, for
    dclab's cache of computed features), or False"""
    table = _table_of(ds)
    return False if table is None else table.identifier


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
        "method check required": available,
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
    return [PlugInFeature(name, recipe_info([name]), plugin_path=RECIPE)
            for name in FEATURES]


def unregister() -> None:
    """Remove this module's features from dclab (before a recipe file
    registers them again)"""
    from dclab.rtdc_dataset.feat_anc_plugin.plugin_feature import (
        remove_plugin_feature)
    for feature in _registered():
        remove_plugin_feature(feature)


def _registered() -> list:
    """This module's features among dclab's plugin features"""
    from dclab.rtdc_dataset.feat_anc_plugin import PlugInFeature
    return [f for f in PlugInFeature.features
            if isinstance(f, PlugInFeature) and f.feature_name in FEATURES]

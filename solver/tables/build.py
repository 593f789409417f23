"""A look-up table from a campaign's run store

``build_table(store)`` takes the converged runs of one campaign (one
scene apart from radius and modulus), cleans them (:mod:`.cleaning`),
adds records between them (:mod:`.densify`) and on the convex hull
beyond the smallest and largest radius (:mod:`.hull_complement`), and
writes a :class:`dclab_hyperlut.table.LookupTable` with the records
:data:`RECORD_COLUMNS` (those of :data:`dclab_hyperlut.quantities.
QUANTITIES`; a quantity no run carries is left out, one some runs lack
is NaN where no two runs bracket a record) to
``lut_data/<identifier>.h5``.

Identifiers follow dclab's pattern material-dimension-method-year
(``HE-2D-FEM-22``) with the method "NGS" (NGSolve), so that they clash
with none of dclab's: ``HE-2D-NGS-26`` for the cylinder and
``HE-3D-NGS-26`` for the square channel (``LE-...`` for a linear-elastic
material).

The reference viscosity of the table (dclab's ``fluid_viscosity``, the
η_LUT of Mietke scaling) is the fluid's viscosity for a Newtonian fluid
and, for a power law, its apparent viscosity at the wall shear rate of
the square channel at the table's width and flow rate
(:meth:`dclab_hyperlut.viscosity.PowerLaw.apparent_viscosity`, dclab's
definition for buyukurganci-2022): 6.056 mPa s for the seed fluid at
20 µm and 0.04 µL/s, the value dclab's HE-2D-FEM-22 and HE-3D-FEM-22
carry rounded to 6.0.
"""
from __future__ import annotations

from dataclasses import dataclass
import datetime
import json
import math
import os
import pathlib
import re
from typing import Sequence

import numpy as np
import pandas as pd

from ..._version import __version__
from ...table import Fluid as TableFluid
from ...table import LookupTable
from ...viscosity import PowerLaw
from ..campaign.store import family_key, read_runs, scene_from_dict
from ..core.scene import Fluid, Scene
from .cleaning import CleaningReport, clean_runs
from .densify import FACTOR as DENSIFY_FACTOR
from .densify import densify as densify_records
from .hull_complement import complement_edges

#: Columns of the table's records (:data:`dclab_hyperlut.quantities.
#: QUANTITIES`)
RECORD_COLUMNS = ("area_um", "deform", "emodulus", "volume", "inert_ratio",
                  "cell_speed", "radius", "volume_rotational", "strain_along",
                  "strain_across", "peak_pressure", "peak_shear")

#: The records' columns named otherwise in the run store
STORE_NAMES = {"peak_pressure": "peak_surface_pressure",
               "peak_shear": "peak_surface_shear"}

#: Fewest valid (converged, cleaned) runs a table is built from
MIN_VALID_RUNS = 20

#: dclab's pattern: material-dimension-method-year
IDENTIFIER_PATTERN = re.compile(
    r"^(?P<material>HE|LE)-(?P<dim>2D|3D)-(?P<method>[A-Z][A-Za-z0-9]*)"
    r"-(?P<year>\d{2})$")

#: Method and year of the default identifiers
METHOD, YEAR = "NGS", "26"

#: The table's material (its model family) of each solid law
TABLE_MATERIAL = {"neo-hookean": "neo-hookean",
                  "linear-elastic": "linear-elastic",
                  "saint-venant-kirchhoff": "linear-elastic"}
#: The identifier's prefix of each solid law
_MATERIAL = {law: {"neo-hookean": "HE", "linear-elastic": "LE"}[family]
             for law, family in TABLE_MATERIAL.items()}
_DIMENSION = {"cylinder": "2D", "square": "3D"}


@dataclass
class BuiltTable:
    """Outcome of :func:`build_table`

    Attributes
    ----------
    table
        The table written
    path
        Its HDF5 file
    report
        What the cleaning removed
    counts
        Runs stored, converged and valid (in the table)
    """
    table: LookupTable
    path: pathlib.Path
    report: CleaningReport
    counts: dict


def default_identifier(scene: Scene) -> str:
    """``HE-2D-NGS-26`` (cylinder), ``HE-3D-NGS-26`` (square), ``LE-...``
    for a linear-elastic material"""
    return (f"{_MATERIAL[scene.material]}-{_DIMENSION[scene.geometry]}-"
            f"{METHOD}-{YEAR}")


def check_identifier(identifier: str, scene: Scene) -> None:
    """Raise ValueError unless `identifier` follows dclab's pattern,
    names the scene's material and geometry and is not dclab's"""
    from dclab.features.emodulus.load import get_internal_lut_names_dict
    match = IDENTIFIER_PATTERN.match(identifier)
    if not match:
        raise ValueError(
            f"The identifier {identifier!r} does not follow dclab's pattern "
            "material-dimension-method-year, e.g. 'HE-2D-NGS-26'!")
    if identifier in get_internal_lut_names_dict():
        raise ValueError(f"{identifier!r} is one of dclab's built-in tables; "
                         "choose another identifier!")
    if match["material"] != _MATERIAL[scene.material]:
        raise ValueError(f"{identifier!r} does not match the material "
                         f"{scene.material!r} (prefix "
                         f"{_MATERIAL[scene.material]})!")
    if match["dim"] != _DIMENSION[scene.geometry]:
        raise ValueError(f"{identifier!r} does not match the geometry "
                         f"{scene.geometry!r} ({_DIMENSION[scene.geometry]})!")


def reference_viscosity(fluid: Fluid | TableFluid, channel_width: float,
                        flow_rate: float) -> float:
    """The table's reference viscosity for Mietke scaling [mPa s]

    Parameters
    ----------
    fluid
        The fluid of the runs
    channel_width
        Channel width [µm]
    flow_rate
        Flow rate [µL/s]
    """
    if fluid.model == "newtonian":
        return float(fluid.viscosity)
    return float(PowerLaw(fluid.m, fluid.n).apparent_viscosity(
        channel_width, flow_rate))


def _campaign_runs(runs: pd.DataFrame, scene: Scene | None) -> pd.DataFrame:
    """The runs of one campaign (family)"""
    if scene is not None:
        return runs[runs["family"] == family_key(scene)]
    families = runs["family"].unique()
    if len(families) > 1:
        lines = []
        for fam in families:
            sc = scene_from_dict(runs["scene"][runs["family"] == fam].iloc[0])
            lines.append(f"  {sc.geometry}, {sc.channel_width:g} um, "
                         f"{sc.flow_rate:g} uL/s, {sc.fluid.describe()}, "
                         f"{sc.material}, {sc.resolution}: "
                         f"{int((runs['family'] == fam).sum())} runs")
        raise ValueError("The store holds runs of several scenes; choose "
                         "one with `scene`:\n" + "\n".join(lines))
    return runs


def _store_runs(store_paths: list[pathlib.Path], scene: Scene | None,
                stored_before: str | None) -> pd.DataFrame:
    """The runs of the stores, one per (radius, modulus): the first
    store's that converged there, else the first store's failed one;
    of the last store only those stored before `stored_before`"""
    frames = []
    for rank, path in enumerate(store_paths):
        runs = read_runs(path)
        if stored_before is not None and rank == len(store_paths) - 1:
            limit = pd.Timestamp(stored_before, tz="UTC").timestamp()
            runs = runs[runs["stored"].astype(float) < limit]
        frames.append(runs.assign(store=rank))
    runs = _campaign_runs(pd.concat(frames, ignore_index=True), scene)
    failed = ~runs["converged"].astype(bool)
    order = runs["store"] + len(frames) * failed
    return runs.loc[order.sort_values(kind="stable").index].drop_duplicates(
        "key").sort_index()


def _densified(cleaned: pd.DataFrame, converged: pd.DataFrame,
               report: CleaningReport, factor: int) -> pd.DataFrame:
    """The table's records: the valid runs and, for `factor` > 1, the
    records interpolated between them (:mod:`.densify`). The runs dropped
    for their small deformation support the interpolation at the stiff
    end (a radius's spline would otherwise stop at its last run above
    the limit); no record at or below the limit is kept."""
    small = report.removed.index[
        report.removed["reason"].str.startswith("small")]
    support = converged.loc[small]
    support = support[np.isfinite(support["deform"])
                      & (support["deform"] > 0)]
    runs = pd.concat([cleaned, support]).rename(
        columns={v: k for k, v in STORE_NAMES.items()})
    for col in RECORD_COLUMNS:
        if col not in runs:  # a store older than the quantity
            runs[col] = np.nan
    runs = runs.loc[:, list(RECORD_COLUMNS)].astype(float)
    records = densify_records(runs.dropna(axis=1, how="all"), factor)
    limit = report.settings["deform_min"]
    edge = _at_deform(records, limit) if factor > 1 else records[:0]
    records = pd.concat([records[records["deform"] > limit], edge])
    return records.reset_index(drop=True)


def _at_deform(records: pd.DataFrame, deform: float) -> pd.DataFrame:
    """Records where each radius's D crosses `deform`, interpolated
    between its two records on either side (log D and log E linear, the
    other columns linear): the table's stiff edge on the line D =
    `deform` instead of the first record above it"""
    rows = []
    for _, grp in records.groupby("radius", sort=True):
        grp = grp.sort_values("emodulus")
        d = grp["deform"].to_numpy(dtype=float)
        cross = np.flatnonzero((d[:-1] > deform) & (d[1:] <= deform))
        for i in cross:
            t = math.log(deform / d[i]) / math.log(d[i + 1] / d[i])
            a, b = grp.iloc[i], grp.iloc[i + 1]
            row = a + t * (b - a)
            row["emodulus"] = a["emodulus"] * (b["emodulus"]
                                               / a["emodulus"])**t
            row["deform"] = deform
            row["radius"] = a["radius"]
            rows.append(row)
    # float columns also without a crossing (an empty frame is object)
    return pd.DataFrame(rows, columns=records.columns, dtype=float)


def build_table(store_path: str | os.PathLike
                | Sequence[str | os.PathLike],
                identifier: str | None = None,
                output: str | os.PathLike | None = None,
                scene: Scene | None = None,
                min_runs: int = MIN_VALID_RUNS,
                densify: int = DENSIFY_FACTOR,
                stored_before: str | None = None,
                **cleaning) -> BuiltTable:
    """Build a look-up table from the converged runs of a store

    Parameters
    ----------
    store_path
        The run store (:mod:`dclab_hyperlut.solver.campaign.store`), or
        several: a (radius, modulus) is taken from the first store
        whose run there converged (a rerun that measures more first,
        the store it reran after it for what the rerun did not reach)
    identifier
        Table identifier (default :func:`default_identifier`)
    output
        HDF5 file (default ``lut_data/<identifier>.h5`` of the installed
        package, where ``import dclab_hyperlut`` registers it)
    scene
        The campaign's scene (radius and modulus ignored), needed when
        the store holds several
    min_runs
        Fewest valid runs to build from
    densify
        Records on a grid this many times finer than the sampling, in
        log r and log E, between the valid runs (:mod:`.densify`); 1
        writes the runs alone
    stored_before
        Only the runs stored before this UTC time ("2026-12-18 20:27"):
        a table again from the runs it was built from, while the
        store has grown; with several stores it limits the last (the
        store the others reran)
    **cleaning
        Passed to :func:`.cleaning.clean_runs` (model, degree,
        threshold, atol, deform_min, seed)

    Returns
    -------
    built
        The table, its file, the cleaning report and the run counts

    Raises
    ------
    ValueError
        Fewer than `min_runs` valid runs, several scenes in the store
        without `scene`, or a bad identifier
    """
    paths = ([pathlib.Path(store_path)]
             if isinstance(store_path, (str, os.PathLike))
             else [pathlib.Path(p) for p in store_path])
    if not paths:
        raise ValueError("No run store given!")
    runs = _store_runs(paths, scene, stored_before)
    names = ", ".join(f"'{p}'" for p in paths)
    if not len(runs):
        raise ValueError(f"The store {names} holds no runs"
                         + (" of this scene" if scene is not None else "")
                         + "!")
    scene = scene_from_dict(runs["scene"].iloc[0])
    if scene.geometry == "cylinder":
        # revolving the contour of an axisymmetric cell gives its volume
        # (runs stored before the rotational volume was recorded lack it)
        runs = runs.assign(volume_rotational=runs["volume"])
    identifier = identifier or default_identifier(scene)
    check_identifier(identifier, scene)
    converged = runs[runs["converged"].astype(bool)]
    cleaned, report = clean_runs(converged, **cleaning)
    counts = {"stored": int(len(runs)), "converged": int(len(converged)),
              "valid": int(len(cleaned))}
    if len(cleaned) < min_runs:
        raise ValueError(
            f"Only {len(cleaned)} valid runs in {names} ({len(runs)} "
            f"stored, {len(converged)} converged, {len(report.removed)} "
            f"removed by the cleaning); a table needs at least {min_runs}.")
    records = _densified(cleaned, converged, report, densify)
    # the slivers between the edge radii and the hull (.hull_complement)
    hull = (complement_edges(records) if densify > 1 else records.iloc[:0])
    records = pd.concat([records, hull], ignore_index=True)
    versions = [json.loads(v) or {} for v in cleaned["versions"]]
    fluid = TableFluid(scene.fluid.model, viscosity=scene.fluid.viscosity,
                       m=scene.fluid.m, n=scene.fluid.n)
    base = scene.as_dict()
    for key in ("radius", "emodulus"):
        base.pop(key)
    provenance = {
        "software": "dclab-hyperlut",
        "software_version": __version__,
        "solver_versions": sorted({v.get("dclab-hyperlut", "?")
                                   for v in versions}),
        "ngsolve_version": ", ".join(sorted({v.get("ngsolve", "?")
                                             for v in versions})),
        "method": "steady monolithic ALE fluid-structure interaction, "
                  "NGSolve (dclab_hyperlut.solver)",
        "resolution": scene.resolution,
        "runs_stored": counts["stored"],
        "runs_converged": counts["converged"],
        "runs_valid": counts["valid"],
        "run_stores": [f"{path.name}: "
                       f"{int((cleaned['store'] == rank).sum())} "
                       "valid runs" for rank, path in enumerate(paths)],
        "cleaning": report.summary(),
        "densify": (f"{len(records) - len(hull) - counts['valid']} records "
                    "interpolated "
                    f"between the {counts['valid']} valid runs, {densify} "
                    "times finer than the sampling in log r and log E "
                    "(PCHIP, dclab_hyperlut.solver.tables.densify)"
                    if densify > 1 else "none: the runs alone"),
        "hull_complement": (f"{len(hull)} records on the convex hull "
                            "beyond the smallest and largest radius "
                            "(dclab_hyperlut.solver.tables.hull_complement)"),
        "scene": base,
        "solver_options": sorted({str(o) for o in
                                  cleaned.get("solver_options", [])}),
        "date": datetime.datetime.now(datetime.timezone.utc)
                .strftime("%Y-%m-%d %H:%M:%S UTC"),
    }
    table = LookupTable(
        identifier=identifier, records=records, geometry=scene.geometry,
        channel_width=float(scene.channel_width),
        flow_rate=float(scene.flow_rate), fluid=fluid,
        reference_viscosity=reference_viscosity(
            scene.fluid, scene.channel_width, scene.flow_rate),
        material=TABLE_MATERIAL[scene.material], provenance=provenance,
        source="file")
    if output is None:
        from ...catalog import lut_data_dir
        output = lut_data_dir() / f"{identifier}.h5"
    output = pathlib.Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    path = table.to_hdf5(output)
    return BuiltTable(table=table, path=path, report=report, counts=counts)

"""The run store of a campaign: one HDF5 file, one row per finished run

Every finished run (converged or not, see
:class:`dclab_hyperlut.solver.core.continuation.RunResult`) is appended at once by
:func:`append_runs`: open, append, flush, close. Layout::

    /                      attrs: format, format_version, created,
                           software_version
    /runs                  attrs: rows (number of committed rows),
                           writing (an append is under way)
    /runs/<column>         one resizable 1-D dataset per column,
                           attrs: kind ("float", "int", "bool", "str",
                           "json"), unit
    /runs/contour          optional: the closed contour (z, r) [µm] of
                           each run, flattened (variable length; empty
                           where not stored)

Columns: ``key`` (:func:`run_key`), ``family`` (:func:`family_key`),
``radius`` [µm], ``emodulus`` [kPa], ``stored`` (Unix time [s]), the
scalars of the RunResult (``converged``, ``reason``, ``residual``,
``deform``, ``area_um`` [µm²], ``volume`` [µm³], ``cell_speed``
[m/s], ...; None is stored as NaN), ``scene`` and ``versions`` as JSON.
A field the RunResult gains later becomes a new column (earlier rows
get NaN or "").

Crash safety: an append marks the store as being written (attribute
``writing``), writes the new rows behind the committed ones and
flushes, then raises the ``rows`` attribute (the commit), clears the
mark and flushes again. Readers only read the committed rows, so a
process killed during an append loses that append and nothing before
it; one killed between appends loses nothing. HDF5 has no journal and
refuses to write to a file whose writer was killed mid-write, so the
next append finds the mark (or the write error) and first rewrites the
committed rows to a fresh file (:func:`rebuild_store`, atomic rename).
Only one process (the campaign's parent) writes.

Not-converged runs are stored with ``converged`` False and the
``reason``; they are never valid table points, but their keys let a
resumed campaign skip them.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
import time
from typing import Any, Iterable, Literal

import h5py
import numpy as np
import pandas as pd

from ..._version import __version__
from ..core.run_result import RESULT_UNITS
from ..core.scene import Fluid, Scene
from ..core.surface_bending import SurfaceBending

#: Identifier of the format (root attribute "format")
STORE_FORMAT = "dclab-hyperlut run store"
STORE_FORMAT_VERSION = 1

Kind = Literal["float", "int", "bool", "str", "json"]

#: Kinds of the RunResult fields; unknown fields are inferred
KINDS: dict[str, Kind] = {
    "key": "str", "family": "str", "radius": "float", "emodulus": "float",
    "stored": "float", "scene": "json", "versions": "json",
    "solver_options": "json",
    "converged": "bool", "reason": "str", "iterations": "int",
    "ndof": "int", "continuation_steps": "int", "remeshings": "int",
    "remesh_failures": "int",
}

#: Units of the columns that have one
UNITS = {"radius": "um", "emodulus": "kPa", "stored": "s", **RESULT_UNITS}

#: Significant digits of the floats in the run keys
KEY_DIGITS = 12

_CHUNK = 256


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and floats rounded to :data:`KEY_DIGITS`
    significant digits (the same scene always gives the same text)"""
    def canon(value):
        if isinstance(value, dict):
            return {str(k): canon(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [canon(v) for v in value]
        if isinstance(value, (float, np.floating)):
            return float(f"{float(value):.{KEY_DIGITS}g}")
        if isinstance(value, np.integer):
            return int(value)
        return value
    return json.dumps(canon(obj), sort_keys=True, separators=(",", ":"))


def _scene_dict(scene: Scene | dict) -> dict:
    return scene.as_dict() if isinstance(scene, Scene) else dict(scene)


def run_key(scene: Scene | dict) -> str:
    """Key of a run: hash of its whole scene (radius, modulus, fluid,
    resolution, ...)"""
    text = canonical_json(_scene_dict(scene))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def family_key(scene: Scene | dict) -> str:
    """Key of the campaign a run belongs to: hash of its scene without
    radius and modulus"""
    scene = _scene_dict(scene)
    scene.pop("radius", None)
    scene.pop("emodulus", None)
    return hashlib.sha256(canonical_json(scene).encode()).hexdigest()[:20]


def scene_from_dict(scene: dict | str) -> Scene:
    """The :class:`Scene` of a stored scene (dict or JSON)"""
    if isinstance(scene, str):
        scene = json.loads(scene)
    scene = dict(scene)
    scene["fluid"] = Fluid(**scene["fluid"])
    if scene.get("bending") is not None:
        scene["bending"] = SurfaceBending(**scene["bending"])
    return Scene(**scene)


def run_record(result, contour: bool = False) -> dict:
    """A row of the store from a RunResult (or its ``as_dict``)

    Parameters
    ----------
    result
        :class:`dclab_hyperlut.solver.core.continuation.RunResult` or a dict from its
        ``as_dict(contour=...)``
    contour
        Keep the contour (when the result has one)

    Returns
    -------
    record
        The fields of the result plus ``key``, ``family``, ``radius``
        and ``emodulus``
    """
    rec = dict(result) if isinstance(result, dict) \
        else result.as_dict(contour=contour)
    if not contour:
        rec.pop("contour", None)
    scene = rec["scene"]
    rec.setdefault("key", run_key(scene))
    rec.setdefault("family", family_key(scene))
    rec["radius"] = float(scene["radius"])
    rec["emodulus"] = float(scene["emodulus"])
    return rec


def _kind(name: str, values: list) -> Kind:
    if name in KINDS:
        return KINDS[name]
    for value in values:
        if value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        if isinstance(value, (bool, np.bool_)):
            return "bool"
        if isinstance(value, (int, np.integer)):
            return "int"
        if isinstance(value, (float, np.floating)):
            return "float"
        if isinstance(value, str):
            return "str"
        return "json"
    return "float"


_DTYPES = {"float": np.float64, "int": np.int64, "bool": np.bool_,
           "str": h5py.string_dtype(), "json": h5py.string_dtype()}
_FILL = {"float": np.nan, "int": -1, "bool": False, "str": "",
         "json": "null"}


def _column(kind: Kind, values: list) -> np.ndarray:
    """Values of one column for h5py"""
    if kind == "json":
        return np.array([json.dumps(v, sort_keys=True) for v in values],
                        dtype=object)
    if kind == "str":
        return np.array(["" if v is None else str(v) for v in values],
                        dtype=object)
    fill = _FILL[kind]
    return np.array([fill if v is None else v for v in values],
                    dtype=_DTYPES[kind])


def _open(path: pathlib.Path, mode: str, timeout: float = 30.0):
    """h5py.File, waiting while the writer holds its lock"""
    t0 = time.monotonic()
    while True:
        try:
            return h5py.File(path, mode)
        except BlockingIOError:
            if time.monotonic() - t0 > timeout:
                raise
            time.sleep(0.05)


def append_runs(path: str | os.PathLike, records: Iterable[dict]) -> int:
    """Append finished runs to the store (created if missing), at once

    Parameters
    ----------
    path
        The store (HDF5)
    records
        Rows from :func:`run_record`; a ``contour`` entry (points (z, r)
        [µm]) goes to the contour dataset

    Returns
    -------
    count
        Number of rows appended
    """
    records = list(records)
    if not records:
        return 0
    now = time.time()
    for rec in records:
        rec.setdefault("stored", now)
    path = pathlib.Path(path)
    try:
        _append(path, records)
    except OSError as exc:
        # HDF5 cannot write to a file whose previous writer was killed
        # in the middle of an append (allocation records out of step):
        # rewrite the committed rows, then append again
        if isinstance(exc, BlockingIOError) or not _readable_store(path):
            raise
        rebuild_store(path)
        _append(path, records)
    return len(records)


def _readable_store(path: pathlib.Path) -> bool:
    try:
        with _open(path, "r") as h5:
            return h5.attrs.get("format") == STORE_FORMAT
    except OSError:
        return False


def _append(path: pathlib.Path, records: list[dict]) -> None:
    with _open(path, "a") as h5:
        if "runs" not in h5:
            _initialise(h5)
        dirty = bool(h5["runs"].attrs.get("writing", False))
    if dirty:  # an append was interrupted
        rebuild_store(path)
    with _open(path, "a") as h5:
        grp = h5["runs"]
        grp.attrs["writing"] = True
        h5.flush()
        n0 = int(grp.attrs["rows"])
        n1 = n0 + len(records)
        names = {k for rec in records for k in rec if k != "contour"}
        for name in sorted(names | set(grp) - {"contour"}):
            values = [rec.get(name) for rec in records]
            if name not in grp:
                _create_column(grp, name, _kind(name, values), n0)
            ds = grp[name]
            ds.resize((n1,))
            ds[n0:n1] = _column(ds.attrs["kind"], values)
        if "contour" in grp or any(rec.get("contour") is not None
                                   for rec in records):
            if "contour" not in grp:
                grp.create_dataset("contour", shape=(n0,), maxshape=(None,),
                                   chunks=(_CHUNK,),
                                   dtype=h5py.vlen_dtype(np.float64))
                grp["contour"].attrs["unit"] = "um"
            ds = grp["contour"]
            ds.resize((n1,))
            for i, rec in enumerate(records):
                points = rec.get("contour")
                ds[n0 + i] = (np.asarray(points, dtype=float).ravel()
                              if points is not None else np.zeros(0))
        h5.flush()
        grp.attrs["rows"] = n1  # the commit
        grp.attrs["writing"] = False
        h5.flush()


def _create_column(grp: h5py.Group, name: str, kind: Kind, rows: int
                   ) -> None:
    ds = grp.create_dataset(name, shape=(rows,), maxshape=(None,),
                            chunks=(_CHUNK,), dtype=_DTYPES[kind])
    ds.attrs["kind"] = kind
    if name in UNITS:
        ds.attrs["unit"] = UNITS[name]
    if rows:
        ds[:] = _column(kind, [None] * rows)


def _initialise(h5: h5py.File) -> None:
    h5.attrs["format"] = STORE_FORMAT
    h5.attrs["format_version"] = STORE_FORMAT_VERSION
    h5.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    h5.attrs["software_version"] = __version__
    h5.create_group("runs").attrs["rows"] = 0


def rebuild_store(path: str | os.PathLike) -> None:
    """Rewrite a store with its committed rows only

    Repairs a store whose writer was killed during an append (the
    committed rows stay readable, but HDF5 refuses further writes), and
    drops the space of the interrupted append. The new file replaces
    the old one atomically.

    Parameters
    ----------
    path
        The store
    """
    path = pathlib.Path(path)
    tmp = path.with_name(path.name + ".rebuild.tmp")
    with _open(path, "r") as old, h5py.File(tmp, "w") as new:
        for key, value in old.attrs.items():
            new.attrs[key] = value
        rows = int(old["runs"].attrs["rows"])
        grp = new.create_group("runs")
        for name, ds in old["runs"].items():
            out = grp.create_dataset(name, shape=(rows,), maxshape=(None,),
                                     chunks=(_CHUNK,), dtype=ds.dtype)
            if name == "contour":  # h5py cannot write vlen slices
                for i, points in enumerate(ds[:rows]):
                    out[i] = points
            elif rows:
                out[:] = ds[:rows]
            for key, value in ds.attrs.items():
                out.attrs[key] = value
        grp.attrs["rows"] = rows
        grp.attrs["writing"] = False
    with open(tmp, "rb+") as fd:
        os.fsync(fd.fileno())
    os.replace(tmp, path)


def read_runs(path: str | os.PathLike, contour: bool = False,
              latest: bool = True) -> pd.DataFrame:
    """The committed rows of a store

    Parameters
    ----------
    path
        The store (a missing file reads as no runs)
    contour
        Add the column ``contour`` (arrays of shape (N, 2) [µm], None
        where not stored)
    latest
        Keep only the last row of each key (a run retried with
        ``retry_failed``)

    Returns
    -------
    runs
        One row per run, indexed by the row number in the store;
        ``scene`` and ``versions`` are JSON text
    """
    path = pathlib.Path(path)
    empty = pd.DataFrame({"key": [], "family": [], "radius": [],
                          "emodulus": [], "converged": [], "reason": [],
                          "deform": [], "scene": [], "versions": []})
    if not path.exists():
        return empty
    with _open(path, "r") as h5:
        if h5.attrs.get("format") != STORE_FORMAT:
            raise ValueError(f"'{path}' is not a dclab-hyperlut run store!")
        grp = h5["runs"]
        rows = int(grp.attrs["rows"])
        if not rows:
            return empty
        cols = {}
        for name, ds in grp.items():
            if name == "contour":
                if contour:
                    cols[name] = [c.reshape(-1, 2) if c.size else None
                                  for c in ds[:rows]]
                continue
            kind = ds.attrs["kind"]
            if kind in ("str", "json"):
                cols[name] = ds.asstr()[:rows]
            else:
                cols[name] = ds[:rows]
        if contour and "contour" not in cols:
            cols["contour"] = [None] * rows
    frame = pd.DataFrame(cols, index=pd.RangeIndex(rows, name="row"))
    if latest:
        frame = frame[~frame["key"].duplicated(keep="last")]
    return frame


def stored_keys(path: str | os.PathLike,
                converged_only: bool = False) -> set[str]:
    """Keys of the runs in a store

    Parameters
    ----------
    path
        The store
    converged_only
        Only the keys whose latest run converged
    """
    frame = read_runs(path)
    if converged_only and len(frame):
        frame = frame[frame["converged"].astype(bool)]
    return set(frame["key"])

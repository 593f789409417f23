"""The output of a plain measurement, written with h5py alone

What dclab writes for ``ds.export.hdf5(path, features=[],
filtered=False, basins=True)`` followed by ``RTDCWriter(path,
"append")`` storing a feature, user metadata and logs, step by step as
dclab's ``RTDCWriter`` does it (its ``store_metadata``, ``store_log``,
``store_basin`` without verification, ``store_feature`` of a scalar
feature, ``rectify_metadata`` and ``version_brand``), for the only case
the fast path writes: a plain measurement (see :mod:`.plain`), no
features copied, one scalar feature. The metadata are converted with
dclab's own definitions; tests compare every attribute, dataset,
storage option and log with dclab's output.
"""
from __future__ import annotations

import hashlib
import json
import math
import pathlib
import time
from typing import Any, Mapping

import h5py
import numpy as np
import numpy.typing as npt

from .._dclab_light import submodule
from .._dclab_light import version as dclab_version
from .plain import PlainMeasurement

#: dclab's ``CHUNK_SIZE_BYTES``: chunk size of feature datasets [bytes]
CHUNK_SIZE_BYTES = 1024 ** 2

#: dclab's shortest fixed length of a log line [bytes]
LOG_LINE_BYTES = 100


def _compression() -> Mapping[str, Any]:
    """dclab's default compression, Zstandard level 5"""
    import hdf5plugin
    return hdf5plugin.Zstd(clevel=5)


def software_version(old: str) -> str:
    """dclab's ``version_brand``: "<old> | dclab X.Y.Z" """
    chain = [v.strip() for v in old.split("|")]
    chain = [v for v in chain if v]
    current = f"dclab {dclab_version()}"
    if not chain or chain[-1] != current:
        chain.append(current)
    return " | ".join(chain)


def measurement_identifier(config: Mapping[str, Mapping]) -> str | None:
    """dclab's ``RTDCBase.get_measurement_identifier``"""
    import uuid
    exp = config.get("experiment", {})
    ident = exp.get("run identifier")
    if ident is None:
        parts = [exp.get("time") or None, exp.get("date") or None,
                 config.get("setup", {}).get("identifier") or None]
        if None not in parts:
            md5 = hashlib.md5("_".join(parts).encode())
            ident = str(uuid.UUID(hex=md5.hexdigest()))
    return ident


def _write_text(group: h5py.Group, name: str, lines: list[str],
                compression: Mapping) -> str:
    """dclab's ``RTDCWriter.write_text`` (a new dataset)"""
    data = [line.encode("utf-8") for line in lines]
    width = max([LOG_LINE_BYTES] + [len(b) for b in data])
    group.create_dataset(name, data=np.array(data, dtype=f"S{width}"),
                         maxshape=(None,), chunks=True, fletcher32=True,
                         **compression)
    return name


def _store_metadata(h5: h5py.File, meta: Mapping[str, Mapping]) -> None:
    """dclab's ``RTDCWriter.store_metadata`` (keys checked by
    :mod:`.plain`)"""
    dfn = submodule("definitions")
    meta = {sec: dict(values) for sec, values in meta.items()}
    old = meta.get("setup", {}).get("software version", "") \
        or h5.attrs.get("setup:software version", "")
    meta.setdefault("setup", {})["software version"] = software_version(old)
    for sec, values in meta.items():
        for key, value in values.items():
            if sec == "user":
                h5.attrs[f"{sec}:{key}"] = value
            else:
                h5.attrs[f"{sec}:{key}"] = \
                    dfn.get_config_value_func(sec, key)(value)


def _store_basin(h5: h5py.File, plain: PlainMeasurement,
                 compression: Mapping) -> str:
    """The file basin dclab's export writes for `plain`: the key"""
    data = {
        "description": f"Exported with dclab {dclab_version()}",
        "format": "hdf5",
        "name": "Exported data",
        "type": "file",
        "features": None,
        "mapping": "same",
        "perishable": False,
        "identifier": measurement_identifier(plain.config),
        "paths": [str(plain.path), str(plain.path.name)],
    }
    lines = json.dumps(data, indent=2, sort_keys=True).split("\n")
    key = hashlib.md5("".join(lines).encode("utf-8")).hexdigest()
    return _write_text(h5.require_group("basins"), key, lines, compression)


def _store_scalar_feature(h5: h5py.File, name: str, data: npt.NDArray,
                          compression: Mapping) -> None:
    """dclab's ``RTDCWriter.store_feature`` of a new scalar feature"""
    data = np.atleast_1d(data)
    chunk = max(10, int(math.floor(CHUNK_SIZE_BYTES / data.dtype.itemsize)))
    dset = h5.require_group("events").create_dataset(
        name, shape=data.shape, dtype=data.dtype, maxshape=(None,),
        chunks=(chunk,), fletcher32=True, **compression)
    dset[:] = data
    dset.attrs["min"] = np.nanmin(data)
    dset.attrs["max"] = np.nanmax(data)
    dset.attrs["mean"] = np.nanmean(data)


def export_log() -> tuple[str, list[str]]:
    """The name and lines of the log dclab's export writes"""
    dclab_tuple = submodule("_version").version_tuple
    name = time.strftime("dclab-export_%Y-%m-%d_%H.%M.%S")
    record = {"dclab version": dclab_tuple,
              "kwargs": {"features": [], "filtered": False, "logs": False,
                         "tables": False, "basins": True,
                         "meta_prefix": "src_", "skip_checks": False}}
    return name, json.dumps(record, indent=2, sort_keys=True).split("\n")


def write_output(plain: PlainMeasurement, path: pathlib.Path,
                 feature: str, values: npt.NDArray,
                 user: Mapping[str, Any],
                 logs: Mapping[str, list[str]]) -> None:
    """Write the output of `plain` to `path` (a new file)

    Parameters
    ----------
    plain
        The input
    path
        The output file (must not exist)
    feature, values
        The feature stored (one value per event)
    user
        ``[user]`` metadata stored
    logs
        Log name -> lines, stored after dclab's export log
    """
    comp = _compression()
    meta = {sec: plain.config[sec]
            for sec in submodule("definitions").CFG_METADATA
            if sec in plain.config}
    with h5py.File(path, "w-") as h5:
        # ds.export.hdf5(path, features=[], filtered=False, basins=True)
        _store_metadata(h5, meta)
        log_name, log_lines = export_log()
        _write_text(h5.require_group("logs"), log_name, log_lines, comp)
        _store_basin(h5, plain, comp)
        h5.require_group("events")
        h5.attrs["setup:software version"] = software_version(
            h5.attrs["setup:software version"])
        # RTDCWriter(path, "append"): the feature, user metadata, logs
        _store_scalar_feature(h5, feature, values, comp)
        _store_metadata(h5, {"user": dict(user)})
        for name, lines in logs.items():
            _write_text(h5["logs"], name, lines, comp)
        h5.attrs["experiment:event count"] = len(h5["events"][feature])
        h5.attrs["setup:software version"] = software_version(
            h5.attrs["setup:software version"])

"""Plain measurements, read with h5py alone (no ``import dclab``)

A *plain* measurement is the common case of ``convert``: an HDF5 .rtdc
file of a channel measurement whose ``/events`` group holds ``area_um``
and ``deform`` (and ``temp``) as 1-D float datasets of the same length,
without basins, and whose metadata, root attributes "section:key", are
all keys dclab defines, of the type dclab expects. For such a file,
:func:`open_plain` gives a :class:`PlainMeasurement` that offers what
:func:`dclab_hyperlut.dataset.resolve_settings` and the fingerprint
read from a dclab dataset (``config``, ``in``, ``[]``, ``len``,
``path``), with the metadata converted by dclab's own definitions
(read without importing dclab, see :mod:`dclab_hyperlut._dclab_light`),
so that the values are those dclab would give.

Anything else (basins, other formats, unknown or mistyped metadata, an
``emodulus`` feature, an old dclab export, a feature of another length)
is not plain: :func:`open_plain` returns None and the caller uses dclab.
"""
from __future__ import annotations

import contextlib
import pathlib
from typing import Any, Iterator

import h5py
import numpy as np
import numpy.typing as npt

from .._dclab_light import submodule

#: The top-level HDF5 members a plain measurement may have (its logs and
#: tables are not exported with the basin)
TOP_LEVEL = ("events", "logs", "tables")

#: Features read by the computation; the first two must be there
FEATURES = ("area_um", "deform", "temp")

#: Sections of the metadata that disqualify a file (analysis settings,
#: user metadata: dclab's path handles them)
NOT_PLAIN_SECTIONS = ("user", "calculation", "filtering")


class PlainMeasurement:
    """A plain measurement (see the module docstring), open read-only

    Attributes
    ----------
    path
        Resolved path of the .rtdc file (as dclab's ``ds.path``)
    config
        Metadata: section -> key -> value, converted as dclab does
    features_innate
        The features in ``/events``
    """

    def __init__(self, path: pathlib.Path, h5: h5py.File,
                 config: dict[str, dict[str, Any]], size: int) -> None:
        self.path = path
        self.h5 = h5
        self.config = config
        self.features_innate = sorted(h5["events"])
        self._size = size

    def __len__(self) -> int:
        return self._size

    def __contains__(self, feat: str) -> bool:
        return feat in FEATURES and feat in self.h5["events"]

    def __getitem__(self, feat: str) -> npt.NDArray:
        if feat not in self:
            raise KeyError(feat)
        return self.h5["events"][feat][:]

    def close(self) -> None:
        self.h5.close()


def _metadata(attrs: h5py.AttributeManager) -> dict[str, dict] | None:
    """The metadata as dclab's configuration holds it, None when a key
    is not one dclab defines with the type it expects (dclab would warn
    or drop it)"""
    dfn = submodule("definitions")
    config: dict[str, dict] = {}
    for name, value in attrs.items():
        if name.count(":") != 1:
            return None
        section, key = name.split(":")
        if section in NOT_PLAIN_SECTIONS or section not in dfn.CFG_METADATA \
                or key != key.lower() \
                or not dfn.config_key_exists(section, key):
            return None
        if isinstance(value, bytes):
            value = value.decode("utf-8")
        if value is None or (isinstance(value, str) and not value) \
                or isinstance(value, np.ndarray):
            return None
        typ = dfn.get_config_value_type(section, key)
        if typ is not None and not isinstance(value, typ):
            return None
        config.setdefault(section, {})[key] = \
            dfn.get_config_value_func(section, key)(value)
    return config


def _plain(path: pathlib.Path, h5: h5py.File) -> PlainMeasurement | None:
    if any(name not in TOP_LEVEL for name in h5) or "events" not in h5:
        return None
    events = h5["events"]
    if "emodulus" in events or any(f not in events for f in FEATURES[:2]):
        return None
    config = _metadata(h5.attrs)
    if config is None:
        return None
    size = config.get("experiment", {}).get("event count")
    for feat in FEATURES:
        if feat in events:
            obj = events[feat]
            if not isinstance(obj, h5py.Dataset) or obj.ndim != 1 \
                    or obj.dtype.kind != "f" or obj.shape[0] != size:
                return None
    software = config.get("setup", {}).get("software version", "")
    region = config.get("setup", {}).get("chip region")
    if not size or software.startswith("dclab ") or region != "channel":
        return None  # empty, old dclab export, reservoir: dclab says why
    return PlainMeasurement(path, h5, config, int(size))


@contextlib.contextmanager
def open_plain(path: str | pathlib.Path
               ) -> Iterator[PlainMeasurement | None]:
    """The measurement at `path` if it is plain, else None (also for a
    file h5py cannot open: dclab's path reports why)

    Opened read-only, without file locking, as dclab opens it.
    """
    import hdf5plugin  # noqa: F401 (the filters of dclab's files, as dclab)
    path = pathlib.Path(path).resolve()
    try:
        h5 = h5py.File(path, "r", locking=False)
    except (OSError, ValueError):
        yield None
        return
    try:
        try:
            plain = _plain(path, h5)
        except Exception:  # anything unusual: dclab's path
            plain = None
        yield plain
    finally:
        h5.close()

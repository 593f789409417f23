"""What an output's Young's modulus depends on, hashed

Three parts, stored in the output as ``user:dclab-hyperlut ...``
attributes and compared before an output is skipped:

- "input": the bytes of the features the computation reads (area_um,
  deform, and temp when the temperature comes from it) and the metadata
  it uses (channel width, flow rate, pixel size, medium, temperature,
  chip region, event count); images and every other feature are not
  read;
- "table": the table's content (its file's MD5, or its records');
- "settings": the options of the run (:class:`.settings.ConvertSettings`).
"""
from __future__ import annotations

from dataclasses import dataclass
import hashlib
import json
import pathlib

import numpy as np

#: The metadata the result depends on: (section, key)
METADATA = (("setup", "channel width"), ("setup", "flow rate"),
            ("imaging", "pixel size"), ("setup", "medium"),
            ("setup", "temperature"), ("setup", "chip region"),
            ("experiment", "event count"))

#: Output attribute of each part
ATTRS = {"input": "user:dclab-hyperlut input",
         "table": "user:dclab-hyperlut table",
         "settings": "user:dclab-hyperlut settings"}

#: How a conflict names each part that differs
DIFFERS = {"input": "the input's data or metadata changed",
           "table": "the table differs",
           "settings": "the settings differ"}


@dataclass(frozen=True)
class Fingerprint:
    input: str
    table: str
    settings: str

    def as_attrs(self) -> dict[str, str]:
        return {ATTRS[k]: getattr(self, k) for k in ATTRS}

    def differences(self, other: "Fingerprint") -> list[str]:
        """What differs from `other`, in words"""
        return [DIFFERS[k] for k in ATTRS
                if getattr(self, k) != getattr(other, k)]


def input_digest(ds, arrays: dict[str, np.ndarray]) -> str:
    """MD5 of the feature `arrays` read from `ds` and of its metadata"""
    md5 = hashlib.md5()
    for name in sorted(arrays):
        arr = np.ascontiguousarray(arrays[name])
        md5.update(f"{name} {arr.dtype.str} {arr.shape}".encode())
        md5.update(arr.tobytes())
    meta = {}
    for section, key in METADATA:
        try:
            meta[f"{section}:{key}"] = ds.config[section][key]
        except KeyError:
            meta[f"{section}:{key}"] = None
    md5.update(json.dumps(meta, sort_keys=True, default=str).encode())
    return md5.hexdigest()


def stored(path_out: pathlib.Path) -> Fingerprint | None:
    """The fingerprint of an existing output, None when it has none (not
    ours, an older version's, unreadable)"""
    import h5py
    try:
        with h5py.File(path_out, "r") as h5:
            values = [h5.attrs.get(ATTRS[k]) for k in ATTRS]
    except (OSError, KeyError):
        return None
    if any(v is None for v in values):
        return None
    values = [v.decode() if isinstance(v, bytes) else str(v) for v in values]
    return Fingerprint(*values)

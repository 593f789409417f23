"""One conversion: a measurement's Young's modulus in a new output file

Never raises for a bad input or a failed write: the result says
"failed" and why in one line (with the traceback when `debug`). The
input is opened read-only; the output is written to a temporary file
under the output's lock and renamed when complete.
"""
from __future__ import annotations

import contextlib
from dataclasses import asdict
import errno
import os
import pathlib
import platform
import shutil
import time
import traceback
import warnings

import numpy as np

from .._dclab_light import version as dclab_version
from .._version import __version__
from ..catalog import load_table
from ..dataset import require_features, resolve_settings
from ..errors import DatasetError, describe_error
from ..table import LookupTable, file_digest
from .fingerprint import Fingerprint, input_digest, stored
from .h5out import write_output
from .interrupt import STOP
from .logs import LOG_NAME, json_log, wrap_lines
from .outputs import locked_output, publish, temporary_path
from .plain import PlainMeasurement, open_plain
from .results import FileResult
from .settings import ConvertSettings

#: Whether plain measurements are read and written with h5py alone,
#: without importing dclab (:mod:`.plain`, :mod:`.h5out`); False: every
#: file through dclab
FAST_PATH = True

#: Room an output needs besides its features: metadata, logs [bytes]
OUTPUT_OVERHEAD = 256 * 1024


def table_digest(table: LookupTable) -> str:
    """MD5 of a table's content (its file, else its records)"""
    import hashlib
    if table.path:
        return file_digest(table.path)
    return hashlib.md5(table.records.to_numpy().tobytes()).hexdigest()


def convert_file(path_in: str | pathlib.Path, path_out: str | pathlib.Path,
                 settings: ConvertSettings, force: bool = False,
                 debug: bool = False) -> FileResult:
    """Convert one measurement (see the module docstring)"""
    t0 = time.perf_counter()
    path_in = pathlib.Path(path_in)
    path_out = pathlib.Path(path_out)
    result = FileResult(str(path_in), str(path_out), "failed")
    try:
        if not path_in.is_file():
            raise FileNotFoundError(path_in)
        _make_folder(path_out.parent)
        with locked_output(path_out, stop=lambda: STOP.requested) as lock:
            if lock.waited > 1:
                result.notes.append(f"waited {lock.waited:.0f} s for "
                                    "another run writing this output")
            _convert_locked(path_in, path_out, settings, force, result)
    except Exception as exc:  # one bad file must not stop the batch
        result.status = "failed"
        result.message = describe_failure(exc, path_out)
        if debug:
            result.message += "\n" + traceback.format_exc()
    finally:
        result.seconds = time.perf_counter() - t0
    return result


class OutputFolderError(OSError):
    """The output folder cannot be made or written"""


def _make_folder(folder: pathlib.Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFolderError(f"cannot create output folder {folder} "
                                f"({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK):
        raise OutputFolderError(f"output folder {folder} is not writable")


def _convert_locked(path_in: pathlib.Path, path_out: pathlib.Path,
                    settings: ConvertSettings, force: bool,
                    result: FileResult) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with _open(path_in, settings) as ds:
            if len(ds) == 0:
                raise DatasetError("empty measurement (0 events)")
            require_features(ds)
            job = _read(ds, settings)
            existing = stored(path_out) if path_out.exists() else None
            if path_out.exists() and not force:
                if existing == job["fingerprint"]:
                    result.status = "skipped"
                    result.message = "output exists with the same input, " \
                                     "table and settings"
                    return
                result.status = "conflict"
                result.message = "output exists, but " + (
                    "; ".join(existing.differences(job["fingerprint"]))
                    if existing is not None else
                    "it was not made by this version of dclab-hyperlut") \
                    + "; use --force to overwrite"
                return
            _check_space(path_out.parent, len(ds), path_in, settings)
            if "emodulus" in ds.features_innate:
                result.notes.append("the input's own 'emodulus' feature is "
                                    "shadowed by the output's")
            tmp = temporary_path(path_out)
            try:
                emod = _write_output(ds, tmp, job, settings, caught,
                                     result.notes)
                STOP.check()
                publish(tmp, path_out)
            finally:
                if tmp.exists():
                    tmp.unlink()
    result.status = "converted"
    result.events = len(emod)
    result.valid = int(np.count_nonzero(np.isfinite(emod)))


@contextlib.contextmanager
def _open(path_in: pathlib.Path, settings: ConvertSettings):
    """The input: a :class:`.plain.PlainMeasurement` when the fast path
    applies (:const:`FAST_PATH`, no copied features, a plain file), else
    a dclab dataset"""
    if FAST_PATH and not settings.copy_features:
        with open_plain(path_in) as plain:
            if plain is not None:
                yield plain
                return
    import dclab
    with dclab.new_dataset(path_in) as ds:
        yield ds


def _read(ds, settings: ConvertSettings) -> dict:
    """The features, the resolved settings and the fingerprint"""
    kw = resolve_settings(
        ds, lut_data=settings.lut, medium=settings.medium_argument(),
        temperature=settings.temperature, visc_model=settings.visc_model,
        channel_width=settings.channel_width, flow_rate=settings.flow_rate,
        px_um=settings.px_um)
    source = kw.pop("temperature_source")
    arrays = {"area_um": np.asarray(ds["area_um"]),
              "deform": np.asarray(ds["deform"])}
    if source == "temp feature":
        arrays["temp"] = np.asarray(kw["temperature"])
    table = load_table(kw["lut_data"])
    fingerprint = Fingerprint(input=input_digest(ds, arrays),
                              table=table_digest(table),
                              settings=settings.digest())
    return {"kw": kw, "arrays": arrays, "table": table,
            "temperature source": source, "fingerprint": fingerprint}


def _check_space(folder: pathlib.Path, events: int, path_in: pathlib.Path,
                 settings: ConvertSettings) -> None:
    need = 8 * events + OUTPUT_OVERHEAD
    if settings.copy_features:
        need += path_in.stat().st_size
    free = shutil.disk_usage(folder).free
    if free < need:
        raise OSError(errno.ENOSPC, f"no space left on the output's device "
                      f"({free / 1024**2:.1f} MB free, about "
                      f"{need / 1024**2:.1f} MB needed)")


def _write_output(ds, tmp: pathlib.Path, job: dict,
                  settings: ConvertSettings, caught: list,
                  notes: list[str]) -> np.ndarray:
    """Write the output to `tmp`; the Young's modulus [kPa]"""
    from ..compute import get_emodulus, get_viscosity_for
    kw = job["kw"]
    emod = get_emodulus(deform=job["arrays"]["deform"],
                        area_um=job["arrays"]["area_um"], **kw)
    table = job["table"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        visc = get_viscosity_for(kw["medium"], kw["channel_width"],
                                 kw["flow_rate"], kw["temperature"],
                                 kw["visc_model"])
    record = {
        "dclab-hyperlut version": __version__,
        "dclab version": dclab_version(),
        "numpy version": np.__version__,
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "input": {"name": pathlib.Path(ds.path).name,
                  "md5 (features read, metadata)":
                      job["fingerprint"].input},
        "lut": {"identifier": table.identifier, "source": table.source,
                "md5": job["fingerprint"].table},
        "medium": str(kw["medium"]),
        "viscosity model": kw["visc_model"],
        "viscosity [mPa s]": _summary(visc),
        "temperature source": job["temperature source"],
        "channel width [um]": kw["channel_width"],
        "flow rate [uL/s]": kw["flow_rate"],
        "pixel size [um]": kw["px_um"],
        "features": "copied" if settings.copy_features else "file basin",
        "events with a modulus": int(np.count_nonzero(np.isfinite(emod))),
        "settings": asdict(settings),
        "settings md5": job["fingerprint"].settings,
        "notes": list(notes),
    }
    warn_lines = [f"{w.category.__name__}: {w.message}" for w in caught]
    user = {key.split(":", 1)[1]: value
            for key, value in job["fingerprint"].as_attrs().items()}
    logs = {LOG_NAME: json_log(record),
            LOG_NAME + "-warnings": wrap_lines(warn_lines)
            or ["no warnings"]}
    if isinstance(ds, PlainMeasurement):
        write_output(ds, tmp, "emodulus", emod, user, logs)
    else:
        _write_with_dclab(ds, tmp, emod, user, logs, settings)
    return emod


def _write_with_dclab(ds, tmp: pathlib.Path, emod: np.ndarray,
                      user: dict, logs: dict[str, list[str]],
                      settings: ConvertSettings) -> None:
    """dclab's export of `ds` (a basin, or the copied features) and the
    modulus, user metadata and logs appended with its RTDCWriter"""
    from dclab.rtdc_dataset import RTDCWriter
    if settings.copy_features:
        feats = [f for f in ds.features_innate + ds.features_basin
                 if f != "emodulus"]
        ds.export.hdf5(tmp, features=sorted(set(feats)), filtered=False,
                       logs=True, tables=True, basins=False, override=True)
    else:
        ds.export.hdf5(tmp, features=[], filtered=False, basins=True,
                       override=True)
    with RTDCWriter(tmp, mode="append") as hw:
        hw.store_feature("emodulus", emod)
        hw.store_metadata({"user": user})
        for name, lines in logs.items():
            hw.store_log(name, lines)


def _summary(values):
    """A number, or the median and range of per-event values"""
    arr = np.asarray(values, dtype=float)
    if not arr.ndim:
        return float(arr)
    finite = arr[np.isfinite(arr)]
    if not finite.size:
        return None
    return {"median": float(np.median(finite)), "min": float(finite.min()),
            "max": float(finite.max())}


def describe_failure(exc: BaseException, path_out: pathlib.Path) -> str:
    """One line naming why a conversion failed (the input's path is said
    by the caller)"""
    text = str(exc)
    code = getattr(exc, "errno", None)
    if code == errno.ENOSPC or "No space left on device" in text \
            or "errno = 28" in text:
        detail = getattr(exc, "strerror", None) or ""
        if "MB needed" not in detail:
            detail = "no space left on the output's device"
        return f"cannot write {path_out.name}: {detail} ({path_out.parent})"
    if code == errno.EDQUOT or "Disk quota exceeded" in text:
        return f"cannot write {path_out.name}: disk quota exceeded"
    if code == errno.EIO:
        return f"cannot write {path_out.name}: I/O error"
    if isinstance(exc, OutputFolderError):
        return str(exc)
    return describe_error(exc)

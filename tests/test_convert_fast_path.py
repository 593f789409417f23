"""convert's fast path (h5py alone, no dclab) writes what dclab's path
writes: attributes, datasets and their storage, logs (but for dates),
basins as dclab resolves them; and a convert process on it does not
import dclab"""
from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

import h5py
import hdf5plugin  # noqa: F401 (reading dclab's Zstandard datasets)
import numpy as np
import pytest

from dclab_hyperlut.convert import file as convert_module
from dclab_hyperlut.convert.file import convert_file
from dclab_hyperlut.convert.plain import open_plain
from dclab_hyperlut.convert.settings import ConvertSettings
from dclab_hyperlut.example import write_example_rtdc

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _is_plain(path: pathlib.Path) -> bool:
    with open_plain(path) as plain:
        return plain is not None


def _convert(path_in, folder, fast: bool, monkeypatch, **kw):
    monkeypatch.setattr(convert_module, "FAST_PATH", fast)
    out = pathlib.Path(folder) / (pathlib.Path(path_in).stem + "_out.rtdc")
    res = convert_file(path_in, out, ConvertSettings(
        lut=kw.pop("lut", "HE-3D-FEM-22"), **kw), debug=True)
    assert res.status == "converted", res.message
    return out


def _dump(path: pathlib.Path) -> dict:
    """Everything stored in an output, dates taken out"""
    out = {}
    with h5py.File(path) as h5:
        out["attrs"] = {k: (v, type(v)) for k, v in h5.attrs.items()}

        def visit(name, obj):
            if not isinstance(obj, h5py.Dataset):
                return
            data = obj[()]
            if name == "logs/dclab-hyperlut":
                data = np.array([ln for ln in data if b'"date":' not in ln])
            key = re.sub(r"dclab-export_[\d\-_.]+$", "dclab-export_DATE",
                         name)
            out[key] = {"data": data, "dtype": obj.dtype,
                        "shape": obj.shape, "chunks": obj.chunks,
                        "maxshape": obj.maxshape,
                        "filters": obj._filters,
                        "fletcher32": obj.fletcher32,
                        "attrs": dict(obj.attrs)}
        h5.visititems(visit)
    return out


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and set(a) == set(b) \
            and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple) and not isinstance(a, np.ndarray):
        return isinstance(b, tuple) and len(a) == len(b) \
            and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (np.ndarray, np.generic, float)):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and np.array_equal(
            a, b, equal_nan=a.dtype.kind == "f")
    return a == b


def assert_same_output(fast: pathlib.Path, slow: pathlib.Path) -> None:
    import dclab
    from dclab.rtdc_dataset import check_dataset
    a, b = _dump(fast), _dump(slow)
    assert set(a) == set(b)
    for key in a:
        if key == "attrs":
            assert set(a[key]) == set(b[key])
            for name in a[key]:
                assert _same(a[key][name], b[key][name]), name
        else:
            assert _same(a[key], b[key]), key
    violations, alerts, _ = check_dataset(fast)
    assert violations == [] and alerts == []
    with dclab.new_dataset(fast) as ds_a, dclab.new_dataset(slow) as ds_b:
        assert sorted(ds_a.features) == sorted(ds_b.features)
        assert len(ds_a.basins) == len(ds_b.basins) == 1
        for feat in ds_a.features_loaded + ds_a.features_basin:
            if ds_a.config and feat in ds_b and \
                    dclab.dfn.scalar_feature_exists(feat):
                assert np.array_equal(ds_a[feat], ds_b[feat],
                                      equal_nan=True), feat


@pytest.fixture
def example(tmp_path) -> pathlib.Path:
    (tmp_path / "in").mkdir()
    return write_example_rtdc(tmp_path / "in" / "example.rtdc", size=3000,
                              seed=3)


def test_fast_path_equals_dclab_path_temp_feature(example, tmp_path,
                                                  monkeypatch):
    assert _is_plain(example)
    fast = _convert(example, tmp_path / "fast", True, monkeypatch)
    slow = _convert(example, tmp_path / "slow", False, monkeypatch)
    assert_same_output(fast, slow)


def test_fast_path_equals_dclab_path_setup_temperature(example, tmp_path,
                                                       monkeypatch):
    with h5py.File(example, "a") as h5:
        del h5["events/temp"]
    assert _is_plain(example)
    fast = _convert(example, tmp_path / "fast", True, monkeypatch)
    slow = _convert(example, tmp_path / "slow", False, monkeypatch)
    assert_same_output(fast, slow)
    with h5py.File(fast) as h5:
        assert any(b"setup:temperature" in ln
                   for ln in h5["logs/dclab-hyperlut"][:])


def test_fast_path_equals_dclab_path_with_warnings(example, tmp_path,
                                                   monkeypatch):
    """a temperature out of the model's range: the same warnings log"""
    kw = dict(temperature=45.0, lut="HE-2D-FEM-22")
    fast = _convert(example, tmp_path / "fast", True, monkeypatch, **kw)
    slow = _convert(example, tmp_path / "slow", False, monkeypatch, **kw)
    assert_same_output(fast, slow)
    with h5py.File(fast) as h5:
        assert b"TemperatureOutOfRangeWarning" in \
            b"".join(h5["logs/dclab-hyperlut-warnings"][:])


def test_not_plain_inputs_use_dclab(example, tmp_path, monkeypatch):
    """basin-only inputs, unknown metadata, reservoir: not plain"""
    out = _convert(example, tmp_path / "o", True, monkeypatch)
    assert not _is_plain(out)  # an output: a basin, no deform
    for name, value in (("setup:chip region", "reservoir"),
                        ("setup:no such key", 1.0),
                        ("user:note", "x")):
        path = tmp_path / f"{name.split(':')[1]}.rtdc"
        path.write_bytes(example.read_bytes())
        with h5py.File(path, "a") as h5:
            h5.attrs[name] = value
        assert not _is_plain(path), name


@pytest.mark.parametrize("stem", ["fmt-hdf5_fl_2018",
                                  "fmt-hdf5_reference_2025",
                                  "fmt-hdf5_wide-channel_2023",
                                  "fmt-hdf5_image-mask-blood_2021",
                                  "fmt-hdf5_mask-contour_2018",
                                  "fmt-hdf5_fl-no-contour_2019"])
def test_fast_path_equals_dclab_path_real(stem, shared_rtdc, tmp_path,
                                          monkeypatch):
    path = shared_rtdc(stem)
    if not _is_plain(path):
        pytest.skip(f"{path.name} is not plain: dclab's path converts it")
    kw = {}
    with h5py.File(path) as h5:
        if "setup:medium" not in h5.attrs or \
                h5.attrs["setup:medium"] in ("other", "unknown"):
            kw["medium"] = "0.59% MC-PBS"
        if "setup:temperature" not in h5.attrs and "temp" not in h5["events"]:
            kw["temperature"] = 23.0
    fast = _convert(path, tmp_path / "fast", True, monkeypatch, **kw)
    slow = _convert(path, tmp_path / "slow", False, monkeypatch, **kw)
    assert_same_output(fast, slow)


def test_convert_process_does_not_import_dclab(example, tmp_path):
    """the parent and its worker, the table's grid cached: no dclab,
    SciPy or pandas module imported (the first run builds the grid)"""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for out in ("first", "second"):
        proc = subprocess.run(
            [sys.executable, "-X", "importtime", "-m", "dclab_hyperlut",
             "convert", "--no-progress", "-j", "1", "-o",
             str(tmp_path / out), str(example)], env=env,
            capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert (tmp_path / out / "example_hyperlut.rtdc").exists()
    imported = [ln.rsplit("|", 1)[1].strip()
                for ln in proc.stderr.splitlines()
                if ln.startswith("import time:")]
    assert "dclab_hyperlut.convert.plain" in imported
    heavy = [m for m in imported if m.split(".")[0] in
             ("dclab", "scipy", "pandas")]
    assert heavy == []


def test_light_submodule_falls_back_to_dclab(monkeypatch):
    """a dclab whose light submodule cannot load on its own (it imports
    more): the submodule comes from ``import dclab``, the same values"""
    import importlib
    import sys

    from dclab_hyperlut import _dclab_light
    real = importlib.import_module

    def failing(name, *args):
        if name.startswith(_dclab_light.ALIAS):
            raise ImportError("imports beyond the light submodules")
        return real(name, *args)

    monkeypatch.setattr(_dclab_light, "dclab_imported", lambda: False)
    monkeypatch.setattr(_dclab_light.importlib, "import_module", failing)
    mod = _dclab_light.submodule("definitions")
    assert mod is sys.modules["dclab.definitions"]
    assert "setup" in mod.CFG_METADATA

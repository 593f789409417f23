"""dclab-hyperlut convert: outputs, safety, bad input, interruption"""
import hashlib
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import dclab
from dclab.rtdc_dataset import check_dataset
import h5py
import numpy as np
import pytest

import dclab_hyperlut as dh
from dclab_hyperlut import cli
from dclab_hyperlut.convert import convert
from dclab_hyperlut.convert.outputs import temporary_files
from dclab_hyperlut.example import write_example_rtdc

from conftest import SHARED_MEASUREMENTS


def sha256(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


@pytest.fixture
def folder(tmp_path):
    """Two small synthetic measurements, one in a subfolder"""
    write_example_rtdc(tmp_path / "m1.rtdc", size=3000, seed=1)
    (tmp_path / "day2").mkdir()
    write_example_rtdc(tmp_path / "day2" / "m2.rtdc", size=2000, seed=2)
    return tmp_path


def edit_attrs(path, **changes):
    """Change (value) or delete (None) root attributes of an .rtdc file"""
    with h5py.File(path, "a") as h5:
        for key, value in changes.items():
            key = key.replace("__", ":").replace("_", " ")
            if value is None:
                del h5.attrs[key]
            else:
                h5.attrs[key] = value


def test_convert_outputs(folder):
    hashes = {p: sha256(p) for p in folder.rglob("*.rtdc")}
    summary = convert([folder], recursive=True, jobs=1)
    assert summary.count("converted") == 2 and summary.ok
    out = folder / "day2" / "m2_hyperlut.rtdc"
    assert out.exists()
    with dclab.new_dataset(folder / "day2" / "m2.rtdc") as ds_in, \
            dclab.new_dataset(out) as ds:
        assert ds.features_innate == ["emodulus"]
        # every other feature through the basin
        for feat in ("area_um", "deform", "temp"):
            np.testing.assert_array_equal(ds[feat], ds_in[feat])
        np.testing.assert_array_equal(ds["emodulus"], dh.emodulus(ds_in))
        assert ds.config["setup"]["channel width"] == 20
        assert ds.config["setup"]["medium"] == "0.59% MC-PBS"
        logs = ds.logs
        assert {"dclab-hyperlut", "dclab-hyperlut-warnings"} <= set(logs)
        assert max(len(ln) for ln in logs["dclab-hyperlut"]) <= 100
        text = "\n".join(logs["dclab-hyperlut"])
        # the default table
        assert f'"identifier": "{dh.default_lut()}"' in text
        assert '"temperature source": "temp feature"' in text
    violations, alerts, _ = check_dataset(out)
    assert violations == [] and alerts == []
    # inputs untouched, byte for byte
    assert {p: sha256(p) for p in hashes} == hashes


def test_skip_conflict_force(folder):
    first = convert([folder / "m1.rtdc"], jobs=1)
    assert first.count("converted") == 1
    again = convert([folder / "m1.rtdc"], jobs=1)
    assert again.count("skipped") == 1 and again.ok
    other = convert([folder / "m1.rtdc"], temperature=25.0, jobs=1)
    assert other.count("conflict") == 1 and not other.ok
    forced = convert([folder / "m1.rtdc"], temperature=25.0, force=True,
                     jobs=1)
    assert forced.count("converted") == 1
    with dclab.new_dataset(folder / "m1_hyperlut.rtdc") as ds:
        assert '"temperature source": "argument"' in \
            "\n".join(ds.logs["dclab-hyperlut"])


def test_output_dir_mirrors_tree_and_skips_outputs(folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    convert([folder], recursive=True, jobs=1)  # outputs next to inputs
    summary = convert([folder], recursive=True, output_dir=out, jobs=2)
    assert summary.count("converted") == 2  # our outputs are not inputs
    assert (out / "m1_hyperlut.rtdc").exists()
    assert (out / "day2" / "m2_hyperlut.rtdc").exists()
    with dclab.new_dataset(out / "day2" / "m2_hyperlut.rtdc") as ds:
        assert "area_um" in ds  # basin found from another folder


def test_copy_features(folder):
    convert([folder / "m1.rtdc"], copy_features=True, jobs=1)
    with dclab.new_dataset(folder / "m1_hyperlut.rtdc") as ds:
        assert set(ds.features_innate) >= {"area_um", "deform", "temp",
                                           "emodulus"}
        assert not ds.basins


def test_settings_options(folder):
    convert([folder / "m1.rtdc"], medium="CellCarrier", temperature=23.0,
            visc_model="herold-2017", px_um=0.25, jobs=1)
    with dclab.new_dataset(folder / "m1.rtdc") as ds_in:
        ref = dh.get_emodulus(ds_in["deform"], ds_in["area_um"],
                              medium="CellCarrier", channel_width=20,
                              flow_rate=0.04, px_um=0.25, temperature=23.0,
                              lut_data=dh.default_lut(),
                              visc_model="herold-2017")
    with dclab.new_dataset(folder / "m1_hyperlut.rtdc") as ds:
        np.testing.assert_array_equal(ds["emodulus"], ref)
    convert([folder / "m1.rtdc"], power_law=(0.4057, 0.6039), force=True,
            lut_data="HE-2D-FEM-22", jobs=1)
    with dclab.new_dataset(folder / "m1_hyperlut.rtdc") as ds:
        text = "\n".join(ds.logs["dclab-hyperlut"])
        assert "PowerLaw(m=0.4057, n=0.6039)" in text
        assert '"identifier": "HE-2D-FEM-22"' in text


# bad input ---------------------------------------------------------------

def bad_inputs(tmp_path):
    """name -> (path, part of the expected message)"""
    cases = {}
    p = tmp_path / "text.rtdc"
    p.write_text("this is not HDF5")
    cases["not hdf5"] = (p, "not an HDF5 file")
    good = write_example_rtdc(tmp_path / "good.rtdc", size=1000)
    p = tmp_path / "truncated.rtdc"
    p.write_bytes(good.read_bytes()[:20000])
    cases["truncated"] = (p, "truncated HDF5")
    p = tmp_path / "no_deform.rtdc"
    shutil.copy(good, p)
    with h5py.File(p, "a") as h5:
        del h5["events/deform"]
    cases["no deform"] = (p, "no 'deform' feature")
    p = tmp_path / "no_area.rtdc"
    shutil.copy(good, p)
    with h5py.File(p, "a") as h5:
        del h5["events/area_um"]
    cases["no area"] = (p, "no 'area_um' feature")
    p = tmp_path / "reservoir.rtdc"
    shutil.copy(good, p)
    edit_attrs(p, setup__chip_region="reservoir")
    cases["reservoir"] = (p, "reservoir measurement")
    for key, label in (("setup__channel_width", "channel width"),
                       ("setup__flow_rate", "flow rate"),
                       ("imaging__pixel_size", "pixel size")):
        p = tmp_path / f"no_{key}.rtdc"
        shutil.copy(good, p)
        edit_attrs(p, **{key: None})
        cases[f"no {label}"] = (p, f"'{label}'")
    p = tmp_path / "other_medium.rtdc"
    shutil.copy(good, p)
    edit_attrs(p, setup__medium="other")
    cases["unknown medium"] = (p, "medium 'other' is unknown")
    p = tmp_path / "empty.rtdc"
    shutil.copy(good, p)
    with h5py.File(p, "a") as h5:
        for name in list(h5["events"]):
            del h5["events"][name]
            h5["events"].create_dataset(name, data=np.zeros(0))
        h5.attrs["experiment:event count"] = 0
    cases["empty"] = (p, "empty measurement")
    good.unlink()
    return cases


def test_bad_inputs(tmp_path):
    cases = bad_inputs(tmp_path)
    hashes = {name: sha256(p) for name, (p, _) in cases.items()}
    summary = convert([tmp_path], jobs=2)
    by_path = {r.path_in: r for r in summary.results}
    assert len(by_path) == len(cases)
    for name, (path, message) in cases.items():
        res = by_path[str(path.absolute())]
        assert res.status == "failed", name
        assert message in res.message, (name, res.message)
        assert "\n" not in res.message and "Traceback" not in res.message
        assert not (path.parent / (path.stem + "_hyperlut.rtdc")).exists()
        assert sha256(path) == hashes[name], name
    assert not list(tmp_path.glob(".*hyperlut-tmp*"))


def test_missing_metadata_given_as_options(tmp_path):
    p = write_example_rtdc(tmp_path / "m.rtdc", size=1000)
    edit_attrs(p, setup__channel_width=None, setup__flow_rate=None,
               imaging__pixel_size=None, setup__medium="other")
    assert convert([p], jobs=1).count("failed") == 1
    summary = convert([p], jobs=1, channel_width=20.0, flow_rate=0.04,
                      px_um=0.34, viscosity=6.2)
    assert summary.count("converted") == 1, summary.results[0].message


def test_temperature_out_of_range_is_logged(tmp_path):
    p = write_example_rtdc(tmp_path / "m.rtdc", size=1000)
    summary = convert([p], temperature=40.0, jobs=1)
    assert summary.count("converted") == 1
    with dclab.new_dataset(tmp_path / "m_hyperlut.rtdc") as ds:
        warn = "\n".join(ds.logs["dclab-hyperlut-warnings"])
        assert "TemperatureOutOfRangeWarning" in warn
        assert max(len(ln) for ln in ds.logs["dclab-hyperlut-warnings"]) \
            <= 100


def test_output_folder_not_writable(tmp_path):
    p = write_example_rtdc(tmp_path / "m.rtdc", size=1000)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    summary = convert([p], output_dir=blocker / "out", jobs=1)
    res, = summary.results
    assert res.status == "failed"
    assert "cannot create output folder" in res.message


def test_cli_exit_codes_and_messages(folder, capsys, tmp_path_factory):
    bad = tmp_path_factory.mktemp("bad") / "x.rtdc"
    bad.write_text("junk")
    code = cli.main(["convert", str(folder / "m1.rtdc"), str(bad),
                     "--no-progress", "-j", "1"])
    out, err = capsys.readouterr()
    assert code == 1
    assert f"FAILED: {bad}: not an HDF5 file" in err
    assert "Traceback" not in err
    assert "1 converted, 0 skipped, 0 conflicts, 1 failed" in out
    code = cli.main(["convert", str(folder / "m1.rtdc"), "--no-progress"])
    assert code == 0
    assert "skipped" in capsys.readouterr().out
    code = cli.main(["convert", str(folder / "m1.rtdc"), "--lut", "nope",
                     "--no-progress"])
    assert code == 1
    assert "Unknown LUT 'nope'" in capsys.readouterr().err


def test_progress_bar_parallel(tmp_path, capsys):
    for i in range(3):
        write_example_rtdc(tmp_path / f"big{i}.rtdc", size=200000, seed=i)
    summary = convert([tmp_path], jobs=2, progress=True)
    assert summary.count("converted") == 3
    err = capsys.readouterr().err
    assert "3/3" in err and "events/s" in err
    assert summary.events == 600000


# interruption ------------------------------------------------------------

def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_interrupted_run_leaves_no_output_and_rerun_works(tmp_path, sig):
    path = write_example_rtdc(tmp_path / "big.rtdc", size=3_000_000)
    digest = sha256(path)
    out = tmp_path / "big_hyperlut.rtdc"
    # a user's Ctrl-C: the default SIGINT action in the child, also when
    # this test runs in a background job (which ignores SIGINT, and a
    # Python started so keeps ignoring it)
    proc = subprocess.Popen([sys.executable, "-m", "dclab_hyperlut",
                             "convert", str(path), "--no-progress", "-j",
                             "1"], stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint)
    t0 = time.time()
    while not temporary_files(out) and time.time() - t0 < 60:
        if proc.poll() is not None:
            pytest.fail("conversion ended before it could be interrupted")
        time.sleep(0.005)
    assert temporary_files(out)  # written by the worker
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert not out.exists()  # nothing that looks complete
    if sig == signal.SIGINT:
        # also when h5py drops the KeyboardInterrupt in a weakref callback
        assert proc.returncode == 130, err.decode()[-2000:]
        assert b"Interrupted by SIGINT" in err
        assert not temporary_files(out)  # cleaned up on the way out
    else:
        assert proc.returncode == -signal.SIGKILL
    assert sha256(path) == digest
    summary = convert([path], jobs=1)
    assert summary.count("converted") == 1
    assert not temporary_files(out)  # stale temporary file removed
    with dclab.new_dataset(out) as ds:
        assert len(ds) == 3_000_000 and "emodulus" in ds


# real measurements -------------------------------------------------------

@pytest.mark.filterwarnings(
    "ignore::dclab_hyperlut.YoungsModulusLookupTableExceededWarning")
def test_real_measurements(shared_rtdc, tmp_path):
    folder = tmp_path / "real"
    (folder / "sub").mkdir(parents=True)
    for i, stem in enumerate(SHARED_MEASUREMENTS):
        src = shared_rtdc(stem)
        shutil.copy(src, (folder / "sub" if i % 2 else folder) / src.name)
    hashes = {p: sha256(p) for p in folder.rglob("*.rtdc")}
    # four of them have no temperature at all
    summary = convert([folder], recursive=True, jobs=2)
    failed = [r for r in summary.results if r.status == "failed"]
    assert len(failed) == 4
    assert all("no temperature" in r.message for r in failed)
    summary = convert([folder], recursive=True, jobs=2, temperature=24.0,
                      force=True)
    assert summary.count("converted") == 6, [r.message for r in
                                             summary.results]
    for res in summary.results:
        with dclab.new_dataset(res.path_in) as ds_in, \
                dclab.new_dataset(res.path_out) as ds:
            np.testing.assert_array_equal(
                ds["emodulus"], dh.emodulus(ds_in, temperature=24.0))
            assert "deform" in ds and len(ds) == len(ds_in)
        violations, _, _ = check_dataset(res.path_out)
        assert violations == []
    assert {p: sha256(p) for p in hashes} == hashes


def test_interrupt_dropped_by_a_callback_still_stops(tmp_path, monkeypatch):
    """A stop request whose KeyboardInterrupt is dropped (Python drops one
    raised inside a weakref callback) still keeps the output from being
    published: the worker's flag is checked before the rename"""
    from dclab_hyperlut.convert import file as conv_file
    from dclab_hyperlut.convert.interrupt import STOP
    path = write_example_rtdc(tmp_path / "m.rtdc", size=1000)
    out = tmp_path / "m_hyperlut.rtdc"
    write = conv_file._write_output

    def write_then_interrupt(*args):
        emod = write(*args)
        try:
            STOP.handler(signal.SIGTERM, None)
        except KeyboardInterrupt:  # dropped, as in a callback
            pass
        return emod

    monkeypatch.setattr(conv_file, "_write_output", write_then_interrupt)
    res, = convert([path], jobs=1).results  # the worker inherits the patch
    assert res.status == "failed" and "stopped by SIGTERM" in res.message
    assert not out.exists()
    assert temporary_files(out) == []
    monkeypatch.setattr(conv_file, "_write_output", write)
    assert convert([path], jobs=1).count("converted") == 1

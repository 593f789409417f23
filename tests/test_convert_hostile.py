"""dclab-hyperlut convert under collisions, full disks, edited inputs,
signals, concurrent runs and kills: real processes, real signals, real
(small) file systems"""
from __future__ import annotations

import hashlib
import os
import pathlib
import random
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
from dclab_hyperlut.convert import convert
from dclab_hyperlut.convert.outputs import temporary_files, temporary_path
from dclab_hyperlut.example import write_example_rtdc

CLI = [sys.executable, "-m", "dclab_hyperlut", "convert", "--no-progress"]


def sha256(path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def children(pid: int) -> list[int]:
    """Live processes whose parent is `pid` (from /proc)"""
    out = []
    for entry in pathlib.Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def wait_for(condition, timeout: float = 60.0, proc=None) -> None:
    t0 = time.monotonic()
    while not condition():
        if proc is not None and proc.poll() is not None:
            pytest.fail("the run ended before the condition was met")
        if time.monotonic() - t0 > timeout:
            pytest.fail("timed out")
        time.sleep(0.01)


def default_signals():
    for sig in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)


def run_cli(*args, **kw):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True,
                          text=True, **kw)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """One synthetic measurement to copy from"""
    return write_example_rtdc(tmp_path_factory.mktemp("src") / "m.rtdc",
                              size=2000, seed=3)


# 1. two inputs, one output --------------------------------------------
def test_same_stem_same_output_folder_is_a_conflict(tmp_path, source):
    for sub in ("d1", "d2"):
        (tmp_path / sub).mkdir()
        shutil.copy(source, tmp_path / sub / "a.rtdc")
    for args in ([tmp_path / "d1" / "a.rtdc", tmp_path / "d2" / "a.rtdc"],
                 [tmp_path / "d1", tmp_path / "d2"]):
        proc = run_cli(*args, "-o", tmp_path / "out", "-j", "2")
        assert proc.returncode == 1
        lines = [ln for ln in proc.stderr.splitlines()
                 if ln.startswith("CONFLICT")]
        assert len(lines) == 2
        assert all("d1" in ln and "d2" in ln for ln in lines)
        assert not (tmp_path / "out" / "a_hyperlut.rtdc").exists()


# 2. a full disk ---------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    """A 4 MB tmpfs (needs mount rights: skipped without)"""
    mnt = tmp_path / "small"
    mnt.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs",
                           str(mnt)], capture_output=True)
    if proc.returncode:
        pytest.skip(f"cannot mount a small tmpfs here: "
                    f"{proc.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)])


@pytest.mark.parametrize("jobs", [1, 2])
def test_full_disk_fails_per_file(tmp_path, small_disk, jobs):
    files = []
    for i, size in enumerate((20_000, 600_000, 20_000)):
        files.append(write_example_rtdc(tmp_path / f"m{i}.rtdc", size=size,
                                        seed=i))
    proc = run_cli(*files, "-o", small_disk, "-j", jobs)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    failed = [ln for ln in proc.stderr.splitlines()
              if ln.startswith("FAILED")]
    assert len(failed) == 1 and "m1.rtdc" in failed[0]
    assert "no space left" in failed[0]
    assert "2 converted" in proc.stdout and "1 failed" in proc.stdout
    assert sorted(p.name for p in small_disk.iterdir()) == [
        "m0_hyperlut.rtdc", "m2_hyperlut.rtdc"]  # no temporary, no lock
    for name in ("m0", "m2"):
        with dclab.new_dataset(small_disk / f"{name}_hyperlut.rtdc") as ds:
            assert np.isfinite(ds["emodulus"]).any()


def test_write_errors_are_one_line():
    """HDF5's own errors of a full disk (as h5py raises them) and the
    operating system's name the reason in one line"""
    import errno

    from dclab_hyperlut.convert.file import describe_failure
    out = pathlib.Path("/data/out/m_hyperlut.rtdc")
    hdf5 = RuntimeError("Can't decrement id ref count (file write failed: "
                        "time = ..., errno = 28, error message = 'No space "
                        "left on device', buf = 0x5)")
    assert describe_failure(hdf5, out) == (
        "cannot write m_hyperlut.rtdc: no space left on the output's "
        "device (/data/out)")
    quota = OSError(errno.EDQUOT, "Disk quota exceeded")
    assert describe_failure(quota, out) == \
        "cannot write m_hyperlut.rtdc: disk quota exceeded"


def test_crashed_worker_fails_its_file_only(tmp_path, source):
    """A worker killed from outside (as a crash inside HDF5 would) fails
    its file; the other files are converted, the summary printed"""
    big = write_example_rtdc(tmp_path / "big.rtdc", size=3_000_000)
    small = [shutil.copy(source, tmp_path / f"s{i}.rtdc") for i in range(3)]
    proc = subprocess.Popen(CLI + [str(big), *map(str, small), "-j", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    out = tmp_path / "big_hyperlut.rtdc"
    wait_for(lambda: temporary_files(out), proc=proc)
    worker = int(temporary_files(out)[0].name.split(".")[2])
    os.kill(worker, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert "Traceback" not in stderr
    assert f"FAILED: {big}: the worker process was killed by signal 9" \
        in stderr
    assert "3 converted" in stdout and "1 failed" in stdout
    assert not out.exists() and not temporary_files(out)


# 3. an input edited after its conversion --------------------------------
def test_edited_input_is_not_skipped(tmp_path, source):
    path = shutil.copy(source, tmp_path / "m.rtdc")
    assert convert([path], jobs=1).count("converted") == 1
    with h5py.File(path, "a") as h5:  # same size, one value rewritten
        h5["events/deform"][1500] += 0.01
    res, = convert([path], jobs=1).results
    assert res.status == "conflict"
    assert "the input's data or metadata changed" in res.message
    assert "table" not in res.message and "settings" not in res.message
    res, = convert([path], jobs=1, force=True).results
    assert res.status == "converted"
    with dclab.new_dataset(path) as ds_in, \
            dclab.new_dataset(tmp_path / "m_hyperlut.rtdc") as ds:
        np.testing.assert_array_equal(ds["emodulus"], dh.emodulus(ds_in))
    # and a conflict says what else differs
    res, = convert([path], jobs=1, lut_data="HE-2D-FEM-22").results
    assert res.status == "conflict"
    assert "the table differs" in res.message
    assert "the settings differ" in res.message
    assert "input" not in res.message.split("but")[1]


# 4. signals -------------------------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM,
                                 signal.SIGHUP])
def test_signal_to_the_parent_stops_every_worker(tmp_path, sig):
    files = [write_example_rtdc(tmp_path / f"m{i}.rtdc", size=1_500_000,
                                seed=i) for i in range(4)]
    proc = subprocess.Popen(CLI + [*map(str, files), "-j", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=default_signals)
    wait_for(lambda: len(children(proc.pid)) == 2, proc=proc)
    workers = children(proc.pid)
    outs = [f.with_name(f.stem + "_hyperlut.rtdc") for f in files]
    wait_for(lambda: any(temporary_files(o) for o in outs), proc=proc)
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 10
    assert proc.returncode == 128 + sig, stderr
    assert f"Interrupted by {signal.Signals(sig).name}" in stderr
    wait_for(lambda: not any(alive(w) for w in workers), timeout=5)
    # no output started after the signal: the last two never began
    assert not outs[2].exists() and not outs[3].exists()
    assert not any(temporary_files(o) for o in outs)


def test_killed_parent_takes_its_workers_with_it(tmp_path):
    files = [write_example_rtdc(tmp_path / f"m{i}.rtdc", size=1_500_000,
                                seed=i) for i in range(2)]
    proc = subprocess.Popen(CLI + [*map(str, files), "-j", "2"],
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    wait_for(lambda: len(children(proc.pid)) == 2, proc=proc)
    workers = children(proc.pid)
    proc.kill()
    proc.wait()
    wait_for(lambda: not any(alive(w) for w in workers), timeout=5)
    # the next run removes the temporary files the killed workers left
    summary = convert(files, jobs=2)
    assert summary.count("converted") == 2
    assert not any(temporary_files(f.with_name(f.stem + "_hyperlut.rtdc"))
                   for f in files)


# 5. concurrent runs -----------------------------------------------------
def test_concurrent_runs_cannot_overwrite_each_other(tmp_path, source):
    files = [shutil.copy(source, tmp_path / f"m{i}.rtdc") for i in range(6)]
    runs = [subprocess.Popen(CLI + [*map(str, files), "-j", "2",
                                    "--temperature", str(t)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True) for t in (23.0, 25.0)]
    outputs = [r.communicate(timeout=120) for r in runs]
    conflicts = [err.count("CONFLICT") for _, err in outputs]
    assert sum(conflicts) == 6  # each output: one run wrote, one refused
    assert all(r.returncode == (1 if c else 0)
               for r, c in zip(runs, conflicts))
    for f in files:
        with dclab.new_dataset(f) as ds_in, \
                dclab.new_dataset(f.with_name(f.stem + "_hyperlut.rtdc")) \
                as ds:
            text = "\n".join(ds.logs["dclab-hyperlut"])
            temp = 23.0 if '"temperature": 23.0' in text else 25.0
            np.testing.assert_array_equal(
                ds["emodulus"], dh.emodulus(ds_in, temperature=temp))


# 6. temperatures ----------------------------------------------------------
@pytest.mark.parametrize("value", ["inf", "nan", "-300"])
def test_impossible_temperature_is_refused(tmp_path, source, value):
    path = shutil.copy(source, tmp_path / "m.rtdc")
    proc = run_cli(path, "--temperature", value)
    assert proc.returncode == 1
    assert proc.stderr.startswith("ERROR: temperature")
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "m_hyperlut.rtdc").exists()


def test_setup_temperature_zero_is_a_temperature(tmp_path, source):
    path = shutil.copy(source, tmp_path / "m.rtdc")
    with h5py.File(path, "a") as h5:
        del h5["events/temp"]
        h5.attrs["setup:temperature"] = 0.0
    res, = convert([path], jobs=1, medium=None).results
    # 0 degC: outside every MC-PBS model's range, but a temperature
    assert res.status == "converted", res.message
    with dclab.new_dataset(tmp_path / "m_hyperlut.rtdc") as ds:
        text = "\n".join(ds.logs["dclab-hyperlut"])
        assert '"temperature source": "setup:temperature"' in text


# 7. features through basins ---------------------------------------------
def test_copy_features_through_basins(tmp_path, source):
    path = shutil.copy(source, tmp_path / "m.rtdc")
    convert([path], jobs=1)
    earlier = (tmp_path / "m_hyperlut.rtdc").rename(tmp_path / "e.rtdc")
    res, = convert([earlier], jobs=1, copy_features=True).results
    assert res.status == "converted", res.message
    with dclab.new_dataset(tmp_path / "e_hyperlut.rtdc") as ds, \
            dclab.new_dataset(path) as ds_in:
        assert {"area_um", "deform", "temp"} <= set(ds.features_innate)
        assert not ds.basins
        np.testing.assert_array_equal(ds["deform"], ds_in["deform"])
    assert "the input's own 'emodulus' feature is shadowed" in res.notes[0]


# 8. smaller items ---------------------------------------------------------
def test_long_names_and_stale_temporaries_when_skipped(tmp_path, source):
    name = "x" * (255 - len("_hyperlut.rtdc"))
    path = shutil.copy(source, tmp_path / f"{name}.rtdc")
    out = tmp_path / f"{name}_hyperlut.rtdc"
    assert convert([path], jobs=1).count("converted") == 1
    assert len(temporary_path(out).name) <= 40
    stale = temporary_path(out, pid=os.getpid())  # alive, but not writing
    stale.write_bytes(b"left by a killed run")
    assert convert([path], jobs=1).count("skipped") == 1
    assert not stale.exists()


def test_log_lines_fit_after_utf8(tmp_path, source):
    path = shutil.copy(source, tmp_path / ("µ°" * 30 + ".rtdc"))
    res, = convert([path], jobs=1, temperature=40.0).results  # warns
    assert res.status == "converted", res.message
    violations, alerts, _ = check_dataset(res.path_out)
    assert violations == [] and alerts == []


def test_empty_folder_is_said(tmp_path):
    (tmp_path / "empty").mkdir()
    proc = run_cli(tmp_path / "empty")
    assert proc.returncode == 1
    assert f"WARNING: {tmp_path / 'empty'}: no .rtdc file" in proc.stderr
    assert "Nothing to convert" in proc.stderr


def test_failure_names_the_path_once(tmp_path):
    bad = tmp_path / "not_hdf5.rtdc"
    bad.write_text("hello")
    proc = run_cli(bad)
    line, = [ln for ln in proc.stderr.splitlines() if ln.startswith("FAIL")]
    assert line.count(str(bad)) == 1


# 9. what the console says -------------------------------------------------
def test_file_outside_the_table_is_flagged(tmp_path, source):
    path = shutil.copy(source, tmp_path / "m.rtdc")
    with h5py.File(path, "a") as h5:
        h5["events/deform"][:] = 0.5  # beyond every table
    proc = run_cli(path)
    assert proc.returncode == 0
    assert f"WARNING: {path}: 0 of 2000 events (0 %) got a modulus" \
        in proc.stderr
    assert "(0 with a modulus)" in proc.stdout


# 10. the soak test ----------------------------------------------------------
def test_soak_killed_and_restarted(tmp_path, source):
    """50 files with -j 2, the run killed (SIGKILL or SIGTERM) and
    restarted at random moments; at the end every output exists, opens
    and equals a clean run's"""
    rng = random.Random(7)
    files = [shutil.copy(source, tmp_path / f"m{i:02d}.rtdc")
             for i in range(50)]
    for _ in range(5):
        proc = subprocess.Popen(CLI + [str(tmp_path), "-j", "2"],
                                stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL,
                                preexec_fn=default_signals)
        time.sleep(rng.uniform(0.5, 3.0))
        proc.send_signal(rng.choice([signal.SIGKILL, signal.SIGTERM]))
        proc.wait(timeout=30)
    proc = run_cli(tmp_path, "-j", "2")
    assert proc.returncode == 0, proc.stderr
    clean = tmp_path / "clean"
    convert([files[0]], output_dir=clean, jobs=1)
    with dclab.new_dataset(clean / "m00_hyperlut.rtdc") as ref:
        expected = ref["emodulus"][:]
    for f in files:
        out = f.with_name(f.stem + "_hyperlut.rtdc")
        with dclab.new_dataset(out) as ds:
            np.testing.assert_array_equal(ds["emodulus"], expected)
    assert not list(tmp_path.glob(".*hyperlut-tmp.rtdc"))

"""Campaigns: sampling, run store, resume, cleaning, table (#4)

Without NGSolve compute: a fake runner (:class:`FakeRunner`) stands in
for the solver's continuation and yields RunResults from an analytical
D(E, r), with planted stalls, outliers and crashes. One smoke test runs
the real solver (coarse, two moduli).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import contextlib
from dataclasses import dataclass, field
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from dclab_hyperlut import cli
from dclab_hyperlut.solver.campaign import executors
from dclab_hyperlut.solver.campaign import planning
from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver.campaign import runner as campaign_mod
from dclab_hyperlut.solver.tables.build import (build_table,
                                               default_identifier,
                                               reference_viscosity)
from dclab_hyperlut.solver.campaign.runner import run_campaign
from dclab_hyperlut.solver.campaign.shards import shard_dir
from dclab_hyperlut.solver.tables.cleaning import clean_runs, ransac_polyfit
from dclab_hyperlut.solver.core.continuation import SOFTEST_REASON
from dclab_hyperlut.solver.core.run_result import RunResult
from dclab_hyperlut.solver.campaign.sampling import (R_MAX, R_MIN, sample_emoduli,
                                            sample_radii, sampling_plan)
from dclab_hyperlut.solver.campaign.store import (append_runs, family_key, read_runs,
                                         run_key, run_record, stored_keys)
from dclab_hyperlut.table import LookupTable

NEWTONIAN = Fluid("newtonian", viscosity=6.0)
SCENE = Scene(fluid=NEWTONIAN, resolution="coarse")
TESTS = pathlib.Path(__file__).resolve().parent


def deform_of(emod, radius):
    """Analytical stand-in for D(E, r): D ~ E^-1.7 r^3, flattening"""
    return 0.05 * (radius / 7.0)**3 / (emod**1.7 + 0.4 * emod**0.5)


def fake_result(scene: Scene, emod: float, factor: float = 1.0
                ) -> RunResult:
    d = deform_of(emod, scene.radius) * factor
    r = scene.radius
    return RunResult(
        scene=scene.with_(emodulus=emod).as_dict(), converged=True,
        residual=1e-10, iterations=3, ndof=1000, seconds=0.01,
        emodulus_reached=emod, area_um=math.pi * r**2 * (1 + d),
        deform=d, volume=4 / 3 * math.pi * r**3, inert_ratio=1 + 2 * d,
        strain_along=d, strain_across=-d / 2, cell_speed=0.15,
        contour=[[r, 0.0], [0.0, r], [-r, 0.0], [0.0, -r]],
        versions={"dclab-hyperlut": "fake", "ngsolve": "none",
                  "omp": os.environ.get("OMP_NUM_THREADS"),
                  "openblas": os.environ.get("OPENBLAS_NUM_THREADS")})


@dataclass
class FakeRunner:
    """Stands in for ``continuation(scene, emoduli)``

    Parameters
    ----------
    stall_below
        Radius -> modulus [kPa]: the continuation stalls below it
    outliers
        (radius, modulus) pairs, rounded to 6 digits, whose D is off
    crash_after
        Radius -> number of results after which the runner raises
    delay
        Seconds per result
    wait_for_store
        Before each further result, wait until the store holds the
        previous one (proves results are stored during a radius)
    pid_file
        Write the process id here
    softest
        At a stall, yield the softest state first (at the stall's
        modulus), as :func:`run.continuation` does
    """
    stall_below: dict = field(default_factory=dict)
    softest: bool = False
    outliers: tuple = ()
    crash_after: dict = field(default_factory=dict)
    delay: float = 0.0
    wait_for_store: str | None = None
    pid_file: str | None = None
    calls: list = field(default_factory=list)
    options: list = field(default_factory=list)
    seen_in_store: list = field(default_factory=list)

    def __call__(self, scene, emoduli, **options):
        self.calls.append((scene.radius, tuple(emoduli)))
        self.options.append(options)
        if self.pid_file:
            pathlib.Path(self.pid_file).write_text(str(os.getpid()))
        bad = {tuple(p) for p in self.outliers}
        stall = self.stall_below.get(round(scene.radius, 6), 0.0)
        crash = self.crash_after.get(round(scene.radius, 6))
        previous_ok = True
        for i, emod in enumerate(sorted(emoduli, reverse=True)):
            if crash is not None and i == crash:
                raise RuntimeError("the solver crashed (planted)")
            if i and self.wait_for_store:
                self.seen_in_store.append(self._wait(scene, previous))
            time.sleep(self.delay)
            if emod < stall and self.softest and previous_ok:
                edge = fake_result(scene, stall)
                edge.reason = SOFTEST_REASON
                yield edge
            previous_ok = emod >= stall
            if emod < stall:
                res = RunResult(scene=scene.with_(emodulus=emod).as_dict(),
                                converged=False, residual=1.0,
                                emodulus_reached=stall,
                                reason=f"continuation stalled at E = "
                                       f"{stall} kPa (planted)")
            else:
                off = (round(scene.radius, 6), round(emod, 6)) in bad
                res = fake_result(scene, emod, 1.3 if off else 1.0)
            previous = emod
            yield res

    def _wait(self, scene, emod, timeout=20.0):
        key = run_key(scene.with_(emodulus=emod))
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            try:
                if key in stored_keys(self.wait_for_store):
                    return True
            except (KeyError, OSError):
                # the parent is creating or appending to the store (HDF5
                # has no concurrent reading without SWMR): not yet there
                pass
            time.sleep(0.02)
        return False

    def requested(self) -> int:
        return sum(len(e) for _, e in self.calls)


def rounded(values) -> set[float]:
    return {round(float(v), 9) for v in values}


def run_fake(store, runner, radii, emoduli, scene=SCENE, **kw):
    with ThreadPoolExecutor(2) as pool:
        return run_campaign(store, scene, radii, emoduli, executor=pool,
                            runner=runner, progress=False, poll=0.02, **kw)


# --- sampling -----------------------------------------------------------
def test_sampling_equidistant_and_ranges():
    radii = sample_radii(12)
    assert np.allclose(np.diff(radii**2), np.diff(radii**2)[0])
    assert math.pi * radii[0]**2 == pytest.approx(30)
    assert math.pi * radii[-1]**2 == pytest.approx(290)
    assert (radii[0], radii[-1]) == pytest.approx((R_MIN, R_MAX))
    emod = sample_emoduli(15)
    assert np.allclose(np.diff(emod**-0.5), np.diff(emod**-0.5)[0])
    assert (emod[0], emod[-1]) == (0.3, 30.0)
    assert np.all(np.diff(emod) > 0)
    custom = sample_emoduli(4, 1.0, 16.0)
    assert custom == pytest.approx([1, 1 / (1 - 0.25)**2, 1 / 0.5**2, 16])
    plan = sampling_plan(3, 5, r_min=4, r_max=6)
    assert list(plan) == pytest.approx([4, math.sqrt(26), 6])
    for moduli in plan.values():
        assert moduli == sorted(moduli, reverse=True) and len(moduli) == 5
    assert list(sample_radii(1, 5.0, 5.0)) == [5.0]
    with pytest.raises(ValueError):
        sample_radii(0)
    with pytest.raises(ValueError):
        sample_emoduli(5, 3.0, 1.0)


# --- store --------------------------------------------------------------
def test_store_round_trip(tmp_path):
    store = tmp_path / "runs.h5"
    scene = SCENE.with_(radius=5.0)
    good = fake_result(scene, 2.0)
    bad = RunResult(scene=scene.with_(emodulus=1.0).as_dict(),
                    converged=False, reason="stalled", residual=0.5)
    assert append_runs(store, [run_record(good, contour=True)]) == 1
    assert append_runs(store, [run_record(bad)]) == 1
    runs = read_runs(store, contour=True)
    assert len(runs) == 2 and list(runs.index) == [0, 1]
    row, fail = runs.loc[0], runs.loc[1]
    assert row["converged"] and not fail["converged"]
    assert fail["reason"] == "stalled" and np.isnan(fail["deform"])
    for key in ("deform", "area_um", "volume", "inert_ratio", "cell_speed",
                "residual", "strain_along"):
        assert row[key] == getattr(good, key)
    assert row["iterations"] == 3 and row["ndof"] == 1000
    assert (row["radius"], row["emodulus"]) == (5.0, 2.0)
    assert json.loads(row["scene"]) == good.scene
    assert json.loads(row["versions"])["ngsolve"] == "none"
    np.testing.assert_array_equal(row["contour"], good.contour)
    assert fail["contour"] is None
    assert row["key"] == run_key(scene.with_(emodulus=2.0))
    assert row["family"] == fail["family"] == family_key(SCENE)
    assert stored_keys(store) == set(runs["key"])
    assert stored_keys(store, converged_only=True) == {row["key"]}
    # a retried run: the latest row counts
    append_runs(store, [run_record(fake_result(scene, 1.0))])
    assert len(read_runs(store, latest=False)) == 3
    assert read_runs(store)["converged"].all()


def test_run_keys():
    scene = SCENE.with_(radius=5.0, emodulus=2.0)
    assert run_key(scene) == run_key(scene.as_dict())
    assert run_key(scene) == run_key(scene.with_(radius=5.0 + 1e-14))
    for change in ({"radius": 5.1}, {"emodulus": 2.1},
                   {"resolution": "medium"}, {"fluid": Fluid()}):
        assert run_key(scene.with_(**change)) != run_key(scene)
    assert family_key(scene) == family_key(scene.with_(radius=3, emodulus=9))
    assert family_key(scene) != family_key(scene.with_(resolution="fine"))


APPENDER = """\
import itertools, sys
from dclab_hyperlut.solver.campaign.store import append_runs, run_record
from dclab_hyperlut.solver.core.continuation import SOFTEST_REASON, RunResult
from dclab_hyperlut.solver.core.scene import Scene
scene = Scene(radius=5.0)
print("ready", flush=True)
for i in itertools.count(int(sys.argv[2])):
    res = RunResult(scene=scene.with_(emodulus=i).as_dict(),
                    converged=True, deform=0.01, contour=[[0.0, 1.0]] * 2000)
    append_runs(sys.argv[1], [run_record(res, contour=True)])
    if i == int(sys.argv[2]):
        print("appended", flush=True)
"""


def test_store_survives_kill_during_appends(tmp_path):
    """kill -9 of a writer that appends all the time: the rows before
    stay, the next append works"""
    script = tmp_path / "appender.py"
    script.write_text(APPENDER)
    store = tmp_path / "runs.h5"
    before = 0
    for delay in (0.3, 0.6, 0.45):
        proc = subprocess.Popen([sys.executable, str(script), str(store),
                                 str(before + 1)], stdout=subprocess.PIPE)
        proc.stdout.readline()  # ready
        proc.stdout.readline()  # one append done, however loaded the machine
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        runs = read_runs(store, contour=True, latest=False)
        assert len(runs) > before  # it was writing
        assert runs["emodulus"].tolist() == list(range(1, len(runs) + 1))
        assert all(c.shape == (2000, 2) for c in runs["contour"])
        before = len(runs)
    res = run_record(fake_result(SCENE.with_(radius=4.0), 3.0))
    append_runs(store, [res])
    assert len(read_runs(store)) == before + 1


# --- campaign -----------------------------------------------------------
RADII = sample_radii(4)
EMODULI = sample_emoduli(6)


def test_campaign_stores_every_run_and_resumes(tmp_path):
    store = tmp_path / "runs.h5"
    runner = FakeRunner()
    summary = run_fake(store, runner, RADII, EMODULI)
    assert summary.complete and summary.stored == summary.planned == 24
    assert summary.converged == 24 and not summary.errors
    runs = read_runs(store, latest=False)
    assert len(runs) == 24 and runs["key"].is_unique
    assert len(runner.calls) == 4  # one continuation per radius
    assert not shard_dir(store).exists()  # shards merged and removed
    # resume: nothing to do, the runner is not called
    again = FakeRunner()
    summary = run_fake(store, again, RADII, EMODULI)
    assert summary.planned == 0 and summary.skipped_done == 24
    assert again.calls == []
    # a denser sampling: only the new moduli
    more = FakeRunner()
    summary = run_fake(store, more, RADII, sample_emoduli(11))
    new = rounded(sample_emoduli(11)) - rounded(EMODULI)
    assert summary.stored == more.requested() == 4 * len(new)
    assert len(read_runs(store)) == 24 + 4 * len(new)


def test_results_reach_the_store_during_a_radius(tmp_path):
    store = tmp_path / "runs.h5"
    runner = FakeRunner(wait_for_store=str(store))
    summary = run_fake(store, runner, RADII[:1], EMODULI)
    assert summary.complete
    assert runner.seen_in_store == [True] * (len(EMODULI) - 1)


def test_crash_keeps_finished_runs_and_resume_completes(tmp_path):
    store = tmp_path / "runs.h5"
    r_crash = round(float(RADII[2]), 6)
    summary = run_fake(store, FakeRunner(crash_after={r_crash: 2}), RADII,
                       EMODULI)
    assert len(summary.errors) == 1 and "planted" in summary.errors[0]
    assert not summary.complete and summary.stored == 24 - 4
    runs = read_runs(store)
    here = runs[np.isclose(runs["radius"], RADII[2])]
    assert sorted(here["emodulus"], reverse=True) == \
        sorted(EMODULI, reverse=True)[:2]
    resumed = FakeRunner()
    summary = run_fake(store, resumed, RADII, EMODULI)
    assert summary.complete and summary.skipped_done == 20
    assert resumed.calls == [(RADII[2], tuple(sorted(EMODULI,
                                                     reverse=True)[2:]))]
    assert len(read_runs(store, latest=False)) == 24


CAMPAIGN = """\
import sys
from concurrent.futures import ThreadPoolExecutor
import contextlib
sys.path.insert(0, {tests!r})
from test_campaign import EMODULI, RADII, SCENE, FakeRunner
from dclab_hyperlut.solver.campaign.runner import run_campaign
with ThreadPoolExecutor(2) as pool:
    run_campaign({store!r}, SCENE, RADII, EMODULI, executor=pool,
                 runner=FakeRunner(delay=0.15), progress=False, poll=0.3)
"""


def test_killed_campaign_resumes_without_recomputing(tmp_path):
    store = tmp_path / "runs.h5"
    script = tmp_path / "campaign.py"
    script.write_text(CAMPAIGN.format(tests=str(TESTS), store=str(store)))
    proc = subprocess.Popen([sys.executable, str(script)])
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:
        if store.exists() and len(stored_keys(store)) >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = stored_keys(store)
    in_shards = set()
    for path in shard_dir(store).glob("*.jsonl"):
        for line in path.read_text().splitlines():
            with contextlib.suppress(json.JSONDecodeError):
                in_shards.add(json.loads(line)["key"])
    assert 3 <= len(kept) < 24
    resumed = FakeRunner()
    summary = run_fake(store, resumed, RADII, EMODULI)
    assert summary.complete and not summary.errors
    assert resumed.requested() == 24 - len(kept | in_shards)
    runs = read_runs(store, latest=False)
    assert len(runs) == 24 and runs["key"].is_unique


LOCAL_CAMPAIGN = """\
import sys
sys.path.insert(0, {tests!r})
from test_campaign import EMODULI, RADII, SCENE, FakeRunner
from dclab_hyperlut.solver.campaign.runner import run_campaign
if __name__ == "__main__":  # spawned workers import this script
    run_campaign({store!r}, SCENE, RADII[:1], EMODULI, jobs=1,
                 runner=FakeRunner(delay=5, pid_file={pid!r}),
                 progress=False)
"""


def alive(pid: int) -> bool:
    try:
        status = pathlib.Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "zombie" not in status


@pytest.mark.skipif(not sys.platform.startswith("linux"),
                    reason="prctl(PR_SET_PDEATHSIG) is Linux only")
def test_killed_campaign_takes_its_workers_with_it(tmp_path):
    pid_file = tmp_path / "worker.pid"
    script = tmp_path / "campaign.py"
    script.write_text(LOCAL_CAMPAIGN.format(
        tests=str(TESTS), store=str(tmp_path / "runs.h5"),
        pid=str(pid_file)))
    proc = subprocess.Popen([sys.executable, str(script)])
    t0 = time.monotonic()
    while not pid_file.exists() and time.monotonic() - t0 < 60:
        assert proc.poll() is None, "the campaign ended early"
        time.sleep(0.05)
    time.sleep(0.1)
    worker = int(pid_file.read_text())
    assert alive(worker)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    t0 = time.monotonic()
    while alive(worker) and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    assert not alive(worker)


def test_stalled_radius_is_not_retried_unless_asked(tmp_path):
    store = tmp_path / "runs.h5"
    r_stall = round(float(RADII[1]), 6)
    summary = run_fake(store, FakeRunner(stall_below={r_stall: 1.0}),
                       RADII, EMODULI)
    soft = [e for e in EMODULI if e < 1.0]
    assert summary.complete and summary.not_converged == len(soft)
    runs = read_runs(store)
    failed = runs[~runs["converged"]]
    assert set(failed["emodulus"]) == set(soft)
    assert failed["reason"].str.contains("planted").all()
    # resumed with softer moduli: none below the stall is tried
    denser = sample_emoduli(11)
    runner = FakeRunner()
    summary = run_fake(store, runner, RADII, denser)
    asked = {r: e for r, e in runner.calls}
    assert all(e > max(soft) for e in asked.get(RADII[1], ()))
    assert summary.skipped_stalled == len(
        {e for e in rounded(denser) if e <= max(soft)} - rounded(soft))
    # retry_failed: the failed runs run again (and converge now)
    runner = FakeRunner()
    summary = run_fake(store, runner, RADII, EMODULI, retry_failed=True)
    assert runner.calls == [(RADII[1], tuple(sorted(soft, reverse=True)))]
    assert read_runs(store)["converged"].all()


def test_softest_state_of_a_stalled_radius_is_stored_besides(tmp_path):
    store = tmp_path / "runs.h5"
    r_stall = round(float(RADII[1]), 6)
    assert 1.0 not in rounded(EMODULI)
    summary = run_fake(store, FakeRunner(stall_below={r_stall: 1.0},
                                         softest=True), RADII, EMODULI)
    soft = [e for e in EMODULI if e < 1.0]
    assert summary.complete and summary.softest == 1
    assert summary.stored == summary.planned == len(RADII) * len(EMODULI)
    assert summary.not_converged == len(soft)
    assert "1 softest states of stalled radii" in summary.describe()
    runs = read_runs(store)
    edge = runs[runs["reason"] == SOFTEST_REASON]
    assert len(edge) == 1 and edge["converged"].all()
    assert edge["emodulus"].iloc[0] == 1.0
    assert np.isclose(edge["radius"].iloc[0], RADII[1])
    # a table point like the others
    built = build_table(store, output=tmp_path / "t.h5", min_runs=5,
                        densify=1)
    assert ((built.table.records["emodulus"] == 1.0)
            & np.isclose(built.table.records["radius"], RADII[1])).sum() == 1


def test_campaign_like_another_store(tmp_path):
    """A finer preset on the radii and moduli a coarse campaign reached
    (its softest state included): every one planned, nothing searched
    below, the continuation's smallest step and chord steps passed on"""
    coarse = tmp_path / "coarse.h5"
    r_stall = round(float(RADII[1]), 6)
    run_fake(coarse, FakeRunner(stall_below={r_stall: 1.0}, softest=True),
             RADII, EMODULI)
    medium = SCENE.with_(resolution="medium")
    plan = planning.moduli_reached(coarse, medium)
    runs = read_runs(coarse)
    assert sum(map(len, plan.values())) == runs["converged"].sum()
    assert plan[RADII[1]] == sorted([e for e in EMODULI if e >= 1.0]
                                    + [1.0], reverse=True)
    runner = FakeRunner()
    summary = run_fake(tmp_path / "medium.h5", runner, list(plan), plan,
                       scene=medium, min_step=0.03, chord_contraction=0.25)
    assert summary.complete and summary.not_converged == 0
    assert summary.planned == runs["converged"].sum()
    assert {r: list(e) for r, e in runner.calls} == plan
    assert runner.options == [{"min_step": 0.03,
                               "chord_contraction": 0.25}] * len(plan)
    stored = read_runs(tmp_path / "medium.h5")
    assert {json.loads(sc)["resolution"] for sc in stored["scene"]} == \
        {"medium"}
    # another fluid is not "like" the coarse campaign
    with pytest.raises(ValueError, match="no converged run of this scene"):
        planning.moduli_reached(coarse, Scene(resolution="medium"))
    # a radius without moduli in the mapping
    with pytest.raises(ValueError, match="no Young's moduli given"):
        run_fake(tmp_path / "x.h5", FakeRunner(), [5.5], plan)


def test_local_processes_single_threaded(tmp_path):
    """The default executor: spawned processes, one thread each"""
    store = tmp_path / "runs.h5"
    env = {k: os.environ.get(k) for k in executors.SINGLE_THREADED}
    summary = run_campaign(store, SCENE, RADII[:2], EMODULI[:2], jobs=2,
                           runner=FakeRunner(), progress=False, poll=0.1)
    assert summary.complete and summary.stored == 4
    for versions in read_runs(store)["versions"]:
        versions = json.loads(versions)
        assert versions["omp"] == versions["openblas"] == "1"
    assert {k: os.environ.get(k) for k in env} == env  # parent unchanged


def test_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    store = tmp_path / "runs.h5"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2,
                                  processes=False, dashboard_address=None
                                  ) as cluster:
        summary = run_campaign(store, SCENE, RADII[:2], EMODULI[:3],
                               executor=cluster.scheduler_address,
                               runner=FakeRunner(), progress=False,
                               poll=0.05)
    assert summary.complete and summary.stored == 6
    assert len(read_runs(store)) == 6


# --- cleaning -----------------------------------------------------------
def synthetic_runs(num_radii=12, num_emoduli=25, outliers=15, seed=1):
    """Runs on deform_of(E, r) with 0.3 % noise and planted outliers"""
    rows = [(r, e, deform_of(e, r)) for r, es in
            sampling_plan(num_radii, num_emoduli).items() for e in es]
    runs = pd.DataFrame(rows, columns=["radius", "emodulus", "deform"])
    rng = np.random.default_rng(seed)
    runs["deform"] *= 1 + 0.003 * rng.standard_normal(len(runs))
    planted = rng.choice(runs.index[runs["deform"] > 2e-3], outliers,
                         replace=False)
    runs.loc[planted, "deform"] *= rng.choice([0.6, 0.8, 1.15, 1.4],
                                              outliers)
    return runs, set(planted)


@pytest.mark.parametrize("fit", ["emodulus", "deform"])
@pytest.mark.parametrize("model", ["per-radius", "global"])
def test_cleaning_removes_planted_outliers_only(model, fit):
    runs, planted = synthetic_runs()
    small = set(runs.index[runs["deform"] <= 5e-4])
    assert len(small) == 25
    # the global cubic log E(log D, log r) is 3.2 % off this synthetic
    # law at its smallest softest corner (a model error, not an outlier)
    threshold = 0.04 if (model, fit) == ("global", "emodulus") else None
    cleaned, report = clean_runs(runs, model=model, fit=fit,
                                 threshold=threshold)
    removed = report.removed
    is_small = removed["reason"].str.startswith("small deformation")
    assert set(removed.index[is_small]) == small
    assert set(removed.index[~is_small]) == planted  # all, and only them
    assert len(cleaned) == len(runs) - len(small) - len(planted)
    assert set(cleaned.index).isdisjoint(small | planted)
    summary = report.summary()
    assert summary["removed_outliers"] == 15
    assert summary["removed_small_deformation"] == 25
    assert summary["checked"] == len(runs) - 25
    text = report.describe()
    assert len(text.splitlines()) == 1 + 40 and "off the fit" in text


def test_cleaning_is_deterministic_and_reports_unchecked():
    runs, _ = synthetic_runs()
    a, rep_a = clean_runs(runs, seed=3)
    b, rep_b = clean_runs(runs, seed=3)
    assert a.index.equals(b.index) and rep_a.removed.equals(rep_b.removed)
    few = runs[runs["emodulus"] > 5]  # 4-5 moduli per radius
    _, rep = clean_runs(few)
    assert rep.unchecked > 0
    with pytest.raises(ValueError):
        clean_runs(runs, model="spline")
    with pytest.raises(ValueError, match="Unknown cleaning fit"):
        clean_runs(runs, fit="area_um")


def test_cleaning_keeps_a_steep_soft_end():
    """At the soft end of a radius D(E) steepens (local slope -4.6 between
    the two softest runs of r = 4.33 um in HE-2D-NGS-26's store, against
    -2.2 at moderate D): a cubic log D(log E) calls the softest valid run
    a 13.4 % outlier, the curve log E(log D) keeps every run, and still
    finds a run of the soft end spoilt by 10 % in D (E = 0.655 kPa:
    3.2 % in E)"""
    store = TESTS.parent / "lut_data" / "stores" / "HE-2D-NGS-26-coarse.h5"
    runs = read_runs(store)
    runs = runs[runs["converged"] & np.isclose(runs["radius"], 4.3295,
                                                atol=1e-3)]
    runs = runs.sort_values("emodulus").reset_index(drop=True)
    assert runs["emodulus"].iloc[0] == pytest.approx(0.507, abs=1e-3)
    slope = np.diff(np.log(runs["deform"])) / np.diff(np.log(runs["emodulus"]))
    assert slope[0] < -4
    _, by_d = clean_runs(runs, fit="deform")
    outliers = by_d.removed[~by_d.removed["reason"].str.startswith("small")]
    assert list(outliers.index) == [0]
    kept, by_e = clean_runs(runs)
    assert (by_e.summary()["removed_outliers"] == 0
            and len(kept) == (runs["deform"] > 5e-4).sum())
    for factor in (1.1, 0.9):
        spoilt = runs.copy()
        spoilt.loc[4, "deform"] *= factor
        _, report = clean_runs(spoilt)
        outliers = report.removed[~report.removed["reason"].str.startswith(
            "small")]
        assert list(outliers.index) == [4]


def test_ransac_line():
    x = np.linspace(0, 1, 30)
    y = 2 + 3 * x
    y[[4, 17]] += 5
    design = np.column_stack([np.ones_like(x), x])
    coef, inliers = ransac_polyfit(
        design, y, lambda y, f: np.abs(y - f) < 0.1, seed=0)
    assert coef == pytest.approx([2, 3])
    assert set(np.flatnonzero(~inliers)) == {4, 17}


# --- table --------------------------------------------------------------
def test_build_table_round_trip(tmp_path):
    store = tmp_path / "runs.h5"
    r_stall = round(float(RADII[3]), 6)
    emoduli = sample_emoduli(10)
    outlier = (round(float(RADII[2]), 6), round(float(emoduli[2]), 6))
    run_fake(store, FakeRunner(stall_below={r_stall: 1.0},
                               outliers=(outlier,)), RADII, emoduli,
             scene=Scene(resolution="coarse"))  # power law
    built = build_table(store, output=tmp_path / "lut.h5", min_runs=10,
                        densify=1)
    table = LookupTable.from_hdf5(built.path)
    assert table.identifier == "HE-2D-NGS-26" == default_identifier(SCENE)
    assert table.geometry == "cylinder" and table.material == "neo-hookean"
    assert table.fluid.model == "power-law" and table.fluid.m == 0.4057
    # dclab's apparent viscosity of the seed fluid (HE-2D-FEM-22: 6.0)
    assert table.reference_viscosity == pytest.approx(6.056, abs=1e-3)
    runs = read_runs(store)
    valid = runs[runs["converged"] & (runs["deform"] > 5e-4)]
    valid = valid[~(np.isclose(valid["radius"], outlier[0])
                    & np.isclose(valid["emodulus"], outlier[1]))]
    assert len(table.records) == len(valid) == built.counts["valid"]
    assert set(table.records.columns) == {
        "area_um", "deform", "emodulus", "volume", "inert_ratio",
        "cell_speed", "radius"}
    expect = valid.sort_values(["emodulus", "radius"])
    for col in table.records.columns:
        np.testing.assert_array_equal(table.records[col].to_numpy(),
                                      expect[col].to_numpy())
    # not-converged runs are stored, never table points
    failed = runs[~runs["converged"]]
    assert len(failed) == sum(e < 1.0 for e in emoduli)
    assert not (np.isclose(table.records["radius"], RADII[3])
                & (table.records["emodulus"] < 1.0)).any()
    prov = table.provenance
    assert prov["runs_stored"] == 40 and prov["runs_converged"] == 40 - len(
        failed) and prov["runs_valid"] == len(valid)
    assert prov["cleaning"]["removed_outliers"] == 1
    assert prov["resolution"] == "coarse" and prov["ngsolve_version"] == \
        "none" and prov["software"] == "dclab-hyperlut"
    assert table.grid().shape  # usable for lookups
    assert prov["densify"] == "none: the runs alone"

    # densified (the default): the runs stay, the rest lies between them
    dense = LookupTable.from_hdf5(build_table(
        store, output=tmp_path / "dense.h5", min_runs=10).path)
    rec = dense.records
    assert len(rec) > 10 * len(valid)
    mine = rec.merge(expect, on=["radius", "emodulus"], suffixes=("", "_run"))
    assert len(mine) == len(valid)
    for col in ("area_um", "deform", "volume", "inert_ratio"):
        np.testing.assert_array_equal(mine[col], mine[col + "_run"])
    # nothing below the stalled radius's softest run; beyond the ends
    # only the hull's complement, within one radius step
    stalled = np.isclose(rec["radius"], RADII[3])
    assert rec["emodulus"][stalled].min() >= 1.0
    beyond = ~rec["radius"].between(RADII[0], RADII[-1])
    assert 0 < beyond.sum() < 0.1 * len(rec)
    assert rec["radius"].between(RADII[0]**2 / RADII[1],
                                 RADII[-1]**2 / RADII[-2]).all()
    # the analytical D(E, r) of the fake runs between the runs (4 radii,
    # 10 moduli over 0.3-30 kPa) and on the hull: 1 %
    np.testing.assert_allclose(
        rec["deform"], deform_of(rec["emodulus"], rec["radius"]), rtol=0.01)
    assert "interpolated between the" in dense.provenance["densify"]
    assert dense.provenance["hull_complement"].startswith(
        f"{beyond.sum()} records on the convex hull")
    # the stiff edge on the line D = 5e-4: one record on each dense
    # radius whose runs cross it, none below (the fake law's E there
    # within 1 % in D, above)
    edge = rec[rec["deform"] == 5e-4]
    assert rec["deform"].min() == 5e-4 and edge["radius"].is_unique
    crossing = [r for r in RADII
                if deform_of(30.0, r) < 5e-4 < deform_of(0.3, r)]
    assert len(crossing) >= 2 and all(
        np.isclose(edge["radius"], r).sum() == 1 for r in crossing)


def test_build_table_refuses(tmp_path):
    store = tmp_path / "runs.h5"
    run_fake(store, FakeRunner(), RADII, EMODULI)
    with pytest.raises(ValueError, match="at least 100"):
        build_table(store, output=tmp_path / "a.h5", min_runs=100)
    with pytest.raises(ValueError, match="built-in"):
        build_table(store, identifier="HE-2D-FEM-22",
                    output=tmp_path / "a.h5", min_runs=5)
    with pytest.raises(ValueError, match="pattern"):
        build_table(store, identifier="mytable", output=tmp_path / "a.h5")
    with pytest.raises(ValueError, match="geometry"):
        build_table(store, identifier="HE-3D-NGS-26",
                    output=tmp_path / "a.h5", min_runs=5)
    built = build_table(store, output=tmp_path / "a.h5", min_runs=5)
    assert built.table.reference_viscosity == 6.0  # Newtonian
    run_fake(store, FakeRunner(), RADII, EMODULI,
             scene=SCENE.with_(resolution="medium"))
    with pytest.raises(ValueError, match="several scenes"):
        build_table(store, output=tmp_path / "b.h5", min_runs=5)
    built = build_table(store, output=tmp_path / "b.h5", min_runs=5,
                        scene=SCENE.with_(resolution="medium"))
    assert built.table.provenance["resolution"] == "medium"
    assert reference_viscosity(Fluid(), 20, 0.04) == pytest.approx(
        6.056, abs=1e-3)


# --- command line -------------------------------------------------------
def test_cli_campaign_and_build_table(tmp_path, monkeypatch, capsys):
    real = campaign_mod.run_campaign
    seen = {}

    def fake_campaign(store, scene, radii, emoduli, **kw):
        seen.update(kw, scene=scene, radii=radii, emoduli=emoduli)
        kw.pop("executor")
        with ThreadPoolExecutor(2) as pool:
            return real(store, scene, radii, emoduli, executor=pool,
                        runner=FakeRunner(), **kw)
    monkeypatch.setattr(campaign_mod, "run_campaign", fake_campaign)
    store = str(tmp_path / "runs.h5")
    code = cli.main(["campaign", store, "--radii", "4", "--emoduli", "6",
                     "--e-min", "0.5", "--r-max", "9", "--viscosity", "6",
                     "--resolution", "coarse", "-j", "2", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0 and "24 of 24 runs stored" in out
    assert seen["scene"].fluid == NEWTONIAN and seen["jobs"] == 2
    assert seen["executor"] is None and seen["progress"] is False
    assert seen["radii"][-1] == 9 and seen["emoduli"][0] == 0.5
    assert cli.main(["campaign", store, "--radii", "4", "--emoduli", "6",
                     "--e-min", "0.5", "--r-max", "9", "--viscosity", "6",
                     "--resolution", "coarse", "--no-progress"]) == 0
    assert "0 of 0 runs stored" in capsys.readouterr().out
    output = tmp_path / "HE-2D-NGS-26.h5"
    code = cli.main(["build-table", store, "-o", str(output),
                     "--min-runs", "5"])
    out = capsys.readouterr().out
    assert code == 0 and "cleaning (per-radius" in out
    assert f"written to {output}" in out
    assert len(LookupTable.from_hdf5(output).records) == \
        int(out.split("table HE-2D-NGS-26: ")[1].split()[0])
    assert cli.main(["build-table", store, "-o", str(output),
                     "--min-runs", "1000"]) == 1
    assert "a table needs at least 1000" in capsys.readouterr().err
    # the same runs at the medium preset, with a shorter stall search
    code = cli.main(["campaign", str(tmp_path / "medium.h5"), "--like",
                     store, "--viscosity", "6", "--resolution", "medium",
                     "--min-step", "0.05", "--chord-contraction", "0.25",
                     "--no-progress"])
    assert code == 0 and "24 of 24 runs stored" in capsys.readouterr().out
    assert seen["min_step"] == 0.05 and seen["chord_contraction"] == 0.25
    assert seen["scene"].resolution == "medium"
    assert seen["emoduli"] == planning.moduli_reached(store,
                                                          seen["scene"])
    for bad, error in ((["--min-step", "1.5"], "min_step must lie"),
                       (["--chord-contraction", "1"],
                        "chord_contraction must lie"),
                       (["--like", str(tmp_path / "none.h5")],
                        "no converged run")):
        assert cli.main(["campaign", str(tmp_path / "m2.h5"),
                         "--no-progress", *bad]) == 1
        assert error in capsys.readouterr().err


def test_scene_options_shared_with_simulate():
    from dclab_hyperlut.cli.scene_options import scene_from_args
    args = cli.parser().parse_args(
        ["simulate", "--radius", "4", "--emodulus", "5", "--viscosity", "6",
         "--resolution", "coarse", "--geometry", "square"])
    assert scene_from_args(args) == Scene(
        geometry="square", radius=4.0, emodulus=5.0, fluid=NEWTONIAN,
        resolution="coarse")
    args = cli.parser().parse_args(["campaign", "s.h5", "--power-law",
                                    "0.3", "0.7", "--inertia"])
    assert scene_from_args(args) == Scene(
        fluid=Fluid("power-law", m=0.3, n=0.7), inertia=True)
    assert not hasattr(args, "radius")


def test_cli_campaign_bad_scene(tmp_path, capsys):
    code = cli.main(["campaign", str(tmp_path / "s.h5"), "--r-max", "12",
                     "--no-progress"])
    assert code == 1 and "does not fit" in capsys.readouterr().err


# --- the real solver ----------------------------------------------------
def test_real_solver_smoke(tmp_path):
    """One radius, two moduli, coarse, Newtonian, in a spawned worker"""
    pytest.importorskip("ngsolve")
    store = tmp_path / "runs.h5"
    summary = run_campaign(store, SCENE, [3.0], [20.0, 10.0], jobs=1,
                           progress=False, poll=0.5)
    assert summary.complete, summary.errors
    runs = read_runs(store).set_index("emodulus")
    assert runs["converged"].all()
    assert 0 < runs.loc[20.0, "deform"] < runs.loc[10.0, "deform"]
    assert json.loads(runs["versions"].iloc[0])["ngsolve"]

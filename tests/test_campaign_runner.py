"""Campaigns with fake runners: resumption, kills, stalls, executors; one real solver run"""
from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.campaign import executors, planning
from dclab_hyperlut.solver.campaign.runner import run_campaign
from dclab_hyperlut.solver.campaign.sampling import sample_emoduli
from dclab_hyperlut.solver.campaign.shards import shard_dir
from dclab_hyperlut.solver.campaign.store import read_runs, stored_keys
from dclab_hyperlut.solver.core.continuation import SOFTEST_REASON
from dclab_hyperlut.solver.tables.build import build_table

from campaign_fakes import (EMODULI, RADII, SCENE, TESTS, FakeRunner, rounded,
                            run_fake)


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
from campaign_fakes import EMODULI, RADII, SCENE, FakeRunner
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
from campaign_fakes import EMODULI, RADII, SCENE, FakeRunner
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


class StressedBut(FakeRunner):
    """Fake runs with a peak pressure, but none at one radius's soft
    moduli (runs after a remeshing before the solver measured it)"""

    def __call__(self, scene, emoduli, **options):
        for res in super().__call__(scene, emoduli, **options):
            if res.converged and not (
                    math.isclose(scene.radius, RADII[2], rel_tol=1e-9)
                    and res.emodulus_reached < 1.0):
                res.peak_surface_pressure = 500.0
            yield res


def test_campaign_like_another_store_where_it_lacks(tmp_path):
    """--lacking: only the radii with a converged run lacking the
    quantity, with all their moduli; an unknown quantity is named"""
    first = tmp_path / "first.h5"
    run_fake(first, StressedBut(), RADII, EMODULI)
    plan = planning.moduli_reached(first, SCENE,
                                   lacking="peak_surface_pressure")
    assert plan == {RADII[2]: sorted(EMODULI, reverse=True)}
    everything = planning.moduli_reached(first, SCENE)
    assert len(everything) == len(RADII)
    with pytest.raises(ValueError, match="stores no quantity 'peak_stress'"):
        planning.moduli_reached(first, SCENE, lacking="peak_stress")


def test_only_some_radii():
    """--only-radii: the radii as printed, matched to 0.5 %, with their
    moduli; a radius matching none (or two) is named"""
    plan = {4.329539: [2.0, 1.0], 6.806744: [3.0], 9.116701: [1.5]}
    radii, moduli = planning.only_radii(list(plan), plan, [9.12, 4.33])
    assert radii == [4.329539, 9.116701]
    assert moduli == {4.329539: [2.0, 1.0], 9.116701: [1.5]}
    radii, moduli = planning.only_radii([3.0, 4.0], [5.0, 1.0], [4.0])
    assert radii == [4.0] and moduli == [5.0, 1.0]
    with pytest.raises(ValueError, match="6.9 um matches 0 of the "
                                         "sampling's radii"):
        planning.only_radii(list(plan), plan, [6.9])
    with pytest.raises(ValueError, match="matches 2"):
        planning.only_radii([4.0, 4.01], [1.0], [4.005])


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

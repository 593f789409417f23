"""The run store: round trip, keys, appends killed midway"""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np

from dclab_hyperlut.solver import Fluid
from dclab_hyperlut.solver.campaign.store import (append_runs, family_key,
                                                  read_runs, run_key,
                                                  run_record, stored_keys)
from dclab_hyperlut.solver.core.run_result import RunResult

from campaign_fakes import SCENE, fake_result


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

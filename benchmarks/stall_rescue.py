"""What stops a continuation at a stall, and whether a fresh mesh passes

Runs one radius along the moduli of a campaign store's converged runs
(``campaign --like``), records at each result the Jacobian's smallest
mode (inverse iteration: its size and where it lives), the principal
and surface stretches (``stall_stretch.py``); at a stall it restores the
last state and tries one step from it on the same mesh, after a fluid
remeshing and after a whole remeshing, at 2 % and 0.5 % in E.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/stall_rescue.py RADIUS \
        RESOLUTION CHORD_CONTRACTION OUT.jsonl [E1 E2 ...]

e.g. ``8.045 medium 0.25 out.jsonl`` (session 11: the stall at 1.182 kPa
of the medium chord campaign; the moduli default to those of
``lut_data/stores/HE-2D-NGS-26-coarse.h5``'s converged runs of the
nearest radius). One JSON line per result and per experiment.
"""
import json
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from stall_stretch import principal_stretches, surface_stretches  # noqa

from dclab_hyperlut.solver.core import geometry
from dclab_hyperlut.solver import Scene

from dclab_hyperlut.solver.core import continuation as run
from dclab_hyperlut.solver.campaign.planning import moduli_reached
from dclab_hyperlut.solver.cylinder.remesh_fluid import remesh_fluid
from dclab_hyperlut.solver.cylinder.remesh_whole import remesh

r, res, chord, out = (float(sys.argv[1]), sys.argv[2], float(sys.argv[3]),
                      sys.argv[4])
plan = moduli_reached("lut_data/stores/HE-2D-NGS-26-coarse.h5",
                      Scene(resolution=res))
key = min(plan, key=lambda k: abs(k - r))
emoduli = list(plan[key])
if len(sys.argv) > 5:
    emoduli = [float(e) for e in sys.argv[5:]]


def smallest_mode(model, iterations=25):
    ng = model.ng
    vec = model.gf.vec
    free = model.X.FreeDofs()
    model.a.AssembleLinearization(vec)
    solve = model._factorised(free)
    proj = ng.Projector(free, True)
    v = vec.CreateVector()
    w = vec.CreateVector()
    v.FV().NumPy()[:] = np.random.default_rng(0).standard_normal(len(v))
    v.data = proj * v
    v.data *= 1 / ng.Norm(v)
    sig = []
    for _ in range(iterations):
        solve(v, w)
        nw = ng.Norm(w)
        sig.append(1 / nw)
        v.data = (1 / nw) * w
    g = ng.GridFunction(model.X)
    g.vec.data = v
    dmode = g.components[2]
    d = model.gf.components[2]
    mats = model.mesh.GetMaterials()
    mask = ng.CF([1.0 if m == "cell" else 0.0 for m in mats])
    cf = ng.CF((ng.Norm(dmode), ng.x + d[0], ng.y + d[1], mask,
                ng.Norm(g.components[0])))
    pts = model.mesh.MapToAllElements(ng.IntegrationRule(ng.TRIG, 4), ng.VOL)
    vals = np.asarray(cf(pts)).reshape(-1, 5)
    cell = vals[vals[:, 3] > 0.5]
    fluid = vals[vals[:, 3] < 0.5]
    i = int(np.argmax(cell[:, 0]))
    j = int(np.argmax(fluid[:, 0]))
    # the mode's spatial extent in the cell: points above half its peak
    big = cell[cell[:, 0] > 0.5 * cell[i, 0]]
    parts = {}
    for k, name in enumerate(["u", "p", "d", "ps", "U"]):
        parts[name] = float(ng.Norm(g.components[k].vec))
    return {"sigma_min": sig[-1], "sigma_change": sig[-1] / sig[-2] - 1,
            "mode_d_cell_max": float(cell[i, 0]),
            "mode_d_cell_at": [float(cell[i, 1]), float(cell[i, 2])],
            "mode_d_fluid_max": float(fluid[j, 0]),
            "mode_d_fluid_at": [float(fluid[j, 1]), float(fluid[j, 2])],
            "mode_cell_extent_z": [float(big[:, 1].min()),
                                   float(big[:, 1].max())],
            "mode_cell_extent_r": [float(big[:, 2].min()),
                                   float(big[:, 2].max())],
            "mode_parts": parts}


captured = {}
original = geometry.measure


def measure(model):
    row = {"emodulus": model._mu.Get() * 3e-3,
        "ndof": model.X.ndof, "min_J": model.min_jacobian()}
    row.update(principal_stretches(model))
    row.update(surface_stretches(model))
    t0 = time.perf_counter()
    row.update(smallest_mode(model))
    row["mode_seconds"] = time.perf_counter() - t0
    captured["model"] = model
    captured["row"] = row
    return original(model)


geometry.measure = measure
scene = Scene(radius=key, resolution=res)
t0 = time.perf_counter()
with open(out, "a") as fh:
    for result in run.continuation(scene, emoduli, min_step=0.02,
                                   chord_contraction=chord):
        row = {"radius": key, "resolution": res, "chord": chord,
               "target": result.scene["emodulus"],
               "converged": result.converged, "deform": result.deform,
               "reason": result.reason, "seconds": result.seconds,
               "emodulus_reached": result.emodulus_reached,
               "remeshings": result.remeshings}
        if result.converged:
            row.update(captured["row"])
        fh.write(json.dumps(row) + "\n")
        fh.flush()
        print(json.dumps(row), flush=True)
    stalled = not result.converged
    if stalled:
        model = captured["model"]
        e_now = result.emodulus_reached
        start = model.gf.vec.FV().NumPy().copy()
        for way in ("same mesh", "fluid remesh", "full remesh"):
            for step in (0.02, 0.005):
                t1 = time.perf_counter()
                try:
                    if way == "same mesh":
                        new = model
                        new.gf.vec.FV().NumPy()[:] = start
                        new.set_emodulus(e_now)
                        pre = None
                    else:
                        model.gf.vec.FV().NumPy()[:] = start
                        model.set_emodulus(e_now)
                        new = (remesh_fluid if way == "fluid remesh"
                               else remesh)(model)
                        pre = new.newton(maxit=20)
                    new.set_emodulus(e_now * (1 - step))
                    rep = new.newton(maxit=15, patience=6)
                    row = {"radius": key, "resolution": res,
                           "experiment": way, "step": step,
                           "from": e_now,
                           "settled": None if pre is None else pre.converged,
                           "converged": rep.converged,
                           "residual": rep.residual, "reason": rep.reason,
                           "ndof": new.X.ndof,
                           "seconds": time.perf_counter() - t1}
                    if rep.converged:
                        row["deform"] = original(new).deform
                except Exception as exc:
                    row = {"radius": key, "experiment": way, "step": step,
                           "error": repr(exc)}
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                print(json.dumps(row), flush=True)
print("total", time.perf_counter() - t0)

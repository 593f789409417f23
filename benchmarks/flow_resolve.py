"""The flow solve after a remeshing: from the carried-over flow, or from Stokes

After a remeshing the flow (u, p) is solved around the fixed new shape
before the coupled problem. Two ways, alternated in one process on the
same new mesh and the same carried-over state (``remesh.transfer_flow``):

- ``transferred``: Newton's method for the power law from the carried-over
  flow (the solver before session 12);
- ``stokes``: ``SteadyFSI.solve_flow``: Stokes flow at the power law's
  consistency with the scene's boundary data (one linear solve), then
  Newton's method from it.

For each scene (a radius continued from a stiff start to a modulus in
steps of 1/1.3, halved where Newton fails) and each remeshing (the
fluid alone, and the whole mesh):
Newton steps, seconds (median of ``--repeat``), the largest difference
between the two flows relative to the largest velocity, and the Newton
steps of the coupled problem that follow (``newton(maxit=20)`` after the
fluid remeshing, ``remesh.settle`` after the whole one, as the
continuation does). ``--geometry square``: the square channel's fluid
remeshing (``fluid_remesh3d.remesh_fluid(..., solve=False)``).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/flow_resolve.py \\
        --resolution medium --scenes 3.09:1.2 9.6:3.2 --repeat 1
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from dclab_hyperlut.solver.core import newton
from dclab_hyperlut.solver import Scene

from dclab_hyperlut.solver.core import steady_fsi as steady
from dclab_hyperlut.solver.core.geometry import model_for
from dclab_hyperlut.solver.cylinder.remesh_fluid import remesh_fluid
from dclab_hyperlut.solver.cylinder.remesh_whole import remesh, settle


class _Captured(Exception):
    """Raised in place of the flow solve: the new model, flow carried over"""

    def __init__(self, model):
        super().__init__("captured")
        self.model = model


def carried_over(model, way):
    """The model `way` builds, stopped before its flow solve"""
    original = steady.SteadyFSI.solve_flow

    def capture(self, *args, **kwargs):
        raise _Captured(self)

    steady.SteadyFSI.solve_flow = capture
    try:
        way(model)
    except _Captured as cap:
        return cap.model
    finally:
        steady.SteadyFSI.solve_flow = original
    raise RuntimeError(f"{way.__name__} did not solve the flow")


def continued(radius: float, emodulus: float, resolution: str,
              geometry: str = "cylinder"):
    """A model continued from a stiff start to `emodulus` [kPa], steps of
    1/1.3 in E, halved where Newton's method fails"""
    scene = Scene(geometry=geometry, radius=radius, resolution=resolution,
                  emodulus=30.0)
    model = model_for(scene)
    assert model.stiff_start(30.0).converged
    emod, ratio = 30.0, 1.3
    while emod > emodulus * (1 + 1e-12):
        nxt = max(emodulus, emod / ratio)
        saved = model.gf.vec.FV().NumPy().copy()
        model.set_emodulus(nxt)
        if model.newton(patience=6).converged:
            emod = nxt
            continue
        model.gf.vec.FV().NumPy()[:] = saved
        ratio = ratio ** 0.5
        if ratio < 1.01:
            raise RuntimeError(f"r = {radius}: the continuation stalled at "
                               f"{emod:.3g} kPa")
    return model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="medium",
                    choices=["coarse", "medium", "fine"])
    ap.add_argument("--scenes", nargs="+", default=["3.09:1.2", "9.6:3.2"],
                    help="radius [um]:Young's modulus [kPa]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--chord-contraction", type=float, default=0.0)
    ap.add_argument("--geometry", default="cylinder",
                    choices=["cylinder", "square"])
    args = ap.parse_args()
    if args.geometry == "square":
        from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid as r3
        ways = (r3,)
    else:
        ways = (remesh_fluid, remesh)
    print("| r [um] | E [kPa] | remeshing | ndof | way | flow Newton steps "
          "| flow s (median) | then coupled steps | max |du| / max |u| |")
    print("|---|---|---|---|---|---|---|---|---|")
    for item in args.scenes:
        radius, emod = (float(v) for v in item.split(":"))
        model = continued(radius, emod, args.resolution, args.geometry)
        for way in ways:
            new = (way(model, solve=False) if args.geometry == "square"
                   else carried_over(model, way))
            start = new.gf.vec.FV().NumPy().copy()
            nflow = (new.X.components[0].ndof
                     + new.X.components[1].ndof)
            nu = new.X.components[0].ndof
            out = {"transferred": [], "stokes": []}
            flows, steps, coupled = {}, {}, {}
            for _ in range(args.repeat):
                for name in out:
                    new.gf.vec.FV().NumPy()[:] = start
                    t0 = time.perf_counter()
                    with newton.chord_steps(args.chord_contraction):
                        if name == "stokes":
                            rep = new.solve_flow()
                        else:
                            rep = new.newton(maxit=steady.FLOW_MAXIT,
                                             freedofs=new.flow_dofs())
                    out[name].append(time.perf_counter() - t0)
                    steps[name] = (rep.iterations, rep.converged)
                    flows[name] = new.gf.vec.FV().NumPy()[:nflow].copy()
                    if name not in coupled:
                        with newton.chord_steps(args.chord_contraction):
                            if way is remesh:
                                try:
                                    settle(new)
                                    coupled[name] = "settled"
                                except Exception as exc:
                                    coupled[name] = f"failed: {exc}"
                            else:
                                crep = new.newton(maxit=20)
                                coupled[name] = (f"{crep.iterations}"
                                                 f"{'' if crep.converged else ' (failed)'}")
            umax = np.max(np.abs(flows["stokes"][:nu]))
            diff = np.max(np.abs(flows["stokes"][:nu]
                                 - flows["transferred"][:nu])) / umax
            for name in out:
                its, conv = steps[name]
                print(f"| {radius:g} | {emod:g} | {way.__name__} | "
                      f"{new.X.ndof} | {name} | {its}"
                      f"{'' if conv else ' (not converged)'} | "
                      f"{statistics.median(out[name]):.2f} | "
                      f"{coupled[name]} | {diff:.1e} |", flush=True)


if __name__ == "__main__":
    main()

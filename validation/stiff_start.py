"""The stiff start: Stokes flow with its own or with the scene's boundary data

Every continuation starts from a nearly rigid cell (30 kPa here): Stokes
flow at the power law's consistency, then Newton's method for the power
law from it. ``SteadyFSI.stiff_start`` keeps the scene's boundary data
(the power law's developed inflow and outlet pressure); the alternative
``stokes-own`` gives the Stokes solve Stokes' own inflow profile and
outlet pressure. Each way on a new model of the same scene, one process:
power-law Newton steps, seconds, cell speed.

Usage::

    PATH=.venv/bin:$PATH OPENBLAS_NUM_THREADS=1 python \\
        validation/stiff_start.py --resolution medium --radii 3.09 9.6
    ... --geometry square --resolution coarse --radii 7.82
"""
from __future__ import annotations

import argparse
import time

from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.core.geometry import model_for


def stokes_own(model, emodulus: float):
    """The stiff start with Stokes' own inflow and outlet pressure"""
    model.set_emodulus(emodulus)
    model._power.Set(0.0)
    model.set_inflow()
    rep = model.newton()
    if not rep.converged:
        return rep
    model._power.Set(1.0)
    model.set_inflow()
    return model.newton(maxit=40)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", default="cylinder",
                    choices=["cylinder", "square"])
    ap.add_argument("--resolution", default="medium",
                    choices=["coarse", "medium", "fine"])
    ap.add_argument("--radii", type=float, nargs="+", default=[3.09, 9.6])
    args = ap.parse_args()
    print("| geometry | r [um] | unknowns | way | power-law Newton steps | s "
          "| cell speed [um/ms] |")
    print("|---|---|---|---|---|---|---|")
    for radius in args.radii:
        scene = Scene(geometry=args.geometry, radius=radius,
                      resolution=args.resolution, emodulus=30.0)
        for way in ("stokes-own", "scene's"):
            model = model_for(scene)
            t0 = time.perf_counter()
            rep = (stokes_own(model, 30.0) if way == "stokes-own"
                   else model.stiff_start(30.0))
            sec = time.perf_counter() - t0
            print(f"| {args.geometry} | {radius:g} | {model.X.ndof} | {way} "
                  f"| {rep.iterations}{'' if rep.converged else ' (failed)'}"
                  f" | {sec:.1f} | {model.speed():.8f} |", flush=True)


if __name__ == "__main__":
    main()

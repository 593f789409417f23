"""Validation runs of the axisymmetric solver (docs/solver.md)

Seed scene (r = 7.82 um, 20 um, 0.04 uL/s, 0.6 % MC-PBS power law,
neo-Hookean) at the given moduli and remeshing thresholds; prints one
markdown row per run: D, area, volume, cell speed, remeshings (failed),
smallest mesh Jacobian, seconds.

Usage::

    python validation/validate_solver.py --emodulus 1.5 1.3 1.0 \\
        --threshold 0 0.85 --resolution coarse
"""
from __future__ import annotations

import argparse

from dclab_hyperlut.solver import Scene, simulate
from dclab_hyperlut.solver.core import continuation as solver_run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--emodulus", type=float, nargs="+", default=[2, 1.5])
    ap.add_argument("--threshold", type=float, nargs="+",
                    default=[solver_run.REMESH_JACOBIAN],
                    help="remeshing thresholds (0: no remeshing)")
    ap.add_argument("--radius", type=float, default=7.82)
    ap.add_argument("--resolution", default="coarse")
    args = ap.parse_args()
    print("| E [kPa] | threshold | converged | D | area [um^2] | volume "
          "[um^3] | speed [m/s] | remeshings (failed) | min J | s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for emod in args.emodulus:
        for thr in args.threshold:
            solver_run.REMESH_JACOBIAN = thr
            r = simulate(Scene(radius=args.radius, emodulus=emod,
                               resolution=args.resolution))
            fmt = (lambda v, f: format(v, f) if v is not None else "-")
            print(f"| {emod:g} | {thr:g} | {r.converged} | "
                  f"{fmt(r.deform, '.5f')} | {fmt(r.area_um, '.2f')} | "
                  f"{fmt(r.volume, '.2f')} | {fmt(r.cell_speed, '.5f')} | "
                  f"{r.remeshings} ({r.remesh_failures}) | "
                  f"{r.min_mesh_jacobian:.2f} | {r.seconds:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()

"""Where one Newton step's time goes in the square channel: assembly,
factorisation, residual, back substitution (docs/solver-cost.md)

Builds the model of one square-channel scene (undeformed cell, E = 30
kPa) and times,
``--repeat`` times in one process: the Jacobian's assembly
(``AssembleLinearization``), its sparse factorisation (the model's
solvers, MKL Pardiso first in 3D), one residual and one back
substitution. Prints the unknowns and the nonzeros.

Usage::

    PATH=.venv/bin:$PATH OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \\
        python benchmarks/newton_step_cost.py --radius 9.0 --resolution medium
"""
from __future__ import annotations

import argparse
import time

from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.core.linear_algebra import sparse_inverse


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radius", type=float, default=7.82)
    ap.add_argument("--resolution", default="coarse",
                    choices=["coarse", "medium", "fine"])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    from dclab_hyperlut.solver.square.model import SquareFSI
    scene = Scene(geometry="square", radius=args.radius,
                  resolution=args.resolution)
    t0 = time.perf_counter()
    model = SquareFSI(scene)
    print(f"square, r = {args.radius} um, {args.resolution}: "
          f"{model.X.ndof} unknowns, model in "
          f"{time.perf_counter() - t0:.1f} s")
    model.set_emodulus(30.0)
    free = model.X.FreeDofs()
    vec = model.gf.vec
    res, du = vec.CreateVector(), vec.CreateVector()
    print("| assembly [s] | factorisation [s] | residual [s] | "
          "back substitution [s] | nonzeros |")
    print("|---|---|---|---|---|")
    for _ in range(args.repeat):
        t = time.perf_counter()
        model.a.AssembleLinearization(vec)
        t_asm = time.perf_counter() - t
        t = time.perf_counter()
        inv = sparse_inverse(model.a.mat, free, model.inverses)
        t_fac = time.perf_counter() - t
        t = time.perf_counter()
        model.a.Apply(vec, res)
        t_res = time.perf_counter() - t
        t = time.perf_counter()
        du.data = inv * res
        t_sol = time.perf_counter() - t
        print(f"| {t_asm:.2f} | {t_fac:.2f} | {t_res:.2f} | {t_sol:.2f} | "
              f"{model.a.mat.nze} |", flush=True)


if __name__ == "__main__":
    main()

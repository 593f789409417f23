"""Newton's method with and without chord steps, one continuation each

The same continuation (``run.continuation``) with its
``chord_contraction`` at 0 (Newton's method: a Jacobian per
step, the default) and at ``--contraction`` (a step with the last
Jacobian is kept when it contracts the residual by that factor),
alternated in one process,
``--repeat`` times each: wall seconds (median), the largest relative
difference in D and in the area between the two, and the stall reached.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/newton_chord.py \\
        --radius 7.82 --resolution coarse --emoduli 30 5 2 1.5 1.2 1.1
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from dclab_hyperlut.solver import Scene, continuation


def run(scene: Scene, emoduli, contraction: float):
    t0 = time.perf_counter()
    res = list(continuation(scene, emoduli, chord_contraction=contraction))
    return time.perf_counter() - t0, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", default="cylinder",
                    choices=["cylinder", "square"])
    ap.add_argument("--radius", type=float, default=7.82)
    ap.add_argument("--resolution", default="coarse",
                    choices=["coarse", "medium", "fine"])
    ap.add_argument("--emoduli", type=float, nargs="+",
                    default=[30, 5, 2, 1.5, 1.2, 1.1])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--contraction", type=float, default=0.25)
    args = ap.parse_args()
    if not 0 < args.contraction < 1:
        ap.error(f"--contraction must lie in (0, 1), got {args.contraction}")
    scene = Scene(geometry=args.geometry, radius=args.radius,
                  resolution=args.resolution)
    contraction = args.contraction
    seconds = {0.0: [], contraction: []}
    results = {}
    for _ in range(args.repeat):
        for c in seconds:
            s, results[c] = run(scene, args.emoduli, c)
            seconds[c].append(s)
    newton, chord = results[0.0], results[contraction]
    both = [(a, b) for a, b in zip(newton, chord)
            if a.converged and b.converged]
    d = max((abs(b.deform / a.deform - 1) for a, b in both), default=np.nan)
    area = max((abs(b.area_um / a.area_um - 1) for a, b in both),
               default=np.nan)
    print(f"{args.geometry}, r = {args.radius} um, {args.resolution}, "
          f"moduli {args.emoduli}")
    print("| Newton | converged | softest E reached [kPa] | continuation "
          "steps | remeshings | s (median of "
          f"{args.repeat}) |")
    print("|---|---|---|---|---|---|")
    for c, label in ((0.0, "a Jacobian per step"),
                     (contraction, f"chord steps ({contraction})")):
        res = results[c]
        ok = [r for r in res if r.converged]
        print(f"| {label} | {len(ok)} of {len(res)} | "
              f"{min(r.scene['emodulus'] for r in ok) if ok else np.nan} | "
              f"{res[-1].continuation_steps} | {res[-1].remeshings} | "
              f"{statistics.median(seconds[c]):.1f} |")
    ratio = statistics.median(seconds[contraction]) / statistics.median(
        seconds[0.0])
    print(f"\ntime ratio chord / Newton: {ratio:.2f}; largest difference "
          f"on {len(both)} moduli converged in both: D {d:.1e}, "
          f"area {area:.1e}")


if __name__ == "__main__":
    main()

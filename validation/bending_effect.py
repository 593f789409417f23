"""What the surface's bending stiffness does to D and to the reach of the
continuation (docs/validation-square.md, "The surface's bending stiffness")

Runs the continuation (with remeshing) of one cell without and with each
``--bending BETA LENGTH`` (``Scene.bending``) through the same moduli and
prints, per modulus, D without, each regularised D over it, and the
unregularised surface's smallest stretch (below 0.646 a neo-Hookean
surface creases); a continuation that stalls gives its softest state
and ends its column.

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/bending_effect.py \\
        --geometry cylinder --resolution coarse --bending 0.1 0.87 \\
        --emoduli 3 2 1.5 1.2 1.0 0.9 0.8
"""
from __future__ import annotations

import argparse
import math


def runs(scene, emoduli, min_step):
    """{E: (D, smallest surface stretch)} of the converged results, the
    softest state before a stall included"""
    from dclab_hyperlut.solver.core.continuation import continuation
    out = {}
    for res in continuation(scene, emoduli, min_step=min_step):
        if res.converged:
            out[res.scene["emodulus"]] = (res.deform, res.min_surface_stretch)
    return out


def main() -> None:
    from dclab_hyperlut.solver.core.scene import Scene
    from dclab_hyperlut.solver.core.surface_bending import SurfaceBending
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", choices=["cylinder", "square"],
                    default="cylinder")
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--radius", type=float, default=7.82)
    ap.add_argument("--bending", type=float, nargs=2, action="append",
                    required=True, metavar=("BETA", "LENGTH"))
    ap.add_argument("--emoduli", type=float, nargs="+",
                    default=[3, 2, 1.5, 1.2, 1.0])
    ap.add_argument("--min-step", type=float, default=0.02)
    args = ap.parse_args()
    base = Scene(geometry=args.geometry, resolution=args.resolution,
                 radius=args.radius)
    plain = runs(base, args.emoduli, args.min_step)
    bent = [runs(base.with_(bending=SurfaceBending(*b)), args.emoduli,
                 args.min_step) for b in args.bending]
    names = [f"beta {b[0]:g}, l {b[1]:g} um" for b in args.bending]
    print("| E [kPa] | D | smallest stretch | "
          + " | ".join(f"D ({n}) | / D" for n in names) + " |")
    print("|---|---|---|" + "---|---|" * len(names))
    for e in sorted({*plain, *(k for b in bent for k in b)}, reverse=True):
        d, stretch = plain.get(e, (math.nan, math.nan))
        row = f"| {e:.4g} | {d:.5f} | {stretch:.3f} |"
        for b in bent:
            db = b.get(e, (math.nan,))[0]
            row += f" {db:.5f} | {db / d:.4f} |"
        print(row, flush=True)


if __name__ == "__main__":
    main()

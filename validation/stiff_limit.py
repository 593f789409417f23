"""The stiff limit D E^2 -> const of a run store against a table (docs/validation-square.md)

Deformation is the circularity deficit of the projected contour, which
is quadratic in a small shape perturbation; the perturbation of a stiff
cell is linear in 1/E (the flow's traction on a nearly rigid cell does
not depend on E). So along a radius D E^2 tends to a constant as
E -> infinity, approached smoothly in 1/E, and an additive offset D0 of
the deformation (a floor from a polygonal contour, say) shows up as
D E^2 growing like D0 E^2 at the stiff end.

For each radius of a store (converged runs with D > 5e-4, stiff to
soft) this prints D E^2 of the runs and of the reference table at the
same (area, D): c_ref = D E_ref^2, with E_ref the reference's modulus
there, in the runs' own scene (as ``compare_store.py``). Under the E^-2
law, E_ours / E_ref = sqrt(c_ours / c_ref), so a relative excess of
c_ref over c_ours is the deviation in E that ``compare_store.py``
reports at small D. Then, per radius, the spread of each c over the
runs with D < ``--below`` and the offset D0 = D (1 - c_ours / c_ref)
that would explain the excess.

Usage::

    python validation/stiff_limit.py lut_data/stores/HE-3D-NGS-26-medium-v2.h5 \\
        --reference HE-3D-FEM-22
"""
from __future__ import annotations

import argparse

import numpy as np
from table_ratio import modulus

from dclab_hyperlut.solver.campaign.store import read_runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--reference", default="HE-3D-FEM-22")
    ap.add_argument("--below", type=float, default=0.005,
                    help="the stiff end: runs with D below this "
                         "(default 0.005)")
    ap.add_argument("--per-run", action="store_true",
                    help="also print every run's D E^2 and the reference's")
    args = ap.parse_args()
    runs = read_runs(args.store)
    ok = runs[runs["converged"].astype(bool) & (runs["deform"] > 5e-4)]
    print(f"{args.store}: {len(ok)} converged runs with D > 5e-4; "
          f"reference {args.reference}\n")
    print(f"| r [um] | stiff runs (D < {args.below}) | D range | "
          f"D E^2 ours: max/min - 1 | D E^2 {args.reference}: max/min - 1 "
          f"| E_ours/E_ref, stiffest | D0 = D (1 - c/c_ref), median |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for r, grp in ok.groupby("radius"):
        grp = grp.sort_values("emodulus", ascending=False)
        d = grp["deform"].to_numpy()
        e = grp["emodulus"].to_numpy()
        e_ref = modulus(args.reference, grp["area_um"].to_numpy(), d)
        c, c_ref = d * e**2, d * e_ref**2
        if args.per_run:
            for di, ei, ci, cri in zip(d, e, c, c_ref):
                rows.append(f"  r {r:.2f}  E {ei:7.3f}  D {di:.5f}  "
                            f"D E^2 {ci:.5f}  reference {cri:.5f}")
        stiff = (d < args.below) & np.isfinite(c_ref)
        if stiff.sum() < 2:
            continue
        spread = c[stiff].max() / c[stiff].min() - 1
        spread_ref = c_ref[stiff].max() / c_ref[stiff].min() - 1
        offset = np.median(d[stiff] * (1 - c[stiff] / c_ref[stiff]))
        print(f"| {r:.2f} | {stiff.sum()} | {d[stiff].min():.5f}-"
              f"{d[stiff].max():.5f} | {spread:+.2%} | {spread_ref:+.2%} | "
              f"{e[stiff][0] / e_ref[stiff][0]:.3f} | {offset:.2e} |")
    if rows:
        print("\n" + "\n".join(rows))


if __name__ == "__main__":
    main()

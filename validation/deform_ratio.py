"""D in one store against another table's at the same radius and
modulus: D(square) / D(cylinder) per radius (docs/validation-square.md)

Issue #5 checks that the square channel's deformation tends to the
cylinder's as the cell shrinks (the cell sees less of the corners). For
every converged run of a store (D > 5e-4), the other table's D at the
run's radius and modulus, interpolated linearly in (log r, log E) on its
records (a densified table holds a grid of radii and moduli; NaN outside
it), and the ratio; printed per radius: the median ratio and its range.

Usage::

    python validation/deform_ratio.py lut_data/stores/HE-3D-NGS-26-medium-v2.h5 \\
        --table HE-2D-NGS-26
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy.interpolate import LinearNDInterpolator

from dclab_hyperlut.catalog import load_table
from dclab_hyperlut.solver.campaign.store import read_runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--table", default="HE-2D-NGS-26")
    args = ap.parse_args()
    runs = read_runs(args.store)
    ok = runs[runs["converged"].astype(bool) & (runs["deform"] > 5e-4)]
    rec = load_table(args.table).records
    log_d = LinearNDInterpolator(
        np.column_stack([np.log(rec["radius"]), np.log(rec["emodulus"])]),
        np.log(rec["deform"]))
    other = np.exp(log_d(np.log(ok["radius"]), np.log(ok["emodulus"])))
    ratio = ok["deform"].to_numpy() / other
    print(f"D({args.store}) / D({args.table}) at the same radius and "
          "modulus\n")
    print("| r [um] | runs inside | median | min-max | E range [kPa] |")
    print("|---|---|---|---|---|")
    for r in np.unique(ok["radius"]):
        sel = (ok["radius"].to_numpy() == r) & np.isfinite(ratio)
        if not sel.any():
            continue
        e = ok["emodulus"].to_numpy()[sel]
        print(f"| {r:.2f} | {sel.sum()} | {np.median(ratio[sel]):.3f} | "
              f"{ratio[sel].min():.3f}-{ratio[sel].max():.3f} | "
              f"{e.min():.3g}-{e.max():.3g} |")


if __name__ == "__main__":
    main()

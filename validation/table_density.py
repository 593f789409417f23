"""Interpolation error of a table against its sampling density (docs/solver-campaigns.md)

How dense must a regenerated table be? The dense COMSOL table
HE-2D-FEM-22 (216 isoelastics, about 76 points each) serves as the
truth: it is thinned to every k-th isoelastic (in the order of E) and
every j-th point along each isoelastic (in the order of area), and the
thinned table's piecewise linear interpolant (dclab's: Delaunay in the
normalised (area, deformation) plane) is evaluated at the records left
out. Prints, per density, the number of records, the equivalent sampling
(moduli x radii) and the median and 95th percentile of
|E_interp / E - 1| for the left-out records with D > 5e-4 inside the
thinned table's hull (and for those with D > 0.005).

Usage::

    python validation/table_density.py
    python validation/table_density.py --lut HE-2D-FEM-22 --steps 1,2 4,4 8,8
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy.interpolate import LinearNDInterpolator

from dclab_hyperlut.catalog import load_table


def thin(area, deform, emod, k: int, j: int) -> np.ndarray:
    """Mask of the records kept: every k-th isoelastic, every j-th point
    along it (both ends of each isoelastic kept)"""
    keep = np.zeros(area.size, dtype=bool)
    levels = np.unique(emod)
    for idx, level in enumerate(levels):
        if idx % k and idx != len(levels) - 1:
            continue
        on = np.flatnonzero(emod == level)
        on = on[np.argsort(area[on])]
        sel = on[::j]
        keep[sel] = True
        keep[on[-1]] = True
    return keep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lut", default="HE-2D-FEM-22")
    ap.add_argument("--steps", nargs="+",
                    default=["1,2", "2,2", "2,4", "4,4", "4,8", "8,8",
                             "16,8", "16,16"],
                    help="k,j: every k-th isoelastic, every j-th point")
    args = ap.parse_args()
    table = load_table(args.lut)
    area = table.column("area_um")
    deform = table.column("deform")
    emod = table.column("emodulus")
    n_iso = len(np.unique(emod))
    per_iso = area.size / n_iso
    norm = np.array([area.max(), deform.max()])
    print(f"{args.lut}: {area.size} records, {n_iso} isoelastics, "
          f"{per_iso:.0f} points each on average\n")
    print("| every k-th E, j-th point | records | moduli x points | "
          "median |dE/E| | 95th pct |dE/E| | 99th pct | left out | "
          "median, D > 0.005 | 95th pct, D > 0.005 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for step in args.steps:
        k, j = (int(v) for v in step.split(","))
        keep = thin(area, deform, emod, k, j)
        pts = np.column_stack([area, deform]) / norm
        interp = LinearNDInterpolator(pts[keep], emod[keep])
        out = ~keep & (deform > 5e-4)
        est = interp(pts[out])
        ok = np.isfinite(est)
        dev = np.abs(est[ok] / emod[out][ok] - 1)
        big = deform[out][ok] > 0.005
        print(f"| {k}, {j} | {keep.sum()} | "
              f"{len(np.unique(emod[keep]))} x {per_iso / j:.0f} | "
              f"{np.median(dev):.4f} | {np.percentile(dev, 95):.4f} | "
              f"{np.percentile(dev, 99):.4f} | {ok.sum()} | "
              f"{np.median(dev[big]):.4f} | {np.percentile(dev[big], 95):.4f}"
              " |", flush=True)


if __name__ == "__main__":
    main()

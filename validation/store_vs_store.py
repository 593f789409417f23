"""The same runs in two stores: a preset against a finer one (docs/solver-cost.md)

For every (radius, modulus) converged in both stores (e.g. a coarse
campaign and the same table at the medium preset, ``campaign --like``):
the relative difference of D and of the area, and the error in E that
the difference in D makes in a table, through the local slope
d ln D / d ln E of the finer store's runs of that radius (central
differences in log E). Printed per band of D: runs, median and 95th
percentile of |.| for D, area and E, and the signed median of D.
Then, per radius, the cost and reach of each store: the runs' own
seconds (all runs, converged or not, as stored), the converged runs and
the softest modulus converged.

Usage::

    python validation/store_vs_store.py \\
        lut_data/stores/HE-2D-NGS-26-coarse.h5 \\
        lut_data/stores/HE-2D-NGS-26-medium-like-coarse.h5
"""
from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from dclab_hyperlut.solver.campaign.store import read_runs

BANDS = ((5e-4, 0.005), (0.005, 0.02), (0.02, 0.05), (0.05, 0.2),
         (5e-4, 0.2))


def converged(path: str) -> pd.DataFrame:
    """Converged runs with D > 5e-4, keyed by rounded radius and modulus"""
    runs = read_runs(path)
    runs = runs[runs["converged"].astype(bool)
                & (runs["deform"].astype(float) > 5e-4)].copy()
    runs["r"] = runs["radius"].astype(float).round(6)
    runs["e"] = runs["emodulus"].astype(float).round(6)
    return runs[["r", "e", "deform", "area_um"]].astype(float)


def local_slope(runs: pd.DataFrame) -> pd.Series:
    """d ln D / d ln E of each run along its radius (central differences)"""
    out = pd.Series(np.nan, index=runs.index)
    for _, grp in runs.groupby("r"):
        grp = grp.sort_values("e")
        if len(grp) < 2:
            continue
        out[grp.index] = np.gradient(np.log(grp["deform"].to_numpy()),
                                     np.log(grp["e"].to_numpy()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", help="the store under test (e.g. coarse)")
    ap.add_argument("finer", help="the reference store (e.g. medium)")
    args = ap.parse_args()
    a, b = converged(args.store), converged(args.finer)
    b["slope"] = local_slope(b)
    both = a.merge(b, on=["r", "e"], suffixes=("", "_ref"))
    both["dD"] = both["deform"] / both["deform_ref"] - 1
    both["dA"] = both["area_um"] / both["area_um_ref"] - 1
    # a table maps D to E along the isoelastic's neighbour: at fixed
    # area, ln E moves by ln D / slope
    both["dE"] = np.expm1(-np.log1p(both["dD"]) / both["slope"])
    print(f"{len(both)} runs converged in both (D > 5e-4), radii "
          f"{both['r'].min():.3g}-{both['r'].max():.3g} um, D up to "
          f"{both['deform_ref'].max():.3f}")
    print("| D band | runs | D: median (signed), p95 | area: p95 | "
          "E: median, p95 |")
    print("|---|---|---|---|---|")
    for lo, hi in BANDS:
        sel = both[(both["deform_ref"] > lo) & (both["deform_ref"] <= hi)]
        if sel.empty:
            continue
        dd, da = sel["dD"], sel["dA"].abs()
        de = sel["dE"].dropna().abs()
        print(f"| {lo:g}-{hi:g} | {len(sel)} | {dd.median():+.2%}, "
              f"{dd.abs().quantile(0.95):.2%} | {da.quantile(0.95):.3%} | "
              f"{de.median():.2%}, {de.quantile(0.95):.2%} |")
    print_cost(args.store, args.finer)


def print_cost(*paths: str) -> None:
    """Per radius and store: runs' seconds, converged runs, softest E"""
    per = []
    for path in paths:
        runs = read_runs(path)
        runs["r"] = runs["radius"].astype(float).round(3)
        ok = runs["converged"].astype(bool)
        per.append(pd.DataFrame({
            "s": runs.groupby("r")["seconds"].sum(),
            "runs": runs.groupby("r").size(),
            "ok": ok.groupby(runs["r"]).sum(),
            "softest": runs[ok].groupby("r")["emodulus"].min()}))
    print("\n| r [um] | " + " | ".join(
        f"store {k + 1}: s, converged / runs, softest E [kPa]"
        for k in range(len(paths))) + " |")
    print("|---|" + "---|" * len(paths))
    radii = sorted(set().union(*(p.index for p in per)))
    for r in radii:
        cells = []
        for p in per:
            if r in p.index:
                row = p.loc[r]
                cells.append(f"{row['s']:.0f}, {row['ok']:.0f} / "
                             f"{row['runs']:.0f}, {row['softest']:.3f}")
            else:
                cells.append("-")
        print(f"| {r} | " + " | ".join(cells) + " |")
    print("| all | " + " | ".join(f"{p['s'].sum():.0f}, {p['ok'].sum():.0f}"
                                   f" / {p['runs'].sum():.0f}"
                                   for p in per) + " |")


if __name__ == "__main__":
    main()

"""Regenerated runs against a reference table (docs/solver.md)

For every converged run of a campaign store, the reference table's
Young's modulus at the run's (area, deformation) in the run's own scene
(no pixelation correction: simulated shapes are exact; the medium is the
reference table's own viscosity, so that Mietke scaling is the identity),
and the ratio E_ours / E_ref. Prints the reached range per radius, then
median and 95th percentile of |E_ours / E_ref - 1| overall and per area
band, for the runs inside the reference's support.

Usage::

    python benchmarks/compare_store.py lut_data/stores/HE-2D-NGS-26-coarse.h5 \\
        --reference HE-2D-FEM-22
"""
from __future__ import annotations

import argparse
import warnings

import numpy as np

from dclab_hyperlut import get_emodulus
from dclab_hyperlut.catalog import load_table
from dclab_hyperlut.solver.store import read_runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--reference", default="HE-2D-FEM-22")
    args = ap.parse_args()
    runs = read_runs(args.store)
    ref = load_table(args.reference)
    ok = runs[runs["converged"].astype(bool)].copy()
    print(f"{len(runs)} runs, {len(ok)} converged\n")
    print("| r [um] | converged / runs | softest E reached [kPa] | largest D "
          "| area [um^2] |")
    print("|---|---|---|---|---|")
    for r, grp in runs.groupby("radius"):
        good = grp[grp["converged"].astype(bool)]
        print(f"| {r:.2f} | {len(good)} / {len(grp)} | "
              f"{good['emodulus'].min():.3g} | {good['deform'].max():.4f} | "
              f"{good['area_um'].min():.0f}-{good['area_um'].max():.0f} |")
    ok = ok[ok["deform"] > 5e-4]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e_ref = get_emodulus(
            deform=ok["deform"].to_numpy(), area_um=ok["area_um"].to_numpy(),
            medium=ref.reference_viscosity, channel_width=ref.channel_width,
            flow_rate=ref.flow_rate, px_um=0, temperature=None,
            lut_data=ref, method="exact")
    ok["ratio"] = ok["emodulus"].to_numpy() / e_ref
    inside = ok[np.isfinite(ok["ratio"])]
    dev = np.abs(inside["ratio"] - 1)
    print(f"\n{len(inside)} of {len(ok)} runs with D > 5e-4 inside the "
          f"support of {args.reference}")
    print("\n| area [um^2] | runs | median E_ours/E_ref | median |dev| | "
          "95th pct |dev| | D range |")
    print("|---|---|---|---|---|---|")
    bands = [(0, 60), (60, 120), (120, 180), (180, 240), (240, 400)]
    for lo, hi in bands + [(0, 1e9)]:
        sel = inside[(inside["area_um"] >= lo) & (inside["area_um"] < hi)]
        if not len(sel):
            continue
        d = np.abs(sel["ratio"] - 1)
        name = "all" if hi > 1e8 else f"{lo}-{hi}"
        print(f"| {name} | {len(sel)} | {np.median(sel['ratio']):.4f} | "
              f"{np.median(d):.4f} | {np.percentile(d, 95):.4f} | "
              f"{sel['deform'].min():.4f}-{sel['deform'].max():.4f} |")


if __name__ == "__main__":
    main()

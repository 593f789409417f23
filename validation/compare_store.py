"""Regenerated runs against a reference table (docs/validation-cylinder.md, docs/validation-square.md)

For every converged run of a campaign store, the reference table's
Young's modulus at the run's (area, deformation) in the run's own scene
(no pixelation correction: simulated shapes are exact; the medium is the
reference table's own viscosity, so that Mietke scaling is the identity),
and the ratio E_ours / E_ref. Prints the reached range per radius, then
median and 95th percentile of |E_ours / E_ref - 1| overall and per area
band, for the runs inside the reference's support. Runs with D <= 5e-4
are left out, and with ``--max-deform`` those above that D;
``--deform-bands`` adds the same statistics per band of D, ``--per-run``
the ratio of each run, ``--deform-offset D0`` looks the reference up at
D + D0.

Usage::

    python validation/compare_store.py lut_data/stores/HE-2D-NGS-26-coarse.h5 \\
        --reference HE-2D-FEM-22
    python validation/compare_store.py \\
        lut_data/stores/LE-2D-NGS-validation-coarse.h5 \\
        --reference LE-2D-FEM-19 --max-deform 0.05 --deform-bands 0.005 0.02
"""
from __future__ import annotations

import argparse
import warnings

import numpy as np

from dclab_hyperlut import get_emodulus
from dclab_hyperlut.catalog import load_table
from dclab_hyperlut.solver.campaign.store import read_runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--reference", default="HE-2D-FEM-22")
    ap.add_argument("--max-deform", type=float, default=None,
                    help="leave out the runs with a larger deformation "
                         "(default: no limit)")
    ap.add_argument("--deform-bands", type=float, nargs="+", default=None,
                    metavar="D", help="also print the statistics per band "
                                      "of deformation, split at these D")
    ap.add_argument("--deform-offset", type=float, default=0.0,
                    metavar="D0", help="look the reference up at D + D0: "
                    "the comparison if the reference's deformations carry "
                    "an additive offset D0 (validation/stiff_limit.py; "
                    "default 0)")
    ap.add_argument("--per-run", action="store_true",
                    help="also print E_ours / E_ref (D) of each run, per "
                         "radius from stiff to soft")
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
    if args.max_deform is not None:
        ok = ok[ok["deform"] <= args.max_deform]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e_ref = get_emodulus(
            deform=ok["deform"].to_numpy() + args.deform_offset, area_um=ok["area_um"].to_numpy(),
            medium=ref.reference_viscosity, channel_width=ref.channel_width,
            flow_rate=ref.flow_rate, px_um=0, temperature=None,
            lut_data=ref, method="exact")
    ok["ratio"] = ok["emodulus"].to_numpy() / e_ref
    inside = ok[np.isfinite(ok["ratio"])]
    limit = ("" if args.max_deform is None
             else f" and D <= {args.max_deform:g}")
    if args.deform_offset:
        limit += f", the reference looked up at D + {args.deform_offset:g}"
    print(f"\n{len(inside)} of {len(ok)} runs with D > 5e-4{limit} inside "
          f"the support of {args.reference}")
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
    if args.deform_bands:
        edges = [0.0] + sorted(args.deform_bands) + [np.inf]
        print("\n| D | runs | median E_ours/E_ref | median |dev| | "
              "95th pct |dev| | area [um^2] |")
        print("|---|---|---|---|---|---|")
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = inside[(inside["deform"] > lo) & (inside["deform"] <= hi)]
            if not len(sel):
                continue
            d = np.abs(sel["ratio"] - 1)
            name = f"{lo:g}-{hi:g}" if np.isfinite(hi) else f"> {lo:g}"
            print(f"| {name} | {len(sel)} | {np.median(sel['ratio']):.4f} | "
                  f"{np.median(d):.4f} | {np.percentile(d, 95):.4f} | "
                  f"{sel['area_um'].min():.0f}-{sel['area_um'].max():.0f} |")
    if args.per_run:
        print("\n| r [um] | area [um^2] | E_ours / E_ref (D), stiff to soft |")
        print("|---|---|---|")
        for r, grp in inside.groupby("radius"):
            grp = grp.sort_values("emodulus", ascending=False)
            cells = ", ".join(f"{q:.3f} ({d:.4f})" for q, d in
                              zip(grp["ratio"], grp["deform"]))
            print(f"| {r:.2f} | {grp['area_um'].min():.0f}-"
                  f"{grp['area_um'].max():.0f} | {cells} |")


if __name__ == "__main__":
    main()

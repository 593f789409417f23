"""A sparse campaign's table with and without densification (docs/solver-campaigns.md)

The truth is HE-2D-FEM-22's own runs: its records are COMSOL runs on a
grid of radii (``validation/reference_runs.py`` recovers each record's
radius, 134 radii from 3.09 µm). A campaign of `nr` radii x `ne` moduli
is imitated by taking `nr` of those radii (equidistant in index, so in
r²) and the reference moduli nearest to `ne` equidistant in E^-1/2;
its table is those runs (raw) or those runs densified by
:func:`dclab_hyperlut.solver.tables.densify.densify`. Both are looked up like
dclab does (linear interpolation on the Delaunay triangulation of the
normalised (area, deformation) plane) at every tracked record with D >
5e-4 inside the table's hull, and |E / E_true - 1| is summarised by
band of D. HE-2D-FEM-22 stores D to 4 decimals, so below D = 0.002 the
truth's own rounding (5-10 % in D, 2.5-5 % in E) dominates.

Usage::

    python validation/table_densify.py
    python validation/table_densify.py --sampling 10x14 20x30 --factor 2 4 8
"""
from __future__ import annotations

import argparse

from dclab.features.emodulus import load_lut
import numpy as np

from dclab_hyperlut.solver.tables.densify import densify
from dclab_hyperlut.solver.tables.reference_runs import (GRIDS,
                                                         all_reference_runs,
                                                         lookup_error,
                                                         subsample)

BANDS = ((5e-4, 2e-3), (2e-3, 5e-3), (5e-3, 0.02), (0.02, 0.2))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default="HE-2D-FEM-22",
                    choices=sorted(GRIDS))
    ap.add_argument("--sampling", nargs="+",
                    default=["7x14", "10x14", "10x20", "14x20", "20x30"],
                    help="radii x moduli")
    ap.add_argument("--factor", nargs="+", type=int, default=[1, 2, 4, 8],
                    help="densification factors (1: the raw runs)")
    args = ap.parse_args()
    lut, _ = load_lut(args.reference)
    truth = all_reference_runs(lut, GRIDS[args.reference])
    print(f"{args.reference}: {len(truth)} tracked records, "
          f"{truth['radius'].nunique()} radii, "
          f"{truth['emodulus'].nunique()} moduli\n")
    head = " | ".join(f"D {lo:g}-{hi:g} median, p95" for lo, hi in BANDS)
    print(f"| runs | factor | records | looked up | median | p95 | {head} |")
    print("|---|---|---|---|---|---|" + "---|" * len(BANDS))
    for sampling in args.sampling:
        nr, ne = (int(v) for v in sampling.split("x"))
        runs = subsample(truth, nr, ne)
        for factor in args.factor:
            table = densify(runs, factor)
            dev, d = lookup_error(table, truth)
            cells = []
            for lo, hi in BANDS:
                m = (d > lo) & (d <= hi)
                cells.append(f"{np.median(dev[m]):.2%}, "
                             f"{np.percentile(dev[m], 95):.2%}")
            print(f"| {nr} x {ne} ({len(runs)}) | {factor} | {len(table)} | "
                  f"{len(dev)} | {np.median(dev):.2%} | "
                  f"{np.percentile(dev, 95):.2%} | " + " | ".join(cells)
                  + " |", flush=True)


if __name__ == "__main__":
    main()

"""``dclab-hyperlut build-table``: a look-up table from a run store"""
from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "build-table", help="build a look-up table from a run store",
        description="Clean the converged runs of a campaign (D <= 5e-4 "
                    "dropped, outliers by RANSAC polynomial regression), "
                    "print what was removed, add records interpolated "
                    "between the runs (--densify) and write the table "
                    "(default: lut_data/<identifier>.h5).")
    ap.add_argument("store", metavar="STORE", nargs="+",
                    help="run store (HDF5); with several, a radius and "
                         "modulus comes from the first store whose run "
                         "there converged (a rerun first, the store it "
                         "reran after it)")
    ap.add_argument("--identifier", metavar="ID",
                    help="table identifier (default HE-2D-NGS-26 for the "
                         "cylinder, HE-3D-NGS-26 for the square channel)")
    ap.add_argument("-o", "--output", metavar="FILE",
                    help="HDF5 table (default lut_data/<identifier>.h5)")
    ap.add_argument("--threshold", type=float, metavar="REL",
                    help="relative outlier threshold on E, whose curve "
                         "log E(log D) per radius RANSAC fits (default "
                         "0.025)")
    ap.add_argument("--min-runs", type=int, metavar="N",
                    help="fewest valid runs to build from (default 20)")
    ap.add_argument("--densify", type=int, metavar="N",
                    help="interpolated records on a grid N times finer "
                         "than the sampling in log r and log E (PCHIP "
                         "between the runs; default 4, 1: the runs alone)")
    ap.add_argument("--stored-before", metavar="UTC",
                    help="only the runs stored before this UTC time, e.g. "
                         "'2026-12-18 20:27' (the table again from the "
                         "runs it was built from); with several stores, "
                         "of the last")
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..solver.tables.build import build_table
    options = {"identifier": args.identifier, "output": args.output}
    if args.threshold is not None:
        options["threshold"] = args.threshold
    if args.min_runs is not None:
        options["min_runs"] = args.min_runs
    if args.densify is not None:
        options["densify"] = args.densify
    if args.stored_before is not None:
        options["stored_before"] = args.stored_before
    try:
        built = build_table(args.store, **options)
    except (ValueError, OSError) as exc:
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    counts = built.counts
    print(built.report.describe())
    print(f"table {built.table.identifier}: {len(built.table.records)} "
          f"records from {counts['valid']} valid runs ({counts['stored']} "
          f"stored, {counts['converged']} converged), written to "
          f"{built.path}")
    return 0

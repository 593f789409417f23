"""``dclab-hyperlut plot``: isoelasticity lines over measurements (PNG)"""
from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "plot", help="PNG of a table's isoelasticity lines",
        description="Draw the isoelasticity lines of a table in the "
                    "area-deformation plane, scaled to each measurement's "
                    "channel width, flow rate and viscosity, over its "
                    "events (area vs pixelation-corrected deformation).")
    ap.add_argument("paths", nargs="*", metavar="PATH",
                    help=".rtdc measurements (none: the table alone)")
    ap.add_argument("-o", "--output", default="isoelastics.png",
                    help="PNG file (default %(default)s)")
    ap.add_argument("--lut", metavar="ID_OR_PATH", help="look-up table")
    ap.add_argument("--levels", type=float, nargs="+", metavar="KPA",
                    help="Young's moduli of the lines [kPa]")
    ap.add_argument("--temperature", type=float, metavar="DEGC",
                    help="temperature [degC] (default: from each file)")
    ap.add_argument("--viscosity-model", default=None,
                    choices=["buyukurganci-2022", "herold-2017"])
    ap.add_argument("--zoom", choices=["data", "table"], default="data",
                    help="axes of a measurement's panel: its events "
                         "(default) or the table's extent")
    ap.add_argument("--y", choices=["deform", "inert_ratio"],
                    default="deform",
                    help="ordinate: the pixelation-corrected deformation "
                         "(default) or the inertia ratio (the lines mapped "
                         "with the table's own inertia ratio; the events' "
                         "inert_ratio_raw)")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import describe_error
    from ..plot import plot
    try:
        out = plot(args.paths, output=args.output, lut_data=args.lut,
                   levels=args.levels, temperature=args.temperature,
                   visc_model=args.viscosity_model, zoom=args.zoom,
                   y=args.y)
    except Exception as exc:
        if args.debug:
            raise
        print(f"ERROR: {describe_error(exc)}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0

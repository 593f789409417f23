"""``dclab-hyperlut luts``: list every table this package can use"""
from __future__ import annotations

import argparse
import json


def luts() -> list[dict]:
    """Summaries of every usable table (ours first, then dclab's)"""
    from ..catalog import available_tables
    return [t.info() for t in available_tables()]


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "luts", help="list the available look-up tables",
        description="List every look-up table dclab-hyperlut can use: "
                    "this package's (lut_data) and dclab's built-ins.")
    ap.add_argument("--json", action="store_true",
                    help="print a JSON list of objects")
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    infos = luts()
    if args.json:
        print(json.dumps(infos, indent=1))
        return 0
    for info in infos:
        area = info["area_um_range"]
        emod = info["emodulus_range_kpa"]
        print(f"{info['identifier']}  [{info['source']}]\n"
              f"  geometry {info['geometry']}, material {info['material']}, "
              f"fluid {info['fluid']}\n"
              f"  reference {info['channel_width_um']:g} um, "
              f"{info['flow_rate_ul_s']:g} uL/s, "
              f"{info['viscosity_mpa_s']:g} mPa s\n"
              + (f"  area {area[0]:.1f}-{area[1]:.1f} um^2, " if area else
                 "  ")
              + f"E {emod[0]:.3g}-{emod[1]:.3g} kPa, "
                f"{info['records']} records\n"
              f"  {info['path']}")
    return 0

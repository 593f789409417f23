"""A regenerated table through dclab against a reference's own records

Every record of the reference (default HE-2D-FEM-22, read from dclab) is
one COMSOL run: a cell's area, deformation and Young's modulus. Looked
up in the table under test by dclab's own ``get_emodulus`` (the table's
reference conditions, so Mietke scaling is the identity, no pixelation
correction), each record's E is compared with the table's; printed by
band of D: how many records lie inside the table's support, and the
median and 95th percentile of |E_table / E_ref - 1|. This is how the
table serves a measurement in the reference's scene, interpolation
included. The reference stores D to 4 decimals, so below D = 0.002 its
rounding alone is 2.5-5 % in E.

Usage::

    python validation/table_vs_reference.py lut_data/HE-2D-NGS-26.h5
    python validation/table_vs_reference.py a.h5 b.h5 --reference HE-2D-FEM-22
"""
from __future__ import annotations

import argparse
import warnings

from dclab.features.emodulus import get_emodulus, load_lut
import numpy as np

from dclab_hyperlut.table import LookupTable

BANDS = ((5e-4, 0.002), (0.002, 0.005), (0.005, 0.2), (5e-4, 0.2))


def lookup(table: LookupTable, area: np.ndarray, deform: np.ndarray
           ) -> np.ndarray:
    """E [kPa] of (area [µm²], D) in `table`, by dclab (NaN outside)"""
    lut = np.column_stack([table.records["area_um"], table.records["deform"],
                           table.records["emodulus"]])
    meta = {"channel_width": table.channel_width,
            "flow_rate": table.flow_rate,
            "fluid_viscosity": table.reference_viscosity,
            "column features": ["area_um", "deform", "emodulus"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return get_emodulus(area_um=area, deform=deform,
                            medium=table.reference_viscosity,
                            channel_width=table.channel_width,
                            flow_rate=table.flow_rate, px_um=0,
                            temperature=None, visc_model=None,
                            lut_data=(lut, meta))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tables", nargs="+", help="table files (HDF5)")
    ap.add_argument("--reference", default="HE-2D-FEM-22")
    args = ap.parse_args()
    ref, _ = load_lut(args.reference)
    print(f"| table | records | D band | {args.reference} records inside | "
          "median | p95 |")
    print("|---|---|---|---|---|---|")
    for path in args.tables:
        table = LookupTable.from_hdf5(path)
        est = lookup(table, ref[:, 0], ref[:, 1])
        for lo, hi in BANDS:
            sel = (ref[:, 1] > lo) & (ref[:, 1] <= hi)
            ok = sel & np.isfinite(est)
            dev = np.abs(est[ok] / ref[ok, 2] - 1)
            print(f"| {path} | {len(table.records)} | {lo:g}-{hi:g} | "
                  f"{ok.sum()} of {sel.sum()} ({ok.sum() / sel.sum():.1%}) "
                  f"| {np.median(dev):.2%} | {np.percentile(dev, 95):.2%} |",
                  flush=True)


if __name__ == "__main__":
    main()

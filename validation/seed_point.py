"""The seed paper's D = 0.071 against HE-2D-FEM-22 along E = 1 kPa

The issue checks the seed cell (r = 7.82 um, E = 1 kPa, default scene)
against D = 0.071. This prints, for E = 1 kPa, the D that dclab's own
lookup in HE-2D-FEM-22 gives at several areas (the D whose E is 1 kPa,
found on a fine D grid), the area at which the table's D is 0.071, and
the reference's own COMSOL run of the 7.82 um cell (its area and D,
``validation/reference_runs.py``). With ``--solve PRESET`` it also runs
this solver's continuation 1.1 -> 1 kPa for the cell (coarse: about 2
minutes).

Usage::

    python validation/seed_point.py [--solve coarse]
"""
from __future__ import annotations

import argparse

from dclab.features.emodulus import get_emodulus, load_lut
import numpy as np

from dclab_hyperlut.solver.tables.reference_runs import GRIDS, reference_run

SEED_RADIUS = 7.82  # [um]
SEED_EMODULUS = 1.0  # [kPa]
SEED_DEFORM = 0.071  # the seed paper's value


def table_deform(area: float, emodulus: float = SEED_EMODULUS) -> float:
    """D at which HE-2D-FEM-22 (dclab's lookup) gives `emodulus` [kPa]
    at `area` [um^2], to 1e-5"""
    deform = np.arange(0.04, 0.1, 1e-5)
    emod = get_emodulus(area_um=np.full_like(deform, area), deform=deform,
                        medium=6.0, channel_width=20.0, flow_rate=0.04,
                        px_um=0, temperature=None, visc_model=None,
                        lut_data="HE-2D-FEM-22")
    return float(deform[np.nanargmin(abs(emod - emodulus))])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--areas", type=float, nargs="+",
                    default=[195, 199.65, 202, 204, 205, 208])
    ap.add_argument("--solve", choices=["coarse", "medium", "fine"])
    args = ap.parse_args()
    print("| area [um^2] | D of HE-2D-FEM-22 at E = 1 kPa |")
    print("|---|---|")
    for area in args.areas:
        print(f"| {area:g} | {table_deform(area):.5f} |")
    lo, hi = 195.0, 215.0
    for _ in range(30):  # bisection for the area of D = 0.071
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if table_deform(mid) < SEED_DEFORM else (lo, mid)
    print(f"\nD = {SEED_DEFORM} at E = 1 kPa: area {lo:.2f} um^2")
    lut, _ = load_lut("HE-2D-FEM-22")
    ref = reference_run(lut, SEED_RADIUS, SEED_EMODULUS,
                        GRIDS["HE-2D-FEM-22"])
    print(f"the reference's own run of r = {SEED_RADIUS} um at 1 kPa: "
          f"area {ref[0]:.2f} um^2, D {ref[1]:.5f} "
          f"({ref[1] / SEED_DEFORM - 1:+.1%} against {SEED_DEFORM})")
    if args.solve:
        from dclab_hyperlut.solver import Scene, continuation
        res = list(continuation(Scene(radius=SEED_RADIUS,
                                      resolution=args.solve),
                                [1.1, SEED_EMODULUS]))[-1]
        if not res.converged:
            print(f"this solver ({args.solve}): not converged, {res.reason}")
            return
        print(f"this solver ({args.solve}): area {res.area_um:.2f} um^2, "
              f"D {res.deform:.5f} ({res.deform / ref[1] - 1:+.1%} against "
              f"the reference's run, {res.deform / SEED_DEFORM - 1:+.1%} "
              f"against {SEED_DEFORM})")


if __name__ == "__main__":
    main()

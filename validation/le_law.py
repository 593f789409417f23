"""Which finite-strain law LE-2D-FEM-19 follows (docs/validation-linear-elastic.md)

Runs cells in LE-2D-FEM-19's scene (W = 20 um, Q = 0.04 uL/s, Newtonian
15 mPa s) with one of the solver's elastic laws and prints dclab's E of
LE-2D-FEM-19 at each run's (area, D), no pixelation correction, and
E / E_ref.

Usage::

    python validation/le_law.py linear-elastic 9.2:12:8 3.4:1.9896:1.5902
    python validation/le_law.py saint-venant-kirchhoff 9.2:12:8

A scene is RADIUS:E1:E2:... [um:kPa], one continuation through the
moduli.
"""
from __future__ import annotations

import argparse
import time
import warnings

from dclab.features.emodulus import get_emodulus

from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver.core.continuation import continuation
from dclab_hyperlut.solver.core.solid_law import SOLID_LAWS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("law", choices=SOLID_LAWS)
    ap.add_argument("scenes", nargs="+", help="RADIUS:E1:E2:...")
    ap.add_argument("--resolution", default="coarse")
    args = ap.parse_args()
    fluid = Fluid(model="newtonian", viscosity=15.0, m=None, n=None)
    print("| law | r [um] | E [kPa] | D | area [um^2] | E_ref LE-2D-FEM-19 "
          "| E / E_ref | s |")
    print("|---|---|---|---|---|---|---|---|")
    for spec in args.scenes:
        radius, *moduli = map(float, spec.split(":"))
        scene = Scene(radius=radius, emodulus=moduli[0], fluid=fluid,
                      material=args.law, resolution=args.resolution)
        t0 = time.perf_counter()
        for res in continuation(scene, moduli):
            emod = res.scene["emodulus"]
            if not res.converged:
                print(f"| {args.law} | {radius:g} | {emod:g} | not "
                      f"converged: {res.reason} | | | | |")
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # NaN outside the table
                ref = float(get_emodulus(
                    deform=res.deform, area_um=res.area_um, medium=15.0,
                    channel_width=20.0, flow_rate=0.04, px_um=0,
                    temperature=None, visc_model=None,
                    lut_data="LE-2D-FEM-19"))
            print(f"| {args.law} | {radius:g} | {emod:g} | "
                  f"{res.deform:.4f} | {res.area_um:.2f} | {ref:.4f} | "
                  f"{emod / ref:.4f} | {time.perf_counter() - t0:.0f} |",
                  flush=True)
            t0 = time.perf_counter()


if __name__ == "__main__":
    main()

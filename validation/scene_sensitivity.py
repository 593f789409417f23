"""D of one scene under the fluid's regularisation and inertia (docs/validation-cylinder.md)

Runs the same cell with the power law's low-shear regularisation
gamma_min of 1-1000 1/s and with the fluid's inertia on, and prints D,
area and cell speed of each against the default scene.

Usage::

    python validation/scene_sensitivity.py --radius 6.094 --emodulus 2.112
"""
from __future__ import annotations

import argparse
import dataclasses
import time

from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.core.continuation import continuation


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radius", type=float, default=6.094)
    ap.add_argument("--emodulus", type=float, default=2.112)
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--shear-rate-min", type=float, nargs="+",
                    default=[1.0, 100.0, 1000.0])
    args = ap.parse_args()
    base = Scene(radius=args.radius, emodulus=args.emodulus,
                 resolution=args.resolution)
    variants = [("default", base)]
    for g in args.shear_rate_min:
        fluid = dataclasses.replace(base.fluid, shear_rate_min=g)
        variants.append((f"gamma_min = {g:g} 1/s", base.with_(fluid=fluid)))
    variants.append(("inertia", base.with_(inertia=True)))
    print("| variant | D | against the default | area [um^2] | speed [m/s] "
          "| s |")
    print("|---|---|---|---|---|---|")
    ref = None
    for name, scene in variants:
        t0 = time.perf_counter()
        res = list(continuation(scene, [scene.emodulus]))[-1]
        if not res.converged:
            print(f"| {name} | not converged: {res.reason} | | | | |")
            continue
        ref = ref or res.deform
        print(f"| {name} | {res.deform:.6f} | {res.deform / ref - 1:+.2%} | "
              f"{res.area_um:.3f} | {res.cell_speed:.5f} | "
              f"{time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main()

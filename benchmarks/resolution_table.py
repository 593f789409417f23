"""Speed against accuracy of the mesh presets (docs/solver-cost.md)

For each scene: degrees of freedom, seconds per point (the whole
continuation from the rigid start, one thread), D at each preset, the
error in D and the equivalent error in E against the finest preset
(through the local slope d ln D / d ln E of the finest preset, from a
second point at 1.1 E), and the observed convergence order of D between
the presets (h halves from preset to preset).

Usage::

    python benchmarks/resolution_table.py --scene 5:5 7.82:2 3.5:1
    python benchmarks/resolution_table.py --geometry square --scene 7.82:3

The observed order needs presets that halve h: the cylinder's. The
square channel's cell sizes are r/3, r/5, r/8 (no order printed).
"""
from __future__ import annotations

import argparse
import math

from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.core.continuation import continuation

PRESETS = ("coarse", "medium", "fine")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", nargs="+", default=["5:5", "7.82:2"],
                    help="RADIUS:EMODULUS [um:kPa] of the seed scene")
    ap.add_argument("--presets", nargs="+", default=list(PRESETS))
    ap.add_argument("--geometry", choices=("cylinder", "square"),
                    default="cylinder")
    args = ap.parse_args()
    print("| r [um] | E [kPa] | preset | DOFs | s per point | D | "
          "error D | error E | order |")
    print("|---|---|---|---|---|---|---|---|---|")
    for spec in args.scene:
        radius, emod = map(float, spec.split(":"))
        rows = []
        for preset in args.presets:
            scene = Scene(geometry=args.geometry, radius=radius,
                          emodulus=emod, resolution=preset)
            res = list(continuation(scene, [1.1 * emod, emod]))
            stiff, soft = res
            seconds = stiff.seconds + soft.seconds
            rows.append((preset, soft, stiff, seconds))
        ref = rows[-1]
        ok = ref[1].converged and ref[2].converged
        slope = (math.log(ref[2].deform / ref[1].deform) / math.log(1.1)
                 if ok else float("nan"))
        for preset, soft, stiff, seconds in rows:
            if not soft.converged or not ok:
                print(f"| {radius:g} | {emod:g} | {preset} | {soft.ndof} | "
                      f"{seconds:.0f} | not converged: {soft.reason[:60]} "
                      "| | | |")
                continue
            err_d = soft.deform / ref[1].deform - 1
            # D ~ E^slope: relative error in E for the same D
            err_e = -err_d / slope
            print(f"| {radius:g} | {emod:g} | {preset} | {soft.ndof} | "
                  f"{seconds:.0f} | {soft.deform:.5f} | {err_d:+.2e} | "
                  f"{err_e:+.2e} | |", flush=True)
        # order from the three presets (Richardson, h halving)
        if (args.geometry == "cylinder" and len(rows) == 3
                and all(r[1].converged for r in rows)):
            d = [r[1].deform for r in rows]
            if abs(d[1] - d[2]) > 0:
                p = math.log(abs(d[0] - d[1]) / abs(d[1] - d[2])) / math.log(2)
                print(f"| {radius:g} | {emod:g} | observed order | | | | "
                      f"| | {p:.2f} |", flush=True)


if __name__ == "__main__":
    main()

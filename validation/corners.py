"""The corners of HE-2D-FEM-22's range, solved directly (docs/validation-cylinder.md;
``--geometry square``: HE-3D-FEM-22's, docs/validation-square.md)

The smallest and largest cell of the table's sampling (r = 3.09 and
9.61 um), each at its stiffest and softest modulus of the reference's
support (23.75 kPa; 0.377 kPa for the small cell and, for the large
one, the reference's softest modulus above 290 um^2, 0.949 kPa, reached
here through the 40-modulus sampling's 1.129, 1.035, 0.992 and 0.951
kPa). Each corner: converged, volume against the sphere's, D, area,
seconds, and HE-2D-FEM-22's E at the run's (area, D) through dclab's
exact lookup (NaN outside its hull). The slow tests run all four (``tests/test_solver_axisym.py -k
"corner"``).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/corners.py --resolution coarse
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from dclab_hyperlut import get_emodulus
from dclab_hyperlut.solver import Scene, continuation

#: Per geometry, its reference table and (radius [um], moduli of the
#: continuation [kPa]; the last is the corner). The square channel's:
#: HE-3D-FEM-22's smallest radius (about 3.09 um: its smallest record,
#: 29.16 um^2 at D 0.0401, 0.469 kPa), the campaign's largest radius
#: (9.46 um) and modulus (30 kPa); HE-3D-FEM-22's softest modulus above
#: 275 um^2 is 4.139 kPa
CORNERS = {
    "cylinder": ("HE-2D-FEM-22", {
        "smallest stiffest": (3.09, [23.75]),
        "largest stiffest": (9.61, [23.75]),
        "smallest softest": (3.09, [0.377]),
        "largest softest": (9.61, [1.129, 1.035, 0.992, 0.951]),
    }),
    "square": ("HE-3D-FEM-22", {
        "smallest stiffest": (3.09, [30.0]),
        "largest stiffest": (9.46, [30.0]),
        "smallest softest": (3.09, [0.469]),
        "largest softest": (9.46, [4.139]),
    }),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="coarse",
                    choices=["coarse", "medium", "fine"])
    ap.add_argument("--geometry", choices=list(CORNERS), default="cylinder")
    ap.add_argument("--only", nargs="+",
                    choices=list(CORNERS["cylinder"][1]),
                    default=list(CORNERS["cylinder"][1]))
    args = ap.parse_args()
    reference, corners = CORNERS[args.geometry]
    print("| corner | r [um] | E [kPa] | converged | D | area [um^2] | "
          f"volume / sphere - 1 | E_ref {reference} [kPa] | E / E_ref | s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.only:
        radius, moduli = corners[name]
        t0 = time.perf_counter()
        res = list(continuation(Scene(geometry=args.geometry, radius=radius,
                                      resolution=args.resolution), moduli))
        last = [r for r in res if r.scene["emodulus"] == moduli[-1]][0]
        seconds = time.perf_counter() - t0
        if not last.converged:
            print(f"| {name} | {radius} | {moduli[-1]} | no: {last.reason} "
                  f"| | | | | | {seconds:.0f} |", flush=True)
            continue
        sphere = 4 / 3 * math.pi * radius**3
        e_ref = float(get_emodulus(
            deform=last.deform, area_um=last.area_um, medium=6.0,
            channel_width=20, flow_rate=0.04, px_um=0, temperature=None,
            visc_model=None, lut_data=reference, method="exact"))
        ratio = moduli[-1] / e_ref if np.isfinite(e_ref) else float("nan")
        print(f"| {name} | {radius} | {moduli[-1]} | yes | "
              f"{last.deform:.5f} | {last.area_um:.2f} | "
              f"{last.volume / sphere - 1:+.1e} | {e_ref:.4f} | "
              f"{ratio:.4f} | {seconds:.0f} |", flush=True)


if __name__ == "__main__":
    main()

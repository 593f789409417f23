"""Each record quantity looked up in a scaled table against direct
simulations in another scene (docs/lookup.md)

Simulates cells in the cylinder at 30 um and 0.16 uL/s in two MC-PBS
media at 24 degC (power laws of Büyükurgancı 2022: flow indices other
than the table's), and compares every quantity with
``get_quantity`` of HE-2D-NGS-26 (the seed paper's power law, 20 um,
0.04 uL/s) at the run's area and deformation: the error of Mietke's
scaling between flow indices, plus the table's own.

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/quantity_scaling.py \\
        [--resolution coarse] [--radii 8 10 12] [--jobs 2]
"""
from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import warnings

import numpy as np

MEDIA = ("0.49% MC-PBS", "0.83% MC-PBS")
WIDTH, FLOW, TEMPERATURE = 30.0, 0.16, 24.0
#: The modulus of each cell, mapped to the table's scene [kPa]
TABLE_MODULUS = 2.0
#: Quantities compared by their difference (percentage points), not
#: their ratio: they lie near zero
ABSOLUTE = ("strain_along", "strain_across")
#: The store's names of the records' stresses
STORE = {"peak_pressure": "peak_surface_pressure",
         "peak_shear": "peak_surface_shear"}


def _run(args):
    medium, radius, resolution = args
    import dclab_hyperlut as dh
    from dclab_hyperlut.solver import Fluid, Scene, simulate
    from dclab_hyperlut.viscosity import PowerLaw
    law = PowerLaw.from_medium(medium, TEMPERATURE)
    table = dh.load_table("HE-2D-NGS-26")
    from dclab_hyperlut import scale
    factor = scale.emodulus_factor(
        table.channel_width, WIDTH, table.flow_rate, FLOW,
        table.reference_viscosity, law.apparent_viscosity(WIDTH, FLOW))
    scene = Scene(geometry="cylinder", channel_width=WIDTH, flow_rate=FLOW,
                  fluid=Fluid("power-law", m=law.m, n=law.n),
                  radius=radius, emodulus=TABLE_MODULUS * factor,
                  resolution=resolution)
    return medium, radius, scene.emodulus, simulate(scene)


def main() -> None:
    import dclab_hyperlut as dh
    from dclab_hyperlut.quantities import QUANTITIES
    from dclab_hyperlut.viscosity import PowerLaw
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--radii", type=float, nargs="+", default=[8, 10, 12])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    todo = [(m, r, args.resolution) for m in MEDIA for r in args.radii]
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_run, todo))
    names = [q for q in QUANTITIES if q not in ("area_um", "deform")]
    errors = {q: [] for q in names}
    print("| medium | n | r [um] | E [kPa] | D | "
          + " | ".join(names) + " |")
    print("|---" * (5 + len(names)) + "|")
    for medium, radius, emod, res in results:
        law = PowerLaw.from_medium(medium, TEMPERATURE)
        if not res.converged:
            print(f"| {medium} | {law.n:.3f} | {radius:g} | {emod:.3f} | "
                  f"not converged: {res.reason} |")
            continue
        row = []
        for q in names:
            direct = {"emodulus": emod, "radius": radius}.get(q)
            if direct is None:
                direct = getattr(res, STORE.get(q, q))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                looked = float(dh.get_quantity(
                    q, res.deform, res.area_um, channel_width=WIDTH,
                    flow_rate=FLOW, px_um=0, medium=medium,
                    temperature=TEMPERATURE, visc_model="buyukurganci-2022",
                    lut_data="HE-2D-NGS-26"))
            # the strains lie near 0: their difference, in points
            err = looked - direct if q in ABSOLUTE else looked / direct - 1
            errors[q].append(err)
            row.append(f"{err * 100:+.2f}" + (" pt" if q in ABSOLUTE
                                              else " %"))
        print(f"| {medium} | {law.n:.3f} | {radius:g} | {emod:.3f} | "
              f"{res.deform:.4f} | " + " | ".join(row) + " |")
    print()
    print("| quantity | law | median abs error | largest |")
    print("|---|---|---|---|")
    for q in names:
        e = np.abs(errors[q])
        if e.size:
            unit = "pt" if q in ABSOLUTE else "%"
            print(f"| {q} | {QUANTITIES[q].law} | {np.median(e) * 100:.2f} "
                  f"{unit} | {e.max() * 100:.2f} {unit} |")


if __name__ == "__main__":
    main()

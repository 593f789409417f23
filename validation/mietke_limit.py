"""Small-deformation limit against Mietke's analytical model (C(lambda))

Linear elastic cell, Newtonian fluid (15 mPa s), cylinder of radius
1.094 W/2 (W = 20 um), Q = 0.04 uL/s. In the small-deformation limit
``D = C(lambda) (eta Q / (E W^3))^2`` (physics note 1.4). For every radius
and mesh variant, one continuation from the rigid cell through the
Young's moduli (stiffest first) gives C = D (E W^3 / (eta Q))^2 at each
modulus; C must not depend on E if D ~ E^-2 (a second-order term of
relative size ~sqrt(D) ~ 1/E would show as a trend). "E = inf" is the
extrapolation C0 of the fit C = C0 + C1 / E through the two stiffest
moduli. ``--fem-table`` compares the FEM points of LE-2D-FEM-19 at small
D with the same C instead.

Mietke's C is taken from dclab's own copy of the analytical table
(the 23 analytical isoelastics inside LE-2D-FEM-19, i.e. the file
LUT_analytical_linear-elastic_2Daxis.txt of dclab's LUT recipes: radius
lambda 1.094 W/2 with lambda = sqrt(linspace(0.01, 0.534, 100))[15:-1]),
at its stiffest isoelastic (28.43 kPa), interpolated in log C over log r.

A second table gives the projected area's change A / (pi r^2) - 1 of the
first variant and Mietke's (scaled from his softest isoelastic at the
same D): both are proportional to D, i.e. second order (the first-order
change vanishes in both); the second-order coefficient needs the
second-order displacement, which linear theory does not give, so the
two need not agree.

A variant is ``RESOLUTION[,length=L][,far=H][,radii=R1/R2]``: the mesh
preset, optionally the channel half length L in channel radii (preset:
``solver.mesh.PRESETS[res]["length"]``), the far-field element size H
[um], and the radii it is run for (default: all). The mesh is the
preset's ``MeshSpec`` with these fields replaced, passed as ``spec=`` to
``AxisymmetricFSI`` (through :func:`with_spec`).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/mietke_limit.py \\
        --radii 3.27 4.84 6.61 --emoduli 320 80 20 5 \\
        --variant coarse --variant coarse,length=16 --variant medium \\
        --variant fine,radii=4.84 --json /tmp/mietke.json
    python validation/mietke_limit.py --from-json /tmp/mietke.json
    python validation/mietke_limit.py --fem-table

Each run is single threaded (one NGSolve thread; set
OPENBLAS_NUM_THREADS=1 before starting Python).
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import pathlib
import time

for _key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_key, "1")

import numpy as np  # noqa: E402

#: Scene of Mietke's analytical table (dclab metadata)
W_UM = 20.0
Q_ULS = 0.04
ETA_MPAS = 15.0


def stress_scale(emodulus_kpa: float) -> float:
    """eta Q / (E W^3) [-]"""
    return (ETA_MPAS * 1e-3) * (Q_ULS * 1e-9) / (
        emodulus_kpa * 1e3 * (W_UM * 1e-6) ** 3)


def mietke_table():
    """Radii [um], E levels [kPa] and C(r, E) of Mietke's analytical table

    The analytical rows of dclab's LE-2D-FEM-19 (23 isoelastics of 84
    points, in the order of increasing area = increasing lambda)
    """
    import dclab
    path = (pathlib.Path(dclab.__file__).parent / "features" / "emodulus"
            / "lut_LE-2D-FEM-19.txt")
    lut = np.loadtxt(path)
    levels = np.linspace(7.97 ** -0.5, 28.43 ** -0.5, 23) ** -2
    lam = np.linspace(0.01, 0.534, 100) ** 0.5
    lam = lam[15:-1]
    radii = lam * 1.094 * W_UM / 2
    cs = []
    areas = []
    for emod in levels:
        rows = lut[np.abs(lut[:, 2] - emod) < 2e-5 * emod]
        if len(rows) != radii.size:
            raise ValueError(f"Analytical isoelastic {emod:.5g} kPa has "
                             f"{len(rows)} points, expected {radii.size}")
        rows = rows[np.argsort(rows[:, 0])]
        cs.append(rows[:, 1] / stress_scale(emod) ** 2)
        areas.append(rows[:, 0])
    return radii, levels, np.array(cs), np.array(areas)


def mietke_c(radius: float) -> float:
    """Mietke's C at `radius` [um] (stiffest isoelastic, 28.43 kPa)"""
    radii, _, cs, _ = mietke_table()
    return float(np.exp(np.interp(np.log(radius), np.log(radii),
                                  np.log(cs[-1]))))


def print_fem_table() -> None:
    """LE-2D-FEM-19's FEM points at small D against Mietke's C

    The rows of dclab's LE-2D-FEM-19 that are not on the 23 analytical
    isoelastics, C_FEM = D (E W^3 / (eta Q))^2 against Mietke's C at
    r = sqrt(A / pi) (the deformed area: lowers Mietke's C by 0.1-0.5 %
    at these D)
    """
    import dclab
    path = (pathlib.Path(dclab.__file__).parent / "features" / "emodulus"
            / "lut_LE-2D-FEM-19.txt")
    lut = np.loadtxt(path)
    radii, levels, cs, _ = mietke_table()
    analytical = np.zeros(len(lut), bool)
    for emod in levels:
        analytical |= np.abs(lut[:, 2] - emod) < 2e-5 * emod
    fem = lut[~analytical]
    r_eq = np.sqrt(fem[:, 0] / np.pi)
    inside = (r_eq >= radii[0]) & (r_eq <= radii[-1])
    ratio = fem[:, 1] / stress_scale(fem[:, 2]) ** 2 / np.exp(np.interp(
        np.log(r_eq), np.log(radii), np.log(cs[-1])))
    print(f"\nLE-2D-FEM-19: {analytical.sum()} analytical rows, {len(fem)} "
          "FEM rows\n")
    print("| D | FEM points | r [um] | median C_FEM / C_Mietke | range |")
    print("|---|---|---|---|---|")
    for lo, hi in [(0, 0.005), (0.005, 0.01), (0.01, 0.02), (0.02, 0.05)]:
        sel = inside & (fem[:, 1] > lo) & (fem[:, 1] <= hi)
        if sel.any():
            print(f"| {lo:g}-{hi:g} | {sel.sum()} | "
                  f"{r_eq[sel].min():.2f}-{r_eq[sel].max():.2f} | "
                  f"{np.median(ratio[sel]):.4f} | {ratio[sel].min():.4f}-"
                  f"{ratio[sel].max():.4f} |")


def parse_variant(text: str) -> dict:
    """``RES[,length=L][,far=H][,radii=R1/R2]`` -> dict"""
    res, *opts = text.split(",")
    out = {"label": text, "resolution": res, "length": None, "far": None,
           "radii": None}
    for opt in opts:
        key, value = opt.split("=")
        if key == "radii":
            out["radii"] = [float(v) for v in value.split("/")]
        elif key in ("length", "far"):
            out[key] = float(value)
        else:
            raise ValueError(f"Unknown variant option {key!r} in {text!r}")
    return out


@contextlib.contextmanager
def with_spec(length: float | None = None, far: float | None = None):
    """AxisymmetricFSI built with the preset's MeshSpec, some fields
    replaced: half length `length` channel radii, far-field size `far`"""
    from dclab_hyperlut.solver.cylinder import model as axisym
    from dclab_hyperlut.solver.cylinder.mesh import MeshSpec
    original = axisym.AxisymmetricFSI

    class WithSpec(original):
        def __init__(self, scene, spec=None, **kwargs):
            if spec is None:
                spec = MeshSpec.from_preset(scene.channel_radius,
                                            scene.radius, scene.resolution)
                changes = {}
                if length is not None:
                    changes["half_length"] = length * scene.channel_radius
                if far is not None:
                    changes["h_far"] = far
                    changes["h_wall"] = min(spec.h_wall, far)
                spec = dataclasses.replace(spec, **changes)
            super().__init__(scene, spec=spec, **kwargs)

    axisym.AxisymmetricFSI = WithSpec
    try:
        yield
    finally:
        axisym.AxisymmetricFSI = original


def run_variant(variant: dict, radius: float, emoduli) -> list[dict]:
    """One continuation through `emoduli` for one radius and variant"""
    from dclab_hyperlut.solver import Scene
    from dclab_hyperlut.solver.core.continuation import continuation
    from dclab_hyperlut.solver.core.scene import Fluid
    fluid = Fluid(model="newtonian", viscosity=ETA_MPAS, m=None, n=None)
    scene = Scene(material="linear-elastic", fluid=fluid,
                  channel_width=W_UM, flow_rate=Q_ULS, radius=radius,
                  emodulus=max(emoduli), resolution=variant["resolution"])
    rows = []
    t0 = time.perf_counter()
    with with_spec(variant["length"], variant["far"]):
        for res in continuation(scene, emoduli, num_threads=1):
            emod = res.scene["emodulus"]
            row = {"variant": variant["label"], "radius": radius,
                   "emodulus": emod, "converged": res.converged,
                   "ndof": res.ndof, "seconds": res.seconds,
                   "reason": res.reason}
            if res.converged:
                row.update(deform=res.deform, area_um=res.area_um,
                           volume=res.volume, cell_speed=res.cell_speed,
                           C=res.deform / stress_scale(emod) ** 2)
            rows.append(row)
            print(f"# {variant['label']} r={radius} E={emod:g}: "
                  f"D={row.get('deform', float('nan')):.4e} "
                  f"C={row.get('C', float('nan')):.4f} ndof={res.ndof} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)
    return rows


def extrapolate(rows: list[dict]) -> float:
    """C0 of C = C0 + C1 / E through the two stiffest converged moduli"""
    good = sorted((r for r in rows if r["converged"]),
                  key=lambda r: -r["emodulus"])[:2]
    if len(good) < 2:
        return float("nan")
    (e1, c1), (e2, c2) = [(r["emodulus"], r["C"]) for r in good]
    # C = C0 + C1 s with s = 1/E
    s1, s2 = 1 / e1, 1 / e2
    return c1 - (c2 - c1) / (s2 - s1) * s1


def print_table(rows: list[dict], variants: list[str]) -> None:
    radii = sorted({r["radius"] for r in rows})
    emoduli = sorted({r["emodulus"] for r in rows}, reverse=True)
    cols = " | ".join(f"C {v} | diff" for v in variants)
    print(f"| r [um] | E [kPa] | D ({variants[0]}) | C Mietke | {cols} |")
    print("|---|---|---|---|" + "---|---|" * len(variants))
    for radius in radii:
        cm = mietke_c(radius)
        for emod in emoduli + [float("inf")]:
            cells = []
            dval = "-"
            for v in variants:
                sel = [r for r in rows
                       if r["variant"] == v and r["radius"] == radius]
                if np.isinf(emod):
                    c = extrapolate(sel) if sel else float("nan")
                else:
                    hit = [r for r in sel if r["emodulus"] == emod
                           and r["converged"]]
                    c = hit[0]["C"] if hit else float("nan")
                    if hit and v == variants[0]:
                        dval = f"{hit[0]['deform']:.3e}"
                if np.isfinite(c):
                    cells.append(f"{c:.3f} | {100 * (c / cm - 1):+.2f} %")
                else:
                    cells.append("- | -")
            elabel = "inf (fit)" if np.isinf(emod) else f"{emod:g}"
            print(f"| {radius:.2f} | {elabel} | {dval} | {cm:.3f} | "
                  + " | ".join(cells) + " |")


def print_area(rows: list[dict], variant: str) -> None:
    """Projected area against pi r^2, ours and Mietke's (at equal D)"""
    radii_m, levels, cs, areas = mietke_table()
    print(f"\n| r [um] | E [kPa] | D | (A / pi r^2 - 1) ours ({variant}) "
          "| Mietke at the same D |")
    print("|---|---|---|---|---|")
    for r in rows:
        if r["variant"] != variant or not r["converged"]:
            continue
        # Mietke's area deficit is quadratic in 1/E (checked: ratio 13
        # between 7.97 and 28.43 kPa); scale it from the softest level
        dm = np.interp(r["radius"], radii_m, cs[0]) * stress_scale(
            levels[0]) ** 2
        am = np.interp(r["radius"], radii_m, areas[0]
                       / (np.pi * radii_m ** 2) - 1)
        print(f"| {r['radius']:.2f} | {r['emodulus']:g} | "
              f"{r['deform']:.3e} | "
              f"{r['area_um'] / (np.pi * r['radius'] ** 2) - 1:+.3e} | "
              f"{am * r['deform'] / dm:+.3e} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radii", type=float, nargs="+",
                    default=[3.27, 4.84, 6.61])
    ap.add_argument("--emoduli", type=float, nargs="+",
                    default=[320.0, 80.0, 20.0, 5.0])
    ap.add_argument("--variant", action="append", default=None,
                    help="RES[,length=L][,far=H][,radii=R1/R2] "
                         "(repeatable; default: coarse)")
    ap.add_argument("--json", help="write the raw results here (appended "
                                   "to, so that runs can be split)")
    ap.add_argument("--from-json", nargs="+",
                    help="print the tables of stored results, no runs")
    ap.add_argument("--fem-table", action="store_true",
                    help="only print LE-2D-FEM-19's FEM points at small D "
                         "against Mietke's C, no runs")
    args = ap.parse_args()
    if args.fem_table:
        print_fem_table()
        return
    if args.from_json:
        rows = []
        for path in args.from_json:
            rows += json.loads(pathlib.Path(path).read_text())
        variants = list(dict.fromkeys(r["variant"] for r in rows))
    else:
        variants = [parse_variant(v) for v in (args.variant or ["coarse"])]
        rows = []
        old = []
        if args.json and pathlib.Path(args.json).exists():
            old = json.loads(pathlib.Path(args.json).read_text())
        for v in variants:
            for radius in v["radii"] or args.radii:
                rows += run_variant(v, radius, args.emoduli)
                if args.json:
                    pathlib.Path(args.json).write_text(
                        json.dumps(old + rows, indent=1))
        rows = old + rows
        variants = list(dict.fromkeys(r["variant"] for r in rows))
    print()
    print_table(rows, variants)
    print_area(rows, variants[0])


if __name__ == "__main__":
    main()

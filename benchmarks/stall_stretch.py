"""Smallest principal stretch of the cell along a continuation (cylinder)

Tests the hypothesis that the continuation of large soft cells stalls at
a surface instability of the neo-Hookean cell (Biot 1963: an
incompressible neo-Hookean half space under plane-strain compression
becomes unstable at the stretch 0.544; creases form earlier, at about
0.65). At every sampled modulus it records the smallest and largest
principal stretch in the meridian plane of the deformation from the
stress-free sphere, the hoop stretch there, and where that point lies.

Usage::

    OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python benchmarks/stall_stretch.py \
        RADIUS OUT.jsonl [--resolution coarse] [--emin 0.8] [--count 25]

One JSON line per modulus (converged or not) is appended to OUT.jsonl.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from dclab_hyperlut.solver import Scene, run


def principal_stretches(model) -> dict:
    """Extreme principal stretches of the cell (meridian plane), at the
    quadrature points of the cell's elements"""
    ng = model.ng
    R = ng.y
    d = model.gf.components[2]
    F = ng.Id(2) + ng.Grad(d)
    Ftt = 1 + d[1] / R
    F0, F0tt = model.reference_gradient()
    Ft = F * F0
    C = Ft.trans * Ft
    half = 0.5 * (C[0, 0] + C[1, 1])
    det = C[0, 0] * C[1, 1] - C[0, 1] * C[1, 0]
    root = ng.sqrt(ng.IfPos(half * half - det, half * half - det, 0))
    mats = model.mesh.GetMaterials()
    mask = ng.CF([1.0 if m == "cell" else 0.0 for m in mats])
    cf = ng.CF((ng.sqrt(half - root), ng.sqrt(half + root), Ftt * F0tt,
                ng.x + d[0], ng.y + d[1], mask))
    pts = model.mesh.MapToAllElements(ng.IntegrationRule(ng.TRIG, 4), ng.VOL)
    vals = np.asarray(cf(pts)).reshape(-1, 6)
    vals = vals[vals[:, 5] > 0.5]
    i = int(np.argmin(vals[:, 0]))
    return {"stretch_min": float(vals[i, 0]), "stretch_max": float(vals[i, 1]),
            "stretch_hoop": float(vals[i, 2]),
            "at_zr": [float(vals[i, 3]), float(vals[i, 4])],
            "stretch_max_anywhere": float(vals[:, 1].max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("radius", type=float)
    ap.add_argument("out")
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--emax", type=float, default=3.0)
    ap.add_argument("--emin", type=float, default=0.8)
    ap.add_argument("--count", type=int, default=25)
    args = ap.parse_args()
    emoduli = np.geomspace(args.emax, args.emin, args.count)
    measured = {}
    original = run.measure

    def measure(model):
        measured.update(principal_stretches(model))
        return original(model)

    run.measure = measure
    scene = Scene(radius=args.radius, resolution=args.resolution)
    for res in run.continuation(scene, emoduli):
        row = {"radius": args.radius, "emodulus": res.scene["emodulus"],
               "converged": res.converged, "deform": res.deform,
               "area_um": res.area_um, "seconds": res.seconds,
               "reason": res.reason}
        if res.converged:
            row.update(measured)
        with open(args.out, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()

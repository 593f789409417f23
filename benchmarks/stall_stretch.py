"""Smallest principal stretch of the cell along a continuation (cylinder)

Tests the hypothesis that the continuation of large soft cells stalls at
a surface instability of the neo-Hookean cell (Biot 1963: an
incompressible neo-Hookean half space under plane-strain compression
becomes unstable at the stretch 0.544; creases form earlier, at about
0.65). At every sampled modulus it records the smallest and largest
principal stretch in the meridian plane of the deformation from the
stress-free sphere, the hoop stretch there, and where that point lies;
and along the surface itself the smallest stretch of the meridian
tangent (the compression Biot's criterion is about: parallel to the
free surface), with the hoop stretch there.

Usage::

    OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python benchmarks/stall_stretch.py \
        RADIUS OUT.jsonl [--resolution coarse] [--emin 0.8] [--count 25] \
        [--emoduli E1 E2 ...] [--min-step 0.02]

One JSON line per modulus (converged or not) is appended to OUT.jsonl.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from dclab_hyperlut.solver.core import geometry
from dclab_hyperlut.solver import Scene

from dclab_hyperlut.solver.core import continuation as run
from dclab_hyperlut.solver.cylinder.remesh_whole import (deformed_contour, evaluate,
                                          interface_reference_points,
                                          towards_centre)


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


def surface_stretches(model, points: int = 4001) -> dict:
    """Stretch of the surface's meridian tangent from the stress-free
    sphere (current over stress-free length of the interface between
    neighbouring parameters), smallest over the surface away from the
    axis (the outer 2 % of each end excluded), and the hoop stretch
    (current over stress-free distance from the axis) there"""
    t = np.linspace(0.0, 1.0, points)
    cur = deformed_contour(model, t)
    ref = interface_reference_points(model, t)
    mat = (ref if model.reference_map is None
           else evaluate(model.reference_map, model.mesh,
                         towards_centre(ref, 1e-9)))
    lam = (np.linalg.norm(np.diff(cur, axis=0), axis=1)
           / np.linalg.norm(np.diff(mat, axis=0), axis=1))
    mid_cur, mid_mat = 0.5 * (cur[1:] + cur[:-1]), 0.5 * (mat[1:] + mat[:-1])
    hoop = mid_cur[:, 1] / mid_mat[:, 1]
    keep = np.zeros(len(lam), bool)
    keep[int(0.02 * len(lam)):int(0.98 * len(lam))] = True
    i = int(np.argmin(np.where(keep, lam, np.inf)))
    angle = np.degrees(np.arctan2(mid_mat[i, 1], -mid_mat[i, 0]))
    return {"surface_stretch_min": float(lam[i]),
            "surface_hoop_there": float(hoop[i]),
            "surface_at_zr": [float(mid_cur[i, 0]), float(mid_cur[i, 1])],
            "surface_polar_angle_deg": float(angle),
            "surface_stretch_max": float(lam[keep].max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("radius", type=float)
    ap.add_argument("out")
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--emax", type=float, default=3.0)
    ap.add_argument("--emin", type=float, default=0.8)
    ap.add_argument("--count", type=int, default=25)
    ap.add_argument("--emoduli", type=float, nargs="+",
                    help="these moduli [kPa] instead of --emax ... --count")
    ap.add_argument("--min-step", type=float)
    args = ap.parse_args()
    emoduli = (args.emoduli if args.emoduli
               else np.geomspace(args.emax, args.emin, args.count))
    measured = {}
    original = geometry.measure

    def measure(model):
        measured.update(principal_stretches(model))
        measured.update(surface_stretches(model))
        return original(model)

    geometry.measure = measure
    scene = Scene(radius=args.radius, resolution=args.resolution)
    for res in run.continuation(scene, emoduli, min_step=args.min_step):
        row = {"radius": args.radius, "emodulus": res.scene["emodulus"],
               "converged": res.converged, "deform": res.deform,
               "area_um": res.area_um, "seconds": res.seconds,
               "reason": res.reason, "ndof": res.ndof,
               "remeshings": res.remeshings,
               "resolution": args.resolution}
        if res.converged:
            row.update(measured)
        with open(args.out, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()

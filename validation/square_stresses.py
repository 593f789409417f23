"""The square channel's surface stresses on the first mesh and on a
remeshed one (docs/validation-square.md, "The surface stresses")

Solves the seed cell (r = 7.82 um) at one modulus on the first mesh,
then remeshes the fluid (``remesh_fluid``) and solves again, and prints
per sampling the points, the current surface area, the peak pressure
above its mean, the peak shear stress and the net axial force against
the traction's scale: the stress-free sphere's midpoint grid (first
mesh only, what a run records there) and the interface faces'
quadrature points (what a run records after a remeshing).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/square_stresses.py \\
        [--resolution medium] [--emodulus 3]

Medium, 1 process: about 4 minutes.
"""
from __future__ import annotations

import argparse

import numpy as np


def main() -> None:
    from dclab_hyperlut.solver.core.scene import Scene
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.surface_stress import (face_stresses,
                                                             surface_stresses)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="medium")
    ap.add_argument("--emodulus", type=float, default=3.0)
    ap.add_argument("--radius", type=float, default=7.82)
    args = ap.parse_args()
    model = SquareFSI(Scene(geometry="square", radius=args.radius,
                            emodulus=1000.0, resolution=args.resolution))
    if not model.stiff_start().converged:
        raise SystemExit("the stiff start did not converge")
    model.set_emodulus(args.emodulus)
    if not model.newton(maxit=30).converged:
        raise SystemExit(f"no convergence at {args.emodulus} kPa")
    remeshed = remesh_fluid(model)
    if not remeshed.newton(maxit=30).converged:
        raise SystemExit("no convergence on the remeshed mesh")
    print("| mesh | sampling | points | area [um^2] | peak pressure [Pa] | "
          "peak shear [Pa] | net axial force / scale |")
    print("|---|---|---|---|---|---|---|")
    for mesh, sampling, st in (
            ("first", "sphere grid 80 x 16", surface_stresses(model)),
            ("first", "sphere grid 160 x 32", surface_stresses(model, 160,
                                                               32)),
            ("first", "faces, order 3", face_stresses(model, 3)),
            ("first", "faces, order 5", face_stresses(model, 5)),
            ("remeshed", "faces, order 3", face_stresses(remeshed, 3)),
            ("remeshed", "faces, order 5", face_stresses(remeshed, 5))):
        scale = np.sum(np.abs(st.traction_x) * st.weights)
        print(f"| {mesh} | {sampling} | {st.pressure.size} | "
              f"{np.sum(st.weights):.2f} | {st.peak_pressure:.2f} | "
              f"{st.peak_shear:.2f} | {st.axial_force() / scale:+.4f} |",
              flush=True)


if __name__ == "__main__":
    main()

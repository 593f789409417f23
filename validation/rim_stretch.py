"""How far the seed cell's surface is compressed at its rear rim, on the
first mesh (docs/validation-square.md, docs/validation-cylinder.md)

Steps the seed cell (r = 7.82 um, default scene, square channel or
cylinder) from the stiff start through the given moduli on its first
mesh (Newton's method, no remeshing: the stress-free sphere is the mesh)
and prints, per modulus, D and the smallest principal stretch in the
cell's surface, found on a grid of material points just inside the
sphere (polar angle from the flow direction 60-175 degrees, azimuth
0-45 degrees in the square channel), with its place and its meridional
and hoop parts.

The stretches and their definitions per geometry:
:mod:`dclab_hyperlut.solver.core.surface_stretch`.

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/rim_stretch.py \\
        --resolution coarse --emoduli 5 3 2.5 2.2
    OPENBLAS_NUM_THREADS=1 python validation/rim_stretch.py \\
        --geometry cylinder --resolution coarse --emoduli 5 3 2 1.5
"""
from __future__ import annotations

import argparse

import numpy as np

from dclab_hyperlut.solver.core.surface_stretch import surface_stretches

SEED_RADIUS = 7.82  # [um]


def add_surface_tension(model, tension: float) -> None:
    """Add a uniform tension of the cell's surface (a cortex; not in the
    solver's model) to a first-mesh square model's equations

    The energy ``tension x area`` of the current interface, the area
    from the interface's surface gradient of the displacement:
    ``dA / dA0 = sqrt(det(Fs^T Fs + N N^T))``, ``Fs = P + grad_s d``.

    Parameters
    ----------
    tension
        [mN/m] (1 mN/m = 1000 Pa um in the solver's units)
    """
    import ngsolve as ng
    d = model.X.TrialFunction()[2]
    N = ng.specialcf.normal(3)
    NN = ng.OuterProduct(N, N)
    Fs = ng.Id(3) - NN + ng.Grad(d).Trace()
    area = ng.sqrt(ng.Det(Fs.trans * Fs + NN))
    model.a += ng.Variation(tension * 1e3 * area * ng.ds(
        definedon=model.mesh.Boundaries("interface")))


def first_mesh_model(scene, cell: float | None = None,
                     rim: float | str | None = None):
    """The model of `scene` ("square" or "cylinder") on its first mesh,
    with the preset's sizes, or the cell's element size `cell` times its
    radius everywhere on the cell, and in the square channel the element
    size `rim` times the radius on the cell's rear rim band
    (``MeshSpec3D.h_rim``; "none": the cell's size there too)"""
    import dataclasses
    if scene.geometry == "cylinder":
        from dclab_hyperlut.solver.cylinder.mesh import MeshSpec
        from dclab_hyperlut.solver.cylinder.model import AxisymmetricFSI
        Spec, Model = MeshSpec, AxisymmetricFSI
    else:
        from dclab_hyperlut.solver.square.mesh import MeshSpec3D
        from dclab_hyperlut.solver.square.model import SquareFSI
        Spec, Model = MeshSpec3D, SquareFSI
    # the square's half width is its scene's channel radius
    spec = Spec.from_preset(scene.channel_radius, scene.radius,
                            scene.resolution)
    if cell is not None:
        spec = dataclasses.replace(spec, h_cell=cell * scene.radius)
        if scene.geometry == "square":
            spec = dataclasses.replace(spec, h_rim=None)
    if rim is not None:
        if scene.geometry != "square":
            raise SystemExit("--rim: the square channel only")
        spec = dataclasses.replace(
            spec, h_rim=None if rim == "none" else float(rim) * scene.radius)
    return Model(scene, spec=spec)


def first_mesh_states(description: str, emoduli: list[float],
                      surface_tension: bool = False,
                      geometries: tuple[str, ...] = ("square",)):
    """The seed cell's converged states on its first mesh, stiff to soft

    Parses ``--resolution``, ``--radius``, ``--cell`` (the cell's element
    size over its radius instead of the preset's), ``--rim`` (on the
    rear rim band, or none), ``--bending BETA LENGTH`` (the surface's
    bending stiffness, ``Scene.bending``) and ``--emoduli``
    (default `emoduli`), with more than one of `geometries` also
    ``--geometry`` (default the first), and with `surface_tension` also
    ``--surface-tension`` [mN/m] (:func:`add_surface_tension`, square
    channel), solves the stiff start, then steps through the moduli
    with Newton's method and yields ``(E, model)`` for each converged
    state; the first one that does not converge gets a table row and
    ends it.
    """
    from dclab_hyperlut.cli.scene_options import (add_bending_argument,
                                                  bending_from_args)
    from dclab_hyperlut.solver.core.scene import Scene
    ap = argparse.ArgumentParser(description=description)
    if len(geometries) > 1:
        ap.add_argument("--geometry", choices=geometries,
                        default=geometries[0])
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--radius", type=float, default=SEED_RADIUS)
    ap.add_argument("--cell", type=float, default=None,
                    help="the cell's element size over its radius, rim "
                    "band included")
    ap.add_argument("--rim", default=None,
                    help="the element size on the cell's rear rim band "
                    "over its radius, or none (square channel; default: "
                    "the preset's)")
    add_bending_argument(ap)
    ap.add_argument("--emoduli", type=float, nargs="+", default=emoduli)
    if surface_tension:
        ap.add_argument("--surface-tension", type=float, default=0.0,
                        help="tension of the cell's surface [mN/m]")
    args = ap.parse_args()
    scene = Scene(geometry=getattr(args, "geometry", geometries[0]),
                  resolution=args.resolution, radius=args.radius,
                  bending=bending_from_args(args))
    model = first_mesh_model(scene, args.cell, args.rim)
    rim = getattr(model.spec, "h_rim", None)
    print(f"cell element size {model.spec.h_cell:.3f} um"
          + (f", rim {rim:.3f} um" if rim else "")
          + f", wall {model.spec.h_wall:.3f} um, {model.X.ndof} unknowns",
          flush=True)
    if surface_tension and args.surface_tension:
        if scene.geometry != "square":
            raise SystemExit("--surface-tension: the square channel only")
        add_surface_tension(model, args.surface_tension)
    if not model.stiff_start().converged:
        raise SystemExit("the stiff start did not converge")
    for emod in sorted(args.emoduli, reverse=True):
        model.set_emodulus(emod)
        rep = model.newton(maxit=30)
        if not rep.converged:
            print(f"| {emod:g} | not converged: {rep.reason} |")
            return
        yield emod, model


def main() -> None:
    from dclab_hyperlut.solver.core.geometry import measure
    states = first_mesh_states(__doc__.splitlines()[0], [5, 3, 2.5, 2.2],
                               geometries=("square", "cylinder"))
    print("| E [kPa] | D | smallest stretch | polar [deg] | azimuth [deg] "
          "| meridional | hoop | min fluid J |")
    print("|---|---|---|---|---|---|---|---|")
    for emod, model in states:
        polar, az, smallest, merid, hoop = surface_stretches(model)
        k = int(np.argmin(smallest))
        print(f"| {emod:g} | {measure(model).deform:.4f} | "
              f"{smallest[k]:.3f} | {polar[k]:.0f} | {az[k]:.0f} | "
              f"{merid[k]:.3f} | {hoop[k]:.3f} | "
              f"{model.min_jacobian():.2f} |", flush=True)


if __name__ == "__main__":
    main()

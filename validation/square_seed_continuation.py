"""The seed cell's continuation in the square channel, against the
reference's own runs of the cell (docs/validation-square.md)

Runs :func:`dclab_hyperlut.solver.core.continuation.continuation` for the seed cell
(r = 7.82 um, default scene) through the given moduli, with the fluid
remeshing's midpoint centring on or off
(:data:`.fluid_remesh3d.CENTRE_MIDPOINTS`), and prints per modulus D,
the area, the smallest mesh Jacobian, the remeshings and the time,
with HE-3D-FEM-22's own run of the cell (``reference_runs.py``).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/square_seed_continuation.py \\
        --resolution medium --emoduli 3 2 1.5 1.2 1.0 [--no-centre] \\
        [--rim H] [--bending STRENGTH LENGTH] [--umfpack-below E]

Medium, 1 process: about 25 minutes to 1.2 kPa.
"""
from __future__ import annotations

import argparse
import time

from dclab.features.emodulus import load_lut

from dclab_hyperlut.solver.tables.reference_runs import GRIDS, reference_run

SEED_RADIUS = 7.82  # [um]


def main() -> None:
    from dclab_hyperlut.cli.scene_options import (add_bending_argument,
                                                  bending_from_args)
    from dclab_hyperlut.solver.core.continuation import (RIGID_EMODULUS,
                                                         continuation)
    from dclab_hyperlut.solver.core.scene import Scene
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.remesh import (
        remesh_fluid as fluid_remesh3d)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="medium")
    ap.add_argument("--radius", type=float, default=SEED_RADIUS)
    ap.add_argument("--emoduli", type=float, nargs="+",
                    default=[3, 2, 1.5, 1.2, 1.0])
    ap.add_argument("--min-step", type=float, default=0.02)
    ap.add_argument("--no-centre", action="store_true",
                    help="remesh without moving the interface edges' "
                         "midpoint nodes")
    ap.add_argument("--rim", type=float, default=None,
                    help="the element size on the cell's rear rim band "
                         "over its radius (MeshSpec3D.h_rim; default: "
                         "the preset's, none)")
    add_bending_argument(ap)
    ap.add_argument("--log-solves", action="store_true",
                    help="log on stderr every Newton step and every "
                         "linear solve's residual relative to its "
                         "right-hand side")
    ap.add_argument("--umfpack-below", type=float, metavar="E",
                    help="factorise with UMFPACK instead of Pardiso once "
                         "the continuation has passed this modulus [kPa] "
                         "(the steps to the next target on; from the "
                         "stiff start when E is at least its 1000 kPa)")
    args = ap.parse_args()
    if args.log_solves:
        _log_solves()
    fluid_remesh3d.CENTRE_MIDPOINTS = not args.no_centre
    if args.rim is not None:
        from dclab_hyperlut.solver.square.mesh import PRESETS_3D
        PRESETS_3D[args.resolution]["rim"] = args.rim
    lut, _ = load_lut("HE-3D-FEM-22")
    grid = GRIDS["HE-3D-FEM-22"]
    scene = Scene(geometry="square", resolution=args.resolution,
                  radius=args.radius,
                  bending=bending_from_args(args))
    print("| E [kPa] | D | area [um^2] | D ref | D / D ref | min J | "
          "remeshings | s | reason |")
    print("|---|---|---|---|---|---|---|---|---|")
    if (args.umfpack_below is not None
            and args.umfpack_below >= RIGID_EMODULUS):
        SquareFSI.inverses = ("umfpack",)
    t0 = time.perf_counter()
    for res in continuation(scene, args.emoduli, min_step=args.min_step):
        e = res.scene["emodulus"]
        ref = reference_run(lut, args.radius, e, grid)
        d_ref = f"{ref[1]:.5f}" if ref else "-"
        if res.converged:
            ratio = f"{res.deform / ref[1]:.4f}" if ref else "-"
            row = (f"{res.deform:.5f} | {res.area_um:.2f} | {d_ref} | "
                   f"{ratio} | {res.min_mesh_jacobian:.2f}")
        else:
            row = f"- | - | {d_ref} | - | -"
        print(f"| {e:g} | {row} | {res.remeshings} | "
              f"{time.perf_counter() - t0:.0f} | {res.reason} |",
              flush=True)
        if args.umfpack_below is not None and e <= args.umfpack_below:
            SquareFSI.inverses = ("umfpack",)


def _log_solves() -> None:
    """Newton's steps (DEBUG) and each linear solve's relative residual
    on stderr"""
    import logging

    import ngsolve as ng

    from dclab_hyperlut.solver.core import steady_fsi
    logging.basicConfig(level=logging.INFO,
                        format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("dclab_hyperlut.solver.core.newton").setLevel(
        logging.DEBUG)
    log = logging.getLogger("linear solve")
    factorised = steady_fsi.SteadyFSI._factorised

    def checked(self, free):
        solve = factorised(self, free)
        r = self.gf.vec.CreateVector()
        proj = ng.Projector(free, True)

        def wrapped(res, du):
            solve(res, du)
            r.data = res - self.a.mat * du
            r.data = proj * r
            log.info("residual %.1e of the right-hand side",
                     ng.Norm(r) / max(ng.Norm(res), 1e-300))
        return wrapped
    steady_fsi.SteadyFSI._factorised = checked


if __name__ == "__main__":
    main()

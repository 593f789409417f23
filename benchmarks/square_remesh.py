"""Fluid-only remeshing in the square channel: one remeshing of a
converged state (docs/square.md)

The seed cell (coarse preset by default) is solved at E, remeshed
(:func:`dclab_hyperlut.solver.square.remesh.remesh_fluid.remesh_fluid`) and solved
again; prints D, volume, Newton steps and the smallest mesh Jacobian
before and after.

Usage::

    OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python benchmarks/square_remesh.py \
        [--emodulus 3] [--resolution coarse]
"""
from __future__ import annotations

import argparse
import time

from dclab_hyperlut.solver.cylinder import remesh_whole
from dclab_hyperlut.solver.square import shape
from dclab_hyperlut.solver import Scene
from dclab_hyperlut.solver.remesh_whole.remesh import remesh_fluid as fluid_remesh3d
from dclab_hyperlut.solver.square import model as square
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--emodulus", type=float, default=3.0)
    ap.add_argument("--resolution", default="coarse")
    args = ap.parse_args()
    model = square.SquareFSI(Scene(geometry="square", emodulus=1000.0,
                                   resolution=args.resolution))
    assert model.stiff_start().converged
    for e in (5.0, args.emodulus):
        model.set_emodulus(e)
        rep = model.newton(maxit=30)
        if not rep.converged:
            raise SystemExit(f"not converged at {e} kPa: {rep.reason}")
    before = shape.measure(model).shape
    print(f"before: D {before.deform:.7f} volume {before.volume:.6f} "
          f"dofs {model.X.ndof} min J {model.min_jacobian():.3f}")
    t0 = time.perf_counter()
    new = fluid_remesh3d.remesh_fluid(model)
    rep = new.newton(maxit=30)
    after = shape.measure(new).shape
    info = new.remesh_info
    print(f"after: D {after.deform:.7f} ({after.deform / before.deform - 1:+.2%}) "
          f"volume {after.volume:.6f} ({after.volume / before.volume - 1:+.1e}) "
          f"dofs {new.X.ndof} flow solve {info['flow_solve'].iterations} "
          f"Newton {rep.iterations} converged {rep.converged} "
          f"min J transferred {info['min_jacobian_transferred']} "
          f"after {new.min_jacobian():.3f} "
          f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()

"""The force-free speed of a rigid sphere on the square channel's axis

Superposition of two Stokes solves (physics note 7.1, "Newtonian
shortcut"); Newtonian fluids only. Internal units: µm, ms, Pa.
"""
from __future__ import annotations

from dataclasses import dataclass
import time

from ..core.linear_algebra import sparse_inverse
from ..core.scene import Scene
from ..core.steady_fsi import flow_units
from .duct_flow import developed_flow
from .inflow import set_inflow
from .mesh import MULTIPLICITY, Domain, MeshSpec3D, square_mesh
from .model import INVERSES
from .spaces import mirror_penalty, pressure_freedofs, velocity_space


@dataclass
class RigidSpeed:
    """Force-free speed of a rigid sphere (:func:`rigid_cell_speed`)"""
    #: cell speed in the lab frame [m/s]
    cell_speed: float
    #: centre-line velocity of the undisturbed flow [m/s]
    max_speed: float
    ndof: int
    seconds: float


def rigid_cell_speed(scene: Scene, domain: Domain = "eighth",
                     spec: MeshSpec3D | None = None) -> RigidSpeed:
    """Speed of a force-free rigid sphere on the square channel's axis

    Two Stokes solves on the same mesh: the flow past the sphere at
    rest, and the sphere moving at unit speed in fluid at rest; the
    speed makes the sum force-free (Newtonian fluid only).

    Parameters
    ----------
    scene
        Geometry "square", Newtonian fluid; radius, width, flow rate
    domain
        "eighth" or "quarter"
    spec
        Mesh sizes (default: the scene's resolution preset)
    """
    import ngsolve as ng
    t0 = time.perf_counter()
    if scene.fluid.model != "newtonian":
        raise ValueError("rigid_cell_speed needs a Newtonian fluid!")
    un = flow_units(scene)
    eta = un["K"]
    spec = spec or MeshSpec3D.from_preset(scene.channel_width / 2,
                                          scene.radius, scene.resolution)
    mesh = square_mesh(spec, domain, cell=False)
    mult = MULTIPLICITY[domain]
    V = velocity_space(mesh, spec.order)
    Q = ng.H1(mesh, order=spec.order - 1)
    X = V * Q
    (u, p), (v, q) = X.TnT()
    eps = lambda w: 0.5 * (ng.Grad(w) + ng.Grad(w).trans)  # noqa: E731
    a = ng.BilinearForm(X)
    a += (2 * eta * ng.InnerProduct(eps(u), eps(v)) - p * ng.div(v)
          - q * ng.div(u)) * ng.dx
    pen = mirror_penalty(u, v, mesh, eta)
    if pen is not None:
        a += pen
    a.Assemble()
    inv = sparse_inverse(a.mat, pressure_freedofs(X), INVERSES)
    lift = ng.GridFunction(X)
    lift.components[0].Set(ng.CF((1, 0, 0)),
                           definedon=mesh.Boundaries("interface"))

    def drag(gf) -> float:
        # the fluid's force on the sphere, variationally consistent: the
        # residual tested with the lift of e_x
        res = gf.vec.CreateVector()
        a.Apply(gf.vec, res)
        return -mult * ng.InnerProduct(res, lift.vec)

    def solve(gf) -> None:
        res = gf.vec.CreateVector()
        a.Apply(gf.vec, res)
        gf.vec.data -= inv * res

    flow = developed_flow(scene)
    g0 = ng.GridFunction(X)
    set_inflow(g0.components[0], flow, mult)
    solve(g0)
    g1 = ng.GridFunction(X)
    g1.vec.data = lift.vec
    solve(g1)
    speed = -drag(g0) / drag(g1)
    return RigidSpeed(cell_speed=speed * 1e-3, max_speed=flow.max_speed * 1e-3,
                      ndof=X.ndof, seconds=time.perf_counter() - t0)

"""The square channel in 3D: spaces, mirrors, inflow and the rigid cell

Shared pieces of the 3D model (NGSolve) on one symmetric part of the
channel (:mod:`.mesh3d`), lab frame (walls at rest):

- the velocity space with the mirror conditions of the axis-aligned
  planes as Dirichlet conditions on one component (``u_y = 0`` on
  "mirror_y", ``u_z = 0`` on "mirror_z");
- the diagonal mirror "mirror_d" (``u . n = 0``), which no component
  is normal to, by a penalty ``MIRROR_PENALTY eta / h (u.n)(v.n)``;
- the developed inflow of the scene's fluid (:mod:`.duct`), sampled on
  a grid (NGSolve's VoxelCoefficient) and scaled to the exact flow rate;
- :func:`rigid_cell_speed`: the force-free speed of a rigid sphere in a
  Newtonian fluid by superposition of two Stokes solves (physics note
  7.1, "Newtonian shortcut").

Internal units as in the solver: µm, ms, Pa.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import time

import numpy as np

from .duct import DevelopedFlow, developed_flow
from .mesh3d import (MIRROR_NORMALS, MULTIPLICITY, Domain, MeshSpec3D,
                     square_mesh)
from .scene import Scene

#: Penalty of the diagonal mirror, relative to eta / h. The penalty is
#: not consistent: the mirror leaks ``u.n = p h / (MIRROR_PENALTY eta)``,
#: and the pressure varies by G L along the channel (1e4 Pa): at 1e6 the
#: leak was 6e-4 of the flow rate and moved a rigid sphere's speed by
#: 5e-4; from 1e8 to 1e10 the speed changes by 5e-6, and UMFPACK stays
#: accurate up to 1e12 (measured)
MIRROR_PENALTY = 1e10

#: Grid points per half width of the sampled inflow profile
INFLOW_SAMPLES = 256

#: Sparse direct solver of NGSolve for the 3D systems
INVERSE = "umfpack"


def velocity_space(mesh, order: int = 2, moving: str = "interface"):
    """P2 velocity with no slip on the walls, the inlet and `moving`

    The axis-aligned mirrors fix one component each.
    """
    import ngsolve as ng
    names = set(mesh.GetBoundaries())
    fixed = [n for n in ("inlet", "wall", moving) if n in names]

    def with_mirror(name: str) -> str:
        return "|".join(fixed + ([name] if name in names else []))

    return ng.VectorH1(mesh, order=order, dirichletx="|".join(fixed),
                       dirichlety=with_mirror("mirror_y"),
                       dirichletz=with_mirror("mirror_z"))


def pressure_freedofs(X, velocity: int = 0, pressure: int = 1):
    """Free dofs of X without the isolated pressure dofs

    A pressure node all of whose elements have only fixed velocity dofs
    (the inlet corner of the quarter, where the inlet meets two walls)
    has an empty row: its value does not enter the equations and is
    fixed at zero.
    """
    import ngsolve as ng
    mesh = X.mesh
    V, P = X.components[velocity], X.components[pressure]
    offset = sum(X.components[i].ndof for i in range(pressure))
    free = ng.BitArray(X.FreeDofs())
    vfree = V.FreeDofs()
    coupled = np.zeros(P.ndof, dtype=bool)
    for el in mesh.Elements(ng.VOL):
        if any(vfree[d] for d in V.GetDofNrs(el) if d >= 0):
            coupled[[d for d in P.GetDofNrs(el) if d >= 0]] = True
    for d in np.flatnonzero(~coupled):
        free[offset + int(d)] = False
    return free


def mirror_penalty(u, v, mesh, viscosity):
    """Penalty form of ``u . n = 0`` on the diagonal mirror (if any)"""
    import ngsolve as ng
    if "mirror_d" not in set(mesh.GetBoundaries()):
        return None
    n = ng.CF(MIRROR_NORMALS["mirror_d"])
    h = ng.specialcf.mesh_size
    return (MIRROR_PENALTY * viscosity / h * (u * n) * (v * n)
            * ng.ds(definedon=mesh.Boundaries("mirror_d")))


def inflow_coefficient(flow: DevelopedFlow):
    """The developed velocity ``w(y, z) e_x`` as a CoefficientFunction

    Bilinear on a grid of :data:`INFLOW_SAMPLES` points per half width
    over the quarter ``0 <= y, z <= W/2`` (mirrored by ``|y|, |z|``).
    """
    import ngsolve as ng
    a = flow.width / 2
    s = np.linspace(0, a, INFLOW_SAMPLES + 1)
    yy, zz = np.meshgrid(s, s, indexing="xy")  # rows: z, columns: y
    values = flow.velocity(yy, zz)
    w = ng.VoxelCoefficient((0, 0), (a, a), values, linear=True,
                            trafocf=ng.CF((ng.IfPos(ng.y, ng.y, -ng.y),
                                           ng.IfPos(ng.z, ng.z, -ng.z))))
    return ng.CF((w, 0, 0))


def set_inflow(gfu, flow: DevelopedFlow, multiplicity: int) -> float:
    """Set the developed inflow on "inlet", scaled to the flow rate

    Returns
    -------
    scale
        The factor that corrected the sampled profile's flow rate
    """
    import ngsolve as ng
    mesh = gfu.space.mesh
    inlet = mesh.Boundaries("inlet")
    gfu.Set(inflow_coefficient(flow), definedon=inlet)
    q = multiplicity * ng.Integrate(gfu[0], mesh, definedon=inlet)
    scale = flow.flow_rate / q
    gfu.vec.data *= scale
    return scale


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
    from .axisym import flow_units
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
    inv = a.mat.Inverse(pressure_freedofs(X), inverse=INVERSE)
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

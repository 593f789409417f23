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
import logging
import shutil
import time

import numpy as np

from .duct import DevelopedFlow, developed_flow
from .observables import ShapeObservables, shape_observables
from .mesh3d import (MIRROR_NORMALS, MULTIPLICITY, Domain, MeshSpec3D,
                     square_mesh)
from .scene import Scene
from .solid_law import elastic_stress
from .steady import SteadyFSI, flow_units, sparse_inverse
from .surface_stress import StressPeaks

logger = logging.getLogger(__name__)

#: Penalty of the diagonal mirror, relative to eta / h (or mu / h for
#: the displacement). The penalty is not consistent: the mirror leaks
#: ``u.n = p h / (MIRROR_PENALTY eta)``, and the pressure varies by G L
#: along the channel (1e4 Pa): at 1e6 the leak was 6e-4 of the flow rate
#: and moved a rigid sphere's speed by 5e-4; at 1e8 the speed is 5e-6
#: from its limit (1e10, UMFPACK). At 1e10 MKL Pardiso loses the
#: accuracy Newton needs (the FSI residual stalls at 7e-3); at 1e8 both
#: solvers converge (measured)
MIRROR_PENALTY = 1e8

#: Compile the forms to machine code (NGSolve's ``realcompile``) when a
#: C++ compiler is on the PATH: the Jacobian's assembly takes 0.33 s
#: instead of 1.13 s (coarse seed, 7381 dofs), for 20-25 s of compiling
#: per model (measured); False: NGSolve's expression trees
REALCOMPILE = shutil.which("c++") is not None or shutil.which("g++") is not None

#: Extra quadrature order of the fluid and cell forms (the cylinder's is 2)
BONUS_INTORDER = 2

#: Grid points per half width of the sampled inflow profile
INFLOW_SAMPLES = 256

#: Sparse direct solvers of the 3D systems, the first available one is
#: used: MKL Pardiso (PyPI ``mkl``, in the ``solver`` extra) factorises
#: the medium seed's Jacobian (19753 unknowns) in 0.76 s, UMFPACK in
#: 9.1 s (one thread, measured)
INVERSES = ("pardiso", "umfpack")

#: Newton's method has converged when the residual is below this fraction
#: of the problem's scale (:attr:`.steady.SteadyFSI.residual_floor`), the
#: stiff start's initial residual, even where it is not below 1e-11 of
#: the solve's own initial residual. MKL Pardiso's Newton directions
#: differ from UMFPACK's by 1e-7 (velocity) and 5e-4 (displacement,
#: relative) on this Jacobian (coarse, r = 9 um; pivots perturbed where
#: UMFPACK pivots), and the residual then wanders at 1e-8 to 1e-5 of the
#: scale where UMFPACK's converges quadratically; a continuation step
#: from a good predictor starts at 1e-4 of the scale or less, so that its
#: relative criterion asks for less than the floor (docs/square.md, "The
#: residual floor")
RESIDUAL_FLOOR = 1e-6

#: Newton's method gives up after this many steps in a row damped to
#: 1/64 (:attr:`.steady.SteadyFSI.stagnation_limit`): on a fresh 3D
#: fluid mesh that folds as the state relaxes (the coarse seed cell
#: remeshed at 2.21 kPa) the residual crept from 1.2e-5 to 9.8e-6 in 12
#: such steps, then in 30 more of the pseudo-transient retry, while the
#: mesh's smallest Jacobian went below 0; at medium each step costs
#: 5-10 s, and the soft edge of the campaign's largest cells went to
#: these retries (session 14)
STAGNATION_LIMIT = 3

#: The fluid mesh slides along the wall in the flow direction: the mesh
#: motion is ``d + w``, ``w`` an extra field whose only unknowns are the
#: axial displacements of the wall's nodes (:func:`wall_slide_space`),
#: moved by the mesh extension alone (the fluid's equations are tested
#: with ``v + e``, not with ``w``: the wall's shear force does not load
#: the mesh); eighth domain only
WALL_SLIP = True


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


def wall_slide_space(mesh, order: int = 2):
    """The axial displacement of the fluid mesh's wall nodes: a VectorH1
    space on the fluid compressed to the x dofs on the wall (not on the
    inlet or outlet, where the mesh is held)"""
    import ngsolve as ng
    full = ng.VectorH1(mesh, order=order, definedon="fluid")
    held = ng.VectorH1(mesh, order=order, definedon="fluid",
                       dirichletx="inlet|outlet")
    on_wall = ng.VectorH1(mesh, order=order, definedon="fluid",
                          dirichletx="wall")
    # the x dofs on the wall, not on the inlet or outlet (unused dofs are
    # in neither space's free dofs)
    active = ~on_wall.FreeDofs() & held.FreeDofs()
    return ng.Compress(full, active_dofs=active)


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


def _compiled(cf):
    """`cf` compiled to machine code if :data:`REALCOMPILE` and the
    compiler works, else as NGSolve's expression tree"""
    if REALCOMPILE:
        try:
            return cf.Compile(realcompile=True, wait=True)
        except Exception as exc:  # no working compiler after all
            logger.warning("realcompile failed (%s); the forms are "
                           "interpreted", exc)
    return cf.Compile()


class SquareFSI(SteadyFSI):
    """The discrete steady problem of a cell in the square channel (3D)

    The formulation of :class:`~.axisym.AxisymmetricFSI` in Cartesian
    coordinates on one symmetric part of the channel (:mod:`.mesh3d`):
    P2/P1 Taylor-Hood fluid in the lab frame pulled back with
    ``F = I + grad d``, the mesh motion a barrier extension of the cell's
    displacement (sliding along the wall, :data:`WALL_SLIP`), an
    incompressible neo-Hookean (or Saint Venant-Kirchhoff) cell with a
    continuous P1 pressure, the cell speed
    U fixed by zero mean axial displacement of the cell. The diagonal
    mirror holds ``u . n = d . n = 0`` by penalties
    (:data:`MIRROR_PENALTY`). Without remeshing the fluid mesh tangles at
    large deformation; :mod:`.fluid_remesh3d` remeshes the fluid (the
    model then carries a reference map to the stress-free sphere).

    Parameters
    ----------
    scene
        Geometry "square"
    spec
        Mesh sizes (default: the scene's resolution preset)
    domain
        "eighth" (default) or "quarter"
    reference_map
        None (the mesh is the stress-free state) or a function of the
        mesh that returns the stress-free position of each point of the
        cell (a VectorH1 GridFunction, nodal P2 on the cell; see
        :mod:`.fluid_remesh3d`): the solid's deformation gradient from
        the stress-free state is then ``F F0``, ``F0 = (grad X)^-1``
    mesh
        The mesh (default: :func:`.mesh3d.square_mesh` of `spec`), e.g.
        a remeshed current configuration (:mod:`.fluid_remesh3d`)
    """

    inverses = INVERSES
    residual_floor = RESIDUAL_FLOOR
    stagnation_limit = STAGNATION_LIMIT

    def __init__(self, scene: Scene, spec: MeshSpec3D | None = None,
                 domain: Domain = "eighth", reference_map=None, mesh=None):
        import ngsolve as ng
        if scene.geometry != "square":
            raise ValueError("SquareFSI needs geometry 'square'")
        self.ng = ng
        self.scene = scene
        self.domain = domain
        self.multiplicity = MULTIPLICITY[domain]
        self.units = flow_units(scene)
        self.spec = spec or MeshSpec3D.from_preset(
            scene.channel_width / 2, scene.radius, scene.resolution)
        self.mesh = (square_mesh(self.spec, domain, cell=True)
                     if mesh is None else mesh)
        mesh = self.mesh
        #: position of each point of the cell in the stress-free sphere
        #: (nodal P2 on the cell; None: the mesh is the stress-free state)
        self.reference_map = None
        if reference_map is not None:
            self.reference_map = reference_map(mesh)
        names = set(mesh.GetBoundaries())
        order = self.spec.order
        V = ng.VectorH1(
            mesh, order=order, definedon="fluid",
            dirichletx="wall|inlet|interface",
            dirichlety="|".join(["wall|inlet|interface|outlet"]
                                + (["mirror_y"] if "mirror_y" in names
                                   else [])),
            dirichletz="wall|inlet|interface|outlet|mirror_z")
        Pf = ng.H1(mesh, order=order - 1, definedon="fluid")
        D = ng.VectorH1(
            mesh, order=order, dirichletx="wall|inlet|outlet",
            dirichlety="|".join(["wall|inlet|outlet"]
                                + (["mirror_y"] if "mirror_y" in names
                                   else [])),
            dirichletz="wall|inlet|outlet|mirror_z")
        Ps = ng.H1(mesh, order=order - 1, definedon="cell")
        N = ng.NumberSpace(mesh)
        spaces = [V, Pf, D, Ps, N]
        #: the wall's axial slide is a sixth component (False: the mesh
        #: is held at the wall)
        self.slides = WALL_SLIP and domain == "eighth"
        if self.slides:
            spaces.append(wall_slide_space(mesh, order))
        self.X = ng.FESpace(spaces)
        self.gf = ng.GridFunction(self.X)
        self.lift = ng.GridFunction(V)  # e_x on the interface
        self.lift.Set(ng.CF((1, 0, 0)),
                      definedon=mesh.Boundaries("interface"))
        self._mu = ng.Parameter(self.units["mu"])
        self._power = ng.Parameter(1.0)  # 0: Newtonian at K, 1: power law
        self._p_out = ng.Parameter(0.0)
        self._build_forms()
        self.set_inflow()

    def _build_forms(self):
        from .axisym import EXTENSION_VOLUME, EXTENSION_WEIGHT
        ng = self.ng
        mesh = self.mesh
        sc = self.scene
        trial, test = self.X.TnT()
        (u, p, d, ps, U), (v, q, e, qs, W) = trial[:5], test[:5]
        I3 = ng.Id(3)
        # the fluid mesh's motion: d, plus the wall's slide
        dm = d + trial[5] if self.slides else d
        F = I3 + ng.Grad(dm)
        J = ng.Det(F)
        Finv = ng.Inv(F)
        gu = (ng.Grad(u) + U * ng.Grad(self.lift)) * Finv
        Du = 0.5 * (gu + gu.trans)
        eta = self.viscosity(2 * ng.InnerProduct(Du, Du))
        gw = (ng.Grad(v) + ng.Grad(e)) * Finv
        fluid = (2 * eta * ng.InnerProduct(Du, gw) - p * ng.Trace(gw)
                 - q * ng.Trace(gu)) * J
        if sc.inertia:
            uu = u + U * self.lift
            rel = uu - U * ng.CF((1, 0, 0))
            fluid += self.units["rho"] * ng.InnerProduct(gu * rel,
                                                         v + e) * J
        mu = self._mu
        # the stress-free sphere X relative to this mesh: F0 = dX^-1/dx,
        # the deformation gradient from the stress-free state Ft = F F0
        if self.reference_map is not None:
            F0 = ng.Inv(ng.Grad(self.reference_map))
            Ft = F * F0
        else:
            Ft = F
        Jt = ng.Det(Ft)
        Ftinv = ng.Inv(Ft)
        P = (elastic_stress(sc.material, mu, Ft, Ftinv, Jt, I3)
             + ps * Jt * Ftinv.trans)
        vol = Jt - 1
        if sc.bulk_modulus:
            vol = vol - ps / (sc.bulk_modulus * 1e3)
        if self.reference_map is not None:
            # pulled back from the stress-free sphere: dX = dx / det F0
            solid = (ng.InnerProduct(P * F0.trans, ng.Grad(e))
                     + qs * vol) / ng.Det(F0)
        else:
            solid = ng.InnerProduct(P, ng.Grad(e)) + qs * vol
        h = ng.specialcf.mesh_size
        weight = EXTENSION_WEIGHT * mu * (self.spec.h_cell / h)**2
        energy = 0.5 * weight * (ng.InnerProduct(F, F) / J**(2 / 3) - 3
                                 + EXTENSION_VOLUME * (J - 1 - ng.log(J)))
        a = ng.BilinearForm(self.X)
        a += _compiled(fluid) * ng.dx(
            definedon=mesh.Materials("fluid"), bonus_intorder=BONUS_INTORDER)
        a += ng.Variation(_compiled(energy)
                          * ng.dx(definedon=mesh.Materials("fluid")))
        a += _compiled(solid) * ng.dx(
            definedon=mesh.Materials("cell"), bonus_intorder=BONUS_INTORDER)
        a += W * self._axial_displacement(d) * ng.dx(
            definedon=mesh.Materials("cell"))
        a += self.pseudo_time_term(d, e) * ng.dx(
            definedon=mesh.Materials("cell"))
        a += self._p_out * v[0] * ng.ds(definedon=mesh.Boundaries("outlet"))
        pen_u = mirror_penalty(u, v, mesh, self.units["K"])
        if pen_u is not None:
            a += pen_u
            a += mirror_penalty(d, e, mesh, mu)
        self.a = a

    def _axial_displacement(self, d):
        """The integrand of the cell's mean axial displacement from the
        stress-free sphere, which the cell speed U holds at zero

        ``d_x`` on the first mesh (the sphere); after a remeshing
        ``(x + d - X)_x det(grad X)``, the same integral over the sphere.
        The remeshed cell's own displacement ``d`` carries the curvature
        of its edges and does not average to zero: held at ``d_x``, the
        transferred state was off by 0.021 um (coarse seed, 5 kPa; the
        row's residual 13.5 at 2 kPa) and the coupled re-solve moved the
        cell by that (D and the speed the same to 1e-5)."""
        ng = self.ng
        if self.reference_map is None:
            return d[0]
        X = self.reference_map
        return (d[0] + ng.x - X[0]) * ng.Det(ng.Grad(X))

    def set_inflow(self):
        """Developed flow of the fluid (Newtonian at K while the power is
        off) at the inlet, and the outlet pressure that puts the pressure
        at the cell near zero"""
        fluid = self.scene.fluid
        if self._power.Get() == 0 and fluid.model == "power-law":
            from .scene import Fluid
            fluid = Fluid("newtonian", viscosity=self.units["K"], m=None,
                          n=None)
        flow = developed_flow(self.scene.with_(fluid=fluid))
        self.flow = flow
        self.gf.components[0].vec[:] = 0
        set_inflow(self.gf.components[0], flow, self.multiplicity)
        self._p_out.Set(-flow.pressure_gradient * self.spec.half_length)

    def mesh_motion(self):
        """The mesh motion (the displacement, plus the wall's slide) and
        its gradient"""
        d = self.gf.components[2]
        if not self.slides:
            return d, self.ng.Grad(d)
        w = self.gf.components[5]
        return d + w, self.ng.Grad(d) + self.ng.Grad(w)

    def free_dofs(self):
        """The free dofs without the isolated pressure nodes (Newton's
        method solves for these)"""
        return self._free()

    def _free(self):
        if getattr(self, "_free_cache", None) is None:
            self._free_cache = pressure_freedofs(self.X)
        return self._free_cache


@dataclass
class SquareShape:
    """Shape of a cell in the square channel (:func:`measure`)"""
    #: RT-DC's observables of the projected contour (the outline in the
    #: plane z = 0, the camera looking along z), with the true volume
    shape: ShapeObservables
    #: volume from revolving the projected contour, as RT-DC does [µm³]
    volume_rotational: float
    #: half contour (x, rho) in the diagonal plane y = z, rho the
    #: distance from the axis [µm]
    diagonal: np.ndarray


def deformed_section(model: SquareFSI, direction: tuple[float, float],
                     points: int) -> np.ndarray:
    """Deformed cell contour in the plane of the axis and `direction`

    Parameters
    ----------
    direction
        Unit vector (y, z) of the plane's transverse direction: (1, 0)
        for the mirror plane z = 0, (1, 1)/sqrt 2 for the diagonal
    points
        Points from the rear (x = -r) to the front (x = r)

    Returns
    -------
    contour
        (x, rho) of the deformed points, rho along `direction` [µm]
    """
    if getattr(model, "reference_map", None) is not None:
        # a remeshed model: its mesh is no longer the sphere
        from .fluid_remesh3d import interface_section
        return interface_section(model, direction)
    r = model.scene.radius * (1 - 1e-9)
    theta = np.linspace(np.pi, 0, points)
    cy, cz = direction
    X = np.column_stack([r * np.cos(theta), r * np.sin(theta) * cy,
                         r * np.sin(theta) * cz])
    d = model.gf.components[2]
    pts = model.mesh(X[:, 0], X[:, 1], X[:, 2])
    disp = np.asarray(d(pts)).reshape(-1, 3)
    x = X + disp
    rho = x[:, 1] * cy + x[:, 2] * cz
    return np.column_stack([x[:, 0], rho])


def measure(model: SquareFSI, points: int = 2001) -> SquareShape:
    """RT-DC's observables of the current state of a SquareFSI

    The projected outline of a cell that is convex in each cross-section
    and mirror symmetric in z is its section with the plane z = 0; the
    volume is integrated on the deformed cell.
    """
    import ngsolve as ng
    half = deformed_section(model, (1.0, 0.0), points)
    d = model.gf.components[2]
    jac = ng.Det(ng.Id(3) + ng.Grad(d))
    volume = model.multiplicity * ng.Integrate(
        jac, model.mesh, definedon=model.mesh.Materials("cell"), order=6)
    shape = shape_observables(half, model.scene.radius, volume=volume)
    rotational = shape_observables(half, model.scene.radius).volume
    diag = deformed_section(model, (2**-0.5, 2**-0.5), points)
    return SquareShape(shape=shape, volume_rotational=rotational,
                       diagonal=diag)


#: Offsets of the stress evaluation points into the fluid, relative to
#: the cell radius (a point near the curved boundary may fall in the
#: cell's elements; the next offset is tried there)
STRESS_OFFSETS = (1e-3, 3e-3, 1e-2)


@dataclass
class SquareSurfaceStresses(StressPeaks):
    """Fluid stresses on the surface of the cell in the square channel"""
    #: surface pressure -n.sigma.n and shear stress magnitude [Pa] at the
    #: points of one eighth of the reference sphere
    pressure: np.ndarray
    shear: np.ndarray
    #: current surface area per point, for the whole cell [µm²]
    weights: np.ndarray
    #: axial traction (sigma n)_x per point [Pa]
    traction_x: np.ndarray

    def axial_force(self) -> float:
        """Net axial force of the fluid on the whole cell [pN]"""
        return float(np.sum(self.traction_x * self.weights))


def surface_stresses(model: SquareFSI, n_theta: int = 80,
                     n_phi: int = 16) -> SquareSurfaceStresses:
    """Fluid stresses on the current surface of a solved SquareFSI

    Evaluated on the fluid side at a midpoint grid in the polar angle
    theta (from the front) and the azimuth phi in [0, 45 deg] of the
    reference sphere; the current normal is ``F^-T N`` normalised, the
    current area element ``J |F^-T N| dA``.
    """
    ng = model.ng
    r = model.scene.radius
    th = (np.arange(n_theta) + 0.5) * np.pi / n_theta
    ph = (np.arange(n_phi) + 0.5) * (np.pi / 4) / n_phi
    T, P = (a.reshape(-1) for a in np.meshgrid(th, ph, indexing="ij"))
    N = np.column_stack([np.cos(T), np.sin(T) * np.cos(P),
                         np.sin(T) * np.sin(P)])
    dA0 = r**2 * np.sin(T) * (np.pi / n_theta) * (np.pi / 4 / n_phi)
    u, p = model.gf.components[0], model.gf.components[1]
    F = ng.Id(3) + model.mesh_motion()[1]
    Finv = ng.Inv(F)
    gu = (ng.Grad(u) + model.speed() * ng.Grad(model.lift)) * Finv
    Du = 0.5 * (gu + gu.trans)
    eta = model.viscosity(2 * ng.InnerProduct(Du, Du))
    sigma = -p * ng.Id(3) + 2 * eta * Du
    fluid = ng.CF([1.0 if m == "fluid" else 0.0
                   for m in model.mesh.GetMaterials()])
    cf = ng.CF((sigma, Finv, ng.Det(F), fluid))
    vals = np.full((len(T), 20), np.nan)
    todo = np.ones(len(T), dtype=bool)
    for offset in STRESS_OFFSETS:
        X = N[todo] * r * (1 + offset)
        got = np.asarray(cf(model.mesh(X[:, 0], X[:, 1], X[:, 2])))
        got = got.reshape(len(X), 20)
        ok = got[:, 19] > 0.5
        idx = np.flatnonzero(todo)[ok]
        vals[idx] = got[ok]
        todo[idx] = False
        if not todo.any():
            break
    if todo.any():
        raise RuntimeError(f"{todo.sum()} surface points not found in the "
                           "fluid")
    sig = vals[:, :9].reshape(-1, 3, 3)
    finv = vals[:, 9:18].reshape(-1, 3, 3)
    jac = vals[:, 18]
    m = np.einsum("kji,kj->ki", finv, N)  # F^-T N
    scale = np.linalg.norm(m, axis=1)
    n = m / scale[:, None]
    sn = np.einsum("kij,kj->ki", sig, n)
    pn = np.einsum("ki,ki->k", sn, n)
    shear = np.linalg.norm(sn - pn[:, None] * n, axis=1)
    weights = model.multiplicity * jac * scale * dA0
    return SquareSurfaceStresses(pressure=-pn, shear=shear, weights=weights,
                                 traction_x=sn[:, 0])

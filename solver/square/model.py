"""The steady problem of a cell in the square channel (3D, NGSolve)

:class:`SquareFSI`: the formulation of the cylinder's model in Cartesian
coordinates on one symmetric part of the channel (:mod:`.mesh`), lab
frame (walls at rest), with the spaces of :mod:`.spaces` and the inflow
of :mod:`.inflow`. Internal units as in the solver: µm, ms, Pa.
"""
from __future__ import annotations

import logging
import os
import shutil

from ..core.mesh_motion import EXTENSION_VOLUME, EXTENSION_WEIGHT
from ..core.scene import Scene
from ..core.solid_law import elastic_stress
from ..core.steady_fsi import SteadyFSI, flow_units
from .duct_flow import developed_flow
from .inflow import set_inflow
from .mesh import (INTERFACE_MIRRORS, MIRROR_NORMALS, MULTIPLICITY, Domain,
                   MeshSpec3D, square_mesh)
from .spaces import (director_space, mirror_penalty, pressure_freedofs,
                     wall_slide_space)

logger = logging.getLogger(__name__)


#: Environment variable that turns :data:`REALCOMPILE` off ("0")
REALCOMPILE_ENV = "DCLAB_HYPERLUT_REALCOMPILE"

#: Compile the forms to machine code (NGSolve's ``realcompile``) when a
#: C++ compiler is on the PATH: the Jacobian's assembly takes 0.33 s
#: instead of 1.13 s (coarse seed, 7381 dofs), for 20-45 s of compiling
#: per model (measured); False (or ``$DCLAB_HYPERLUT_REALCOMPILE=0``, as
#: the test suite sets it: its coarse models assemble a few times each):
#: NGSolve's expression trees, the same forms
REALCOMPILE = (os.environ.get(REALCOMPILE_ENV, "1") != "0"
               and (shutil.which("c++") is not None
                    or shutil.which("g++") is not None))

#: Extra quadrature order of the fluid and cell forms (the cylinder's is 2)
BONUS_INTORDER = 2


#: Sparse direct solvers of the 3D systems, the first available one is
#: used: MKL Pardiso (PyPI ``mkl``, in the ``solver`` extra) factorises
#: the medium seed's Jacobian (19753 unknowns) in 0.76 s, UMFPACK in
#: 9.1 s (one thread, measured)
INVERSES = ("pardiso", "umfpack")

#: Newton's method has converged when the residual is below this fraction
#: of the problem's scale (:attr:`dclab_hyperlut.solver.core.steady_fsi.SteadyFSI.residual_floor`), the
#: stiff start's initial residual, even where it is not below 1e-11 of
#: the solve's own initial residual. MKL Pardiso's Newton directions
#: differ from UMFPACK's by 1e-7 (velocity) and 5e-4 (displacement,
#: relative) on this Jacobian (coarse, r = 9 um; pivots perturbed where
#: UMFPACK pivots), and the residual then wanders at 1e-8 to 1e-5 of the
#: scale where UMFPACK's converges quadratically; a continuation step
#: from a good predictor starts at 1e-4 of the scale or less, so that its
#: relative criterion asks for less than the floor (docs/solver-model.md, "The
#: residual floor")
RESIDUAL_FLOOR = 1e-6

#: Newton's method gives up after this many steps in a row damped to
#: 1/64 (:attr:`dclab_hyperlut.solver.core.steady_fsi.SteadyFSI.stagnation_limit`): on a fresh 3D
#: fluid mesh that folds as the state relaxes (the coarse seed cell
#: remeshed at 2.21 kPa) the residual crept from 1.2e-5 to 9.8e-6 in 12
#: such steps, then in 30 more of the pseudo-transient retry, while the
#: mesh's smallest Jacobian went below 0; at medium each step costs
#: 5-10 s, and the soft edge of the campaign's largest cells went to
#: these retries
STAGNATION_LIMIT = 3

#: The fluid mesh slides along the wall in the flow direction: the mesh
#: motion is ``d + w``, ``w`` an extra field whose only unknowns are the
#: axial displacements of the wall's nodes (:func:`wall_slide_space`),
#: moved by the mesh extension alone (the fluid's equations are tested
#: with ``v + e``, not with ``w``: the wall's shear force does not load
#: the mesh); eighth domain only
WALL_SLIP = True


#: Penalty of the director's diagonal mirror ``a . n = 0``, relative to
#: the director's stiffness ``B / l^2`` over a strip of one element's
#: width: the mirror's own penalty (1e8 mu / h, :data:`.spaces.MIRROR_PENALTY`)
#: is 1e9-1e10 times the director's stiffness, a condition number that
#: costs the linear solves their accuracy
DIRECTOR_MIRROR_PENALTY = 1e6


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

    The formulation of :class:`~dclab_hyperlut.solver.cylinder.model.AxisymmetricFSI` in Cartesian
    coordinates on one symmetric part of the channel (:mod:`.mesh`):
    P2/P1 Taylor-Hood fluid in the lab frame pulled back with
    ``F = I + grad d``, the mesh motion a barrier extension of the cell's
    displacement (sliding along the wall, :data:`WALL_SLIP`), an
    incompressible neo-Hookean (or Saint Venant-Kirchhoff) cell with a
    continuous P1 pressure, the cell speed
    U fixed by zero mean axial displacement of the cell. The diagonal
    mirror holds ``u . n = d . n = 0`` by penalties
    (:data:`MIRROR_PENALTY`). Without remeshing the fluid mesh tangles at
    large deformation; :mod:`dclab_hyperlut.solver.square.remesh` remeshes the fluid (the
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
        :mod:`dclab_hyperlut.solver.square.remesh`): the solid's deformation gradient from
        the stress-free state is then ``F F0``, ``F0 = (grad X)^-1``
    mesh
        The mesh (default: :func:`.mesh.square_mesh` of `spec`), e.g.
        a remeshed current configuration (:mod:`dclab_hyperlut.solver.square.remesh`)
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
        if scene.bending is not None:
            self.director = len(spaces)
            spaces.append(director_space(mesh, order))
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
        if self.director is not None and self.reference_map is None:
            # (a remeshing sets it for the state it transfers)
            self.set_director()

    def _build_forms(self):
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
        if self.director is not None:
            self._add_bending(a, d, trial[self.director],
                              test[self.director])
        self.a = a

    def _add_bending(self, a, d, director, test) -> None:
        """The surface's bending energy (:mod:`..core.surface_bending`)
        and the director's diagonal mirror (a penalty on its edge)"""
        ng = self.ng
        mesh = self.mesh
        a += ng.Variation(_compiled(self.bending_energy(d, director))
                          * ng.ds(definedon=mesh.Boundaries("interface"),
                                  bonus_intorder=BONUS_INTORDER))
        edge = INTERFACE_MIRRORS["mirror_d"]
        if edge in set(mesh.GetBBoundaries()):
            n = ng.CF(MIRROR_NORMALS["mirror_d"])
            bend = self.scene.bending
            # relative to the director's own stiffness over a strip of
            # the rim's element width
            h = self.spec.h_rim or self.spec.h_cell
            weight = (DIRECTOR_MIRROR_PENALTY * bend.stiffness(self._mu)
                      / bend.length**2 * h)
            # an integral over the edge (ds(element_vb=BBND) would
            # integrate over every surface element's edges)
            on_edge = ng.comp.DifferentialSymbol(ng.BBND)
            a += (weight * (director * n) * (test * n)
                  * on_edge(definedon=mesh.BBoundaries(edge)))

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
            from ..core.scene import Fluid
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



"""Steady monolithic fluid-structure model of a cell in a tube (NGSolve)

Axisymmetric, in the meridian half plane (z along x, r along y), on the
reference configuration (ALE):

- fluid: P2/P1 Taylor-Hood, lab frame (walls at rest, the cell moving at
  the unknown speed U), pulled back with ``F = I + grad d``; the
  displacement d lives on the whole mesh, its fluid part is a stiffened
  harmonic extension;
- cell: incompressible neo-Hookean (or linear elastic: Saint
  Venant-Kirchhoff, the linear law in the Green-Lagrange strain), total
  Lagrangian, mixed P2+bubble / discontinuous P1 (see
  :data:`SOLID_ELEMENT`), condensed element by element;
- U is a global unknown fixed by zero mean axial displacement of the
  cell, which makes the net axial force on the cell vanish;
- the fluid traction reaches the cell by testing the fluid equations
  with the displacement test function as well (variationally
  consistent, no interface stress recovery).

Internal units: µm, ms, Pa (velocities in µm/ms = mm/s, viscosities in
Pa ms = mPa s). The formulation is that of the feasibility prototype
(``../shared/notes/fem-feasibility.md``); its fluid mesh tangles at D of
about 0.03-0.05, which :mod:`.remesh` cures by remeshing (the model then
carries a reference map to the stress-free sphere).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import logging
import math
import time

import numpy as np

from .mesh import MeshSpec, axisymmetric_mesh
from .scene import Scene

#: Relative weight of the mesh-extension operator (against the shear
#: modulus times the channel radius); small enough not to change D
EXTENSION_WEIGHT = 1e-4

#: Mesh motion of the fluid: "harmonic" or "barrier"
EXTENSION = "barrier"

#: Weight of the volume term of the barrier extension
EXTENSION_VOLUME = 1.0

#: Mixed element of the cell: "P2+/P1disc" (displacement with cubic
#: bubbles, discontinuous linear pressure: the volume is kept element by
#: element) or "P2/P1" (Taylor-Hood: the volume only on average over the
#: pressure's hat functions, which let it oscillate between neighbouring
#: elements at the shoulder of a soft cell)
SOLID_ELEMENT = "P2+/P1disc"

#: With "P2+/P1disc" the bubbles and the pressure of each cell element are
#: eliminated element by element (static condensation); the incompressible
#: cell is then solved as nearly incompressible, with a bulk modulus of
#: this multiple of the shear modulus (relative volume error about the
#: solid pressure over it, below 1e-5). A scene's own bulk modulus wins.
PENALTY_BULK_RATIO = 1e5


logger = logging.getLogger(__name__)


class SolverError(RuntimeError):
    """The steady state was not found (see the message for why)"""


@dataclass
class NewtonReport:
    converged: bool
    iterations: int
    residual: float
    reason: str = ""


def flow_units(scene: Scene) -> dict:
    """Scene quantities in the solver's units (µm, ms, Pa)"""
    rc = scene.channel_radius
    q = scene.flow_rate * 1e6  # uL/s -> um^3/ms
    section = (math.pi * rc**2 if scene.geometry == "cylinder"
               else scene.channel_width**2)
    mean = q / section
    fl = scene.fluid
    if fl.model == "newtonian":
        consistency, n = fl.viscosity, 1.0  # [mPa s] = [Pa ms]
    else:
        # eta [Pa s] = m gamma[1/s]^(n-1) -> eta [Pa ms] = m 1e3^n g^(n-1)
        consistency, n = fl.m * 1e3**fl.n, fl.n
    return {"rc": rc, "q": q, "mean_speed": mean, "K": consistency, "n": n,
            "gamma_min": fl.shear_rate_min * 1e-3,
            "mu": scene.emodulus * 1e3 / 3,
            "rho": scene.density * 1e-6}


class AxisymmetricFSI:
    """The discrete steady problem of one scene; see the module docstring

    Parameters
    ----------
    scene
        Geometry "cylinder"
    spec
        Mesh sizes (default: the scene's resolution preset)
    """

    def __init__(self, scene: Scene, spec: MeshSpec | None = None,
                 interface=None, reference_map=None, mesh=None):
        import ngsolve as ng
        if scene.geometry != "cylinder":
            raise ValueError("AxisymmetricFSI needs geometry 'cylinder'")
        self.ng = ng
        self.scene = scene
        self.units = flow_units(scene)
        self.spec = spec or MeshSpec.from_preset(
            scene.channel_radius, scene.radius, scene.resolution)
        #: contour t -> (z, r) of this mesh's cell (None: the sphere)
        self.interface = interface
        self.mesh = (axisymmetric_mesh(self.spec, interface) if mesh is None
                     else mesh)
        mesh = self.mesh
        #: position of each point of the cell in the stress-free sphere
        #: (nodal P2 on the cell; None: the mesh is the stress-free state)
        self.reference_map = None
        if reference_map is not None:
            self.reference_map = reference_map(mesh)
        V = ng.VectorH1(mesh, order=2, definedon="fluid",
                        dirichletx="wall|inlet|interface",
                        dirichlety="wall|inlet|interface|axis|outlet")
        Pf = ng.H1(mesh, order=1, definedon="fluid")
        #: bubbles and cell pressure eliminated element by element
        self.condensed = SOLID_ELEMENT == "P2+/P1disc"
        D = ng.VectorH1(mesh, order=2, dirichletx="wall|inlet|outlet",
                        dirichlety="wall|inlet|outlet|axis")
        if self.condensed:
            # cubic bubbles in the cell only: in the fluid the velocity has
            # none, and the fluid's force on a mesh-motion bubble would load
            # the mesh extension
            for el in mesh.Elements(ng.VOL):
                if el.mat == "cell":
                    D.SetOrder(ng.NodeId(ng.ELEMENT, el.nr), 3)
            D.Update()
            Ps = ng.L2(mesh, order=1, definedon="cell")
        else:
            Ps = ng.H1(mesh, order=1, definedon="cell")
        N = ng.NumberSpace(mesh)
        self.X = ng.FESpace([V, Pf, D, Ps, N])
        self.gf = ng.GridFunction(self.X)
        self.lift = ng.GridFunction(V)  # e_z on the interface
        self.lift.Set(ng.CF((1, 0)), definedon=mesh.Boundaries("interface"))
        self._mu = ng.Parameter(self.units["mu"])
        self._power = ng.Parameter(1.0)  # 0: Newtonian at K, 1: power law
        self._p_out = ng.Parameter(0.0)  # outlet pressure [Pa], set_inflow
        self._build_forms()
        self.set_inflow()

    # --- forms ----------------------------------------------------------
    def viscosity(self, gamma2):
        """Effective viscosity [Pa ms] for squared shear rate [1/ms^2]"""
        ng = self.ng
        u = self.units
        n_eff = 1 + self._power * (u["n"] - 1)
        return u["K"] * (gamma2 + u["gamma_min"]**2)**((n_eff - 1) / 2)

    def fluid_rates(self, u, d, U):
        """The fluid's kinematics in the current configuration

        Parameters
        ----------
        u, d, U
            Velocity without the cell's part (``U * lift``), mesh
            displacement and cell speed: trial functions or a solution

        Returns
        -------
        gu, Du, Dtt, eta
            Velocity gradient and rate of strain in the meridian plane,
            hoop rate of strain [1/ms] and effective viscosity [Pa ms]
        """
        ng = self.ng
        R = ng.y
        gu = (ng.Grad(u) + U * ng.Grad(self.lift)) * ng.Inv(
            ng.Id(2) + ng.Grad(d))
        Du = 0.5 * (gu + gu.trans)
        Dtt = (u[1] + U * self.lift[1]) / (R * (1 + d[1] / R))
        gamma2 = 2 * (ng.InnerProduct(Du, Du) + Dtt * Dtt)
        return gu, Du, Dtt, self.viscosity(gamma2)

    def _build_forms(self):
        ng = self.ng
        mesh = self.mesh
        sc = self.scene
        (u, p, d, ps, U), (v, q, e, qs, W) = self.X.TnT()
        R = ng.y
        F = ng.Id(2) + ng.Grad(d)
        Ftt = 1 + d[1] / R
        J = ng.Det(F) * Ftt
        Finv = ng.Inv(F)
        uu = u + U * self.lift
        gu, Du, Dtt, eta = self.fluid_rates(u, d, U)
        w = v + e
        gw = (ng.Grad(v) + ng.Grad(e)) * Finv
        wtt = w[1] / (R * Ftt)
        divu = ng.Trace(gu) + Dtt
        fluid = (2 * eta * (ng.InnerProduct(Du, gw) + Dtt * wtt)
                 - p * (ng.Trace(gw) + wtt) - q * divu) * J * R
        if sc.inertia:
            rel = uu - U * ng.CF((1, 0))  # velocity relative to the cell
            fluid += self.units["rho"] * ng.InnerProduct(gu * rel, w) * J * R
        mu = self._mu
        # the stress-free sphere X relative to this mesh: F0 = dX^-1/dx
        if self.reference_map is not None:
            Xm = self.reference_map
            F0 = ng.Inv(ng.Grad(Xm))
            F0tt = R / Xm[1]
        else:
            F0, F0tt = ng.Id(2), ng.CF(1)
        J0 = ng.Det(F0) * F0tt
        Ft = F * F0  # deformation gradient from the stress-free sphere
        Fttt = Ftt * F0tt
        Jt = ng.Det(Ft) * Fttt
        Ftinv = ng.Inv(Ft)
        if sc.material == "neo-hookean":
            P = mu * (Ft - Ftinv.trans) + ps * Jt * Ftinv.trans
            Ptt = mu * (Fttt - 1 / Fttt) + ps * Jt / Fttt
        else:
            # linear elastic law in the Green-Lagrange strain (Saint
            # Venant-Kirchhoff): the small-strain law to first order, with
            # the pressure geometrically exact, so that the ambient fluid
            # pressure (arbitrary level) causes no spurious strain
            E2 = 0.5 * (Ft.trans * Ft - ng.Id(2))
            P = 2 * mu * Ft * E2 + ps * Jt * Ftinv.trans
            Ptt = mu * Fttt * (Fttt * Fttt - 1) + ps * Jt / Fttt
        vol = Jt - 1
        if sc.bulk_modulus:
            vol = vol - ps / (sc.bulk_modulus * 1e3)
        elif self.condensed:
            vol = vol - ps / (PENALTY_BULK_RATIO * mu)
        # pulled back from the sphere: dX_r-weighted = R dx / J0
        solid = (ng.InnerProduct(P * F0.trans, ng.Grad(e))
                 + Ptt * F0tt * e[1] / R + qs * vol) * R / J0
        h = ng.specialcf.mesh_size
        weight = EXTENSION_WEIGHT * mu * self.units["rc"] \
            * (self.spec.h_cell / h)**2
        if EXTENSION == "harmonic":
            ext = weight * ng.InnerProduct(ng.Grad(d), ng.Grad(e))
            ext = ext.Compile()
        fluid, solid = fluid.Compile(), solid.Compile()
        a = ng.BilinearForm(self.X, condense=self.condensed)
        a += fluid * ng.dx(definedon=mesh.Materials("fluid"),
                           bonus_intorder=2)
        if EXTENSION == "harmonic":
            a += ext * ng.dx(definedon=mesh.Materials("fluid"))
        else:
            # a barrier against inversion: distortion |F|^2/J (Winslow)
            # and volume change J - 1 - log J, both infinite at J = 0
            Fm = ng.Id(2) + ng.Grad(d)
            Jm = ng.Det(Fm)
            energy = 0.5 * weight * (ng.InnerProduct(Fm, Fm) / Jm - 2
                                     + EXTENSION_VOLUME * (Jm - 1 - ng.log(Jm)))
            a += ng.Variation(energy.Compile()
                              * ng.dx(definedon=mesh.Materials("fluid")))
        a += solid * ng.dx(definedon=mesh.Materials("cell"),
                           bonus_intorder=2)
        a += W * d[0] * R * ng.dx(definedon=mesh.Materials("cell"))
        # traction -p_out n on the outlet (n = e_z, no mesh motion there)
        a += self._p_out * v[0] * R * ng.ds(definedon=mesh.Boundaries(
            "outlet"))
        self.a = a

    def set_inflow(self):
        """Developed power-law tube profile at the inlet (lab frame)"""
        ng = self.ng
        un = self.units
        n = un["n"] if self._power.Get() > 0 else 1.0
        umax = un["mean_speed"] * (3 * n + 1) / (n + 1)
        prof = umax * (1 - (ng.y / un["rc"])**((n + 1) / n))
        self.gf.components[0].Set(ng.CF((prof, 0)),
                                  definedon=self.mesh.Boundaries("inlet"))
        # outlet pressure: minus the developed flow's pressure drop from
        # the cell (z = 0) to the outlet, so that the pressure at the cell
        # is about zero instead of several kPa (the level is arbitrary,
        # but the cell's pressure multiplier would carry it: ill-conditioned
        # solid equations, and transfer errors amplified at remeshing)
        K = un["K"]
        tau_wall = K * ((3 * n + 1) / n * un["mean_speed"] / un["rc"])**n
        self._p_out.Set(-2 * tau_wall * self.spec.half_length / un["rc"])

    # --- solve ----------------------------------------------------------
    def newton(self, tol: float = 1e-9, maxit: int = 25,
               rtol: float = 1e-11, freedofs=None,
               shift=None, patience: int | None = None) -> NewtonReport:
        """Newton's method with UMFPACK; converged when the update is
        below `tol` relative to the solution, or the residual (free
        degrees of freedom) dropped below `rtol` times its initial value;
        `shift` (a vector) is subtracted from the residual (homotopy);
        with `patience`, Newton gives up when the residual is still above
        1e-3 of its initial value after that many steps (a step from
        within the basin of the solution converges quadratically)
        """
        ng = self.ng
        vec = self.gf.vec
        res = vec.CreateVector()
        du = vec.CreateVector()
        free = self.X.FreeDofs() if freedofs is None else freedofs
        proj = ng.Projector(free, True)
        r0 = None

        def residual() -> float:
            self.a.Apply(vec, res)
            if shift is not None:
                res.data -= shift
            res.data = proj * res  # Dirichlet rows are not equations
            return ng.Norm(res)

        for it in range(1, maxit + 1):
            rnorm = residual()
            if r0 is None:
                r0 = max(rnorm, 1e-300)
            elif rnorm < rtol * r0:
                return NewtonReport(True, it - 1, rnorm / r0)
            elif patience is not None and it > patience and rnorm > 1e-3 * r0:
                return NewtonReport(False, it - 1, rnorm / r0,
                                    f"Newton too slow (residual "
                                    f"{rnorm / r0:.1e} after {it - 1} steps)")
            self.a.AssembleLinearization(vec)
            self._solve_linearization(free, res, du)
            vec.data -= du
            # backtracking: halve the step while the residual explodes or
            # the fluid mesh inverts (the barrier is infinite only at the
            # points where it is integrated)
            lam = 1.0
            while lam > 1 / 64:
                trial = residual()
                if (math.isfinite(trial) and trial < 10 * rnorm
                        and self.min_jacobian() > 0):
                    break
                lam /= 2
                vec.data += lam * du
            du.data *= lam
            step = ng.Norm(du) / max(ng.Norm(vec), 1e-300)
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("  Newton %d: residual %.3e, step %.3e, "
                             "damping %g, min J %.3f", it, rnorm / r0, step,
                             lam, self.min_jacobian())
            if not math.isfinite(step):
                return NewtonReport(False, it, float("nan"), "NaN in Newton")
            if it > 3 and rnorm > 1e3 * r0:
                return NewtonReport(False, it, rnorm / r0, "Newton diverges")
            if step < tol:
                return NewtonReport(True, it, residual() / r0)
        last = residual() / r0
        if last < rtol:
            return NewtonReport(True, maxit, last)
        return NewtonReport(False, maxit, last,
                            f"no convergence in {maxit} Newton steps")

    def _solve_linearization(self, free, res, du) -> None:
        """du = J^-1 res on the free dofs (res: residual, zero elsewhere)"""
        ng = self.ng
        if not self.condensed:
            inv = self.a.mat.Inverse(free, inverse="umfpack")
            du.data = inv * res
            return
        coupling = ng.BitArray(self.X.FreeDofs(coupling=True))
        coupling &= free
        inv = self.a.mat.Inverse(coupling, inverse="umfpack")
        rhs = res.CreateVector()
        rhs.data = res
        rhs.data += self.a.harmonic_extension_trans * rhs
        du.data = inv * rhs
        du.data += self.a.harmonic_extension * du
        du.data += self.a.inner_solve * rhs
        du.data = ng.Projector(free, True) * du

    def flow_dofs(self):
        """Free degrees of freedom of the flow (u, p) alone"""
        free = self.ng.BitArray(self.X.FreeDofs())
        start = self.X.components[0].ndof + self.X.components[1].ndof
        for i in range(start, self.X.ndof):
            free[i] = False
        return free

    def set_emodulus(self, emodulus: float) -> None:
        """Young's modulus [kPa] of the next solve"""
        self._mu.Set(emodulus * 1e3 / 3)

    def speed(self) -> float:
        """Cell speed U [µm/ms = mm/s] in the lab frame"""
        return float(self.gf.components[4].vec[0])

    def mesh_quality(self) -> dict:
        """Distortion of the mesh motion ``I + grad d`` since the last mesh

        Returns
        -------
        quality
            ``{"fluid": (min J, max |F|^2 / 2J), "cell": (...)}`` at
            quadrature points; |F|^2 / 2J is 1 for a similarity and
            grows with the shear and stretch of the elements
        """
        ng = self.ng
        d = self.gf.components[2]
        F = ng.Id(2) + ng.Grad(d)
        J = ng.Det(F)
        pts = self.mesh.MapToAllElements(
            ng.IntegrationRule(ng.TRIG, 4), ng.VOL)
        mats = self.mesh.GetMaterials()
        out = {}
        for name in ("fluid", "cell"):
            mask = ng.CF([1.0 if m == name else 0.0 for m in mats])
            vals = np.asarray(ng.CF((J, ng.InnerProduct(F, F) / (2 * J),
                                     mask))(pts)).reshape(-1, 3)
            vals = vals[vals[:, 2] > 0.5]
            out[name] = (float(vals[:, 0].min()), float(vals[:, 1].max()))
        return out

    def min_jacobian(self) -> float:
        """Smallest det(grad x) of the fluid mesh motion (quadrature points)
        """
        ng = self.ng
        d = self.gf.components[2]
        J = ng.Det(ng.Id(2) + ng.Grad(d))
        pts = self.mesh.MapToAllElements(
            ng.IntegrationRule(ng.TRIG, 4), ng.VOL)
        vals = J(pts)
        return float(np.min(vals))

"""What the steady fluid-structure models share (NGSolve)

The discrete problems of :mod:`dclab_hyperlut.solver.cylinder.model` (cylinder, meridian plane) and
:mod:`dclab_hyperlut.solver.square.model` (square channel, 3D) have the same unknowns, in this order:
fluid velocity (without the cell's part), fluid pressure, displacement
(cell and mesh motion), cell pressure, cell speed U. This module holds
their solver: Newton's method with backtracking against an inverted
mesh, the linear solves (with static condensation when the cell's
element is condensed), the fluid's viscosity law and the mesh quality.
"""
from __future__ import annotations

import logging

import numpy as np

from .linear_algebra import bit_mask, sparse_inverse
from .newton import NewtonReport, newton
from .scene import Scene
from .surface_bending import (deformed_normal, identity_map,
                              surface_bending_energy)

logger = logging.getLogger(__name__)


#: Newton steps of the flow-only solve around a fixed shape
#: (:meth:`SteadyFSI.solve_flow`), and of its Stokes start (linear: one
#: step, the others only if round-off leaves it short of the tolerance)
FLOW_MAXIT = 30
STOKES_MAXIT = 3


def flow_units(scene: Scene) -> dict:
    """Scene quantities in the solver's units (µm, ms, Pa)"""
    rc = scene.channel_radius
    q = scene.flow_rate * 1e6  # uL/s -> um^3/ms
    mean = q / scene.cross_section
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


class SteadyFSI:
    """Base of the steady models; subclasses build :attr:`X`, :attr:`gf`,
    :attr:`a`, :attr:`units`, :attr:`_mu`, :attr:`_power`, :attr:`mesh`
    and set :attr:`condensed`"""

    condensed = False
    #: the problem's residual scale: the initial residual of the first
    #: Newton solve (the stiff start's, for the continuation), kept by a
    #: remeshed model
    residual_scale: float | None = None
    #: Newton's method has also converged when the residual is below
    #: this fraction of :attr:`residual_scale` (0: only relative to the
    #: solve's own initial residual, see :meth:`newton`)
    residual_floor: float = 0.0
    #: Newton's method gives up after this many steps in a row whose
    #: line search ended at its smallest damping (0: never, see
    #: :meth:`newton`)
    stagnation_limit: int = 0

    #: Sparse direct solvers, the first available one is used
    inverses: tuple[str, ...] = ("umfpack",)
    #: index of the cell surface's director among the components (None:
    #: no bending stiffness, :mod:`.surface_bending`)
    director: int | None = None
    #: the meridian plane of an axisymmetric problem
    axisymmetric = False

    # --- the surface's bending stiffness ----------------------------------
    def stress_free_position(self):
        """The stress-free position of the mesh's points: the reference
        map, or on the first mesh the identity"""
        if self.reference_map is not None:
            return self.reference_map
        if getattr(self, "_identity", None) is None:
            self._identity = identity_map(self.mesh)
        return self._identity

    def bending_energy(self, d, director):
        """The bending energy per area of the interface
        (:func:`.surface_bending.surface_bending_energy`)"""
        return surface_bending_energy(self.scene.bending, self._mu, d,
                                      director, self.stress_free_position(),
                                      self.axisymmetric)

    def set_director(self) -> None:
        """The director that minimises the bending energy at the current
        displacement (from the deformed normal; Newton's method on the
        director's dofs alone, which leaves the problem's residual scale
        to the stiff start)"""
        ng = self.ng
        self.gf.components[self.director].Set(
            deformed_normal(self.gf.components[2],
                            self.stress_free_position(), self.mesh.dim),
            definedon=self.mesh.Boundaries("interface"))
        first = sum(self.X.components[k].ndof for k in range(self.director))
        own = ng.BitArray(self.X.ndof)
        own.Clear()
        for k in range(first, first + self.X.components[self.director].ndof):
            own[k] = True
        own &= self.free_dofs()
        scale = self.residual_scale
        rep = self.newton(freedofs=own, maxit=10)
        self.residual_scale = scale
        if not rep.converged:
            raise RuntimeError(f"The surface's director did not converge: "
                               f"{rep.reason}")

    def pseudo_time_term(self, d, e, weight=1.0):
        """The pseudo-time shift ``tau mu / r^2 (d, e)`` on the cell

        Its parameter :attr:`_pseudo_time` (tau) is zero except while
        :meth:`newton` assembles a Jacobian with ``pseudo_time``: the
        linear solves are then those of an implicit Euler step of a
        damped solid (pseudo-transient continuation), while the residual,
        and so the steady state, is unchanged.

        Parameters
        ----------
        d, e
            Displacement trial and test function
        weight
            Integration weight (the radius R in the meridian plane)
        """
        self._pseudo_time = self.ng.Parameter(0.0)
        return (self._pseudo_time * self._mu / self.scene.radius**2
                * self.ng.InnerProduct(d, e) * weight)

    def viscosity(self, gamma2):
        """Effective viscosity [Pa ms] for squared shear rate [1/ms^2]"""
        u = self.units
        n_eff = 1 + self._power * (u["n"] - 1)
        return u["K"] * (gamma2 + u["gamma_min"]**2)**((n_eff - 1) / 2)


    # --- solve ----------------------------------------------------------
    def newton(self, tol: float = 1e-9, maxit: int = 25,
               rtol: float = 1e-11, freedofs=None,
               shift=None, patience: int | None = None,
               pseudo_time: float = 0.0) -> NewtonReport:
        """Newton's method from the current state (see
        :func:`.newton.newton`)"""
        return newton(self, tol=tol, maxit=maxit, rtol=rtol,
                      freedofs=freedofs, shift=shift, patience=patience,
                      pseudo_time=pseudo_time)

    def _factorised(self, free):
        """The solve ``du = J^-1 res`` on the free dofs with the Jacobian
        just assembled (res: residual, zero elsewhere), as a function of
        (res, du) that can be called again until the next assembly"""
        ng = self.ng
        if not self.condensed:
            inv = sparse_inverse(self.a.mat, free, self.inverses)

            def solve(res, du):
                du.data = inv * res
            return solve
        coupling = ng.BitArray(self.X.FreeDofs(coupling=True))
        coupling &= free
        inv = sparse_inverse(self.a.mat, coupling, self.inverses)
        ext, ext_t = self.a.harmonic_extension, self.a.harmonic_extension_trans
        inner = self.a.inner_solve
        proj = ng.Projector(free, True)
        rhs = self.gf.vec.CreateVector()

        def solve(res, du):
            rhs.data = res
            rhs.data += ext_t * rhs
            du.data = inv * rhs
            du.data += ext * du
            du.data += inner * rhs
            du.data = proj * du
        return solve

    def flow_dofs(self):
        """Free degrees of freedom of the flow (u, p) alone"""
        free = self.ng.BitArray(self.free_dofs())
        start = self.X.components[0].ndof + self.X.components[1].ndof
        for i in range(start, self.X.ndof):
            free[i] = False
        return free

    def _stokes_first(self, **newton_options) -> NewtonReport | None:
        """For a power law: one Newton solve with the power off (Stokes
        flow at the power law's consistency), the scene's boundary data
        kept (the power law's developed inflow and outlet pressure:
        Stokes' own would have to be undone by the power law's Newton
        steps); the power restored. Its report; None for other fluids"""
        power = self._power.Get()
        if not (power > 0 and self.scene.fluid.model == "power-law"):
            return None
        self._power.Set(0.0)
        try:
            return self.newton(**newton_options)
        finally:
            self._power.Set(power)

    def solve_flow(self, maxit: int = FLOW_MAXIT) -> NewtonReport:
        """Solve the flow (u, p) around the current, fixed shape

        For a power law: Stokes flow at the power law's consistency first
        (one linear solve, whatever the flow before, the scene's boundary
        data kept), then Newton's method for the power law from it: from
        the flow carried over to a new mesh Newton's method for the power
        law converges linearly (13-26 steps at the medium preset), from
        the Stokes flow in 6-8 (``tests/test_solver_axisym.py::
        test_flow_solve_from_stokes_reaches_the_same_flow_in_fewer_steps``).

        Parameters
        ----------
        maxit
            Newton steps of the power-law solve

        Returns
        -------
        report
            Newton's report of the last solve; the cell's unknowns and
            the cell speed are unchanged
        """
        flow = self.flow_dofs()
        self._stokes_first(maxit=STOKES_MAXIT, freedofs=flow)
        return self.newton(maxit=maxit, freedofs=flow)

    def stiff_start(self, emodulus: float = 1000.0) -> NewtonReport:
        """Solve the nearly rigid cell, the start of every continuation

        First with a Newtonian fluid at the power law's consistency
        (Stokes flow past a nearly rigid cell: one Newton step) with the
        scene's boundary data, then, from that flow, with the scene's
        power law (medium, r = 3.09 and 9.6 um: 6 power-law Newton steps;
        16 and 11 from Stokes' own inflow and outlet pressure).

        Parameters
        ----------
        emodulus
            Young's modulus [kPa] of the nearly rigid cell

        Returns
        -------
        report
            Newton's report of the last solve; the model holds its state
        """
        self.set_emodulus(emodulus)
        self._power.Set(1.0)
        self.set_inflow()
        first = self._stokes_first()
        if first is None:
            return self.newton()
        if not first.converged:
            return first
        return self.newton(maxit=40)  # from the Newtonian flow

    def set_emodulus(self, emodulus: float) -> None:
        """Young's modulus [kPa] of the next solve"""
        self._mu.Set(emodulus * 1e3 / 3)

    def speed(self) -> float:
        """Cell speed U [µm/ms = mm/s] in the lab frame"""
        return float(self.gf.components[4].vec[0])

    def _points(self):
        """Quadrature points of all volume elements"""
        ng = self.ng
        kind = ng.TRIG if self.mesh.dim == 2 else ng.TET
        return self.mesh.MapToAllElements(ng.IntegrationRule(kind, 4),
                                          ng.VOL)

    def mesh_motion(self):
        """The mesh motion of the current state, the displacement from
        this mesh's points (on the cell the cell's displacement), and its
        gradient (CoefficientFunctions)"""
        d = self.gf.components[2]
        return d, self.ng.Grad(d)

    def mesh_quality(self) -> dict:
        """Distortion of the mesh motion ``I + grad d`` since the last mesh

        Returns
        -------
        quality
            ``{"fluid": (min J, max |F|^2 / (dim J^(2/dim))), "cell":
            (...)}`` at quadrature points; the distortion is 1 for a
            similarity and grows with the shear and stretch of the
            elements
        """
        ng = self.ng
        dim = self.mesh.dim
        F = ng.Id(dim) + self.mesh_motion()[1]
        J = ng.Det(F)
        pts = self._points()
        mats = self.mesh.GetMaterials()
        out = {}
        for name in ("fluid", "cell"):
            mask = ng.CF([1.0 if m == name else 0.0 for m in mats])
            distortion = ng.InnerProduct(F, F) / (dim * J**(2 / dim))
            vals = np.asarray(ng.CF((J, distortion,
                                     mask))(pts)).reshape(-1, 3)
            vals = vals[vals[:, 2] > 0.5]
            out[name] = (float(vals[:, 0].min()), float(vals[:, 1].max()))
        return out

    def free_dofs(self):
        """The degrees of freedom Newton's method solves for (BitArray)"""
        return self.X.FreeDofs()

    def linearization_error(self, eps: float = 1e-5, seed: int = 0
                            ) -> dict[str, float]:
        """The assembled Jacobian against central differences of the
        residual, at the current state (which it leaves unchanged)

        Along a random direction v on the free dofs, each field scaled
        by the largest magnitude of its part of the state:
        ``|(R(u + eps v) - R(u - eps v)) / (2 eps) - J v| / |J v|``
        on the free rows, overall and per field (the truncation error
        is O(eps^2), the rounding O(1e-16 / eps)). A condensed model's
        matrix is the Schur complement on the coupling dofs: v is drawn
        on those and extended harmonically into the condensed ones,
        where J v is then zero.

        Returns
        -------
        errors
            ``"all"`` and ``"field <k>"`` (the space's components) [-]
        """
        vec = self.gf.vec
        free = bit_mask(self.free_dofs())
        drawn = free
        if self.condensed:
            drawn = free & bit_mask(self.X.FreeDofs(True))
        u0 = vec.FV().NumPy().copy()
        sizes = [len(c.vec) for c in self.gf.components]
        starts = np.cumsum([0] + sizes)
        scale = np.concatenate([
            np.full(n, max(np.max(np.abs(u0[a:a + n]), initial=0.0), 1e-12))
            for a, n in zip(starts, sizes)])
        v, jv, rp, rm = (vec.CreateVector() for _ in range(4))
        v.FV().NumPy()[:] = np.random.default_rng(seed).standard_normal(
            len(u0)) * scale * drawn
        try:
            self.a.AssembleLinearization(vec)
            jv.data = self.a.mat * v
            if self.condensed:
                v.data += self.a.harmonic_extension * v
                jv.FV().NumPy()[~drawn] = 0.0
            direction = v.FV().NumPy().copy()
            vec.FV().NumPy()[:] = u0 + eps * direction
            self.a.Apply(vec, rp)
            vec.FV().NumPy()[:] = u0 - eps * direction
            self.a.Apply(vec, rm)
        finally:
            vec.FV().NumPy()[:] = u0
        exact = jv.FV().NumPy()
        diff = (rp.FV().NumPy() - rm.FV().NumPy()) / (2 * eps) - exact

        def rel(mask):
            norm = np.linalg.norm(exact[mask])
            return float(np.linalg.norm(diff[mask]) / norm) if norm else 0.0
        errors = {"all": rel(free)}
        for k, (a, n) in enumerate(zip(starts, sizes)):
            block = np.zeros(len(u0), dtype=bool)
            block[a:a + n] = True
            errors[f"field {k}"] = rel(free & block)
        return errors

    def min_jacobian(self) -> float:
        """Smallest det(grad x) of the fluid mesh motion (quadrature points)
        """
        ng = self.ng
        J = ng.Det(ng.Id(self.mesh.dim) + self.mesh_motion()[1])
        vals = J(self._points())
        return float(np.min(vals))

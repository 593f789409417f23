"""Steady monolithic fluid-structure model of a cell in a tube (NGSolve)

Axisymmetric, in the meridian half plane (z along x, r along y), on the
reference configuration (ALE):

- fluid: P2/P1 Taylor-Hood, lab frame (walls at rest, the cell moving at
  the unknown speed U), pulled back with ``F = I + grad d``; the
  displacement d lives on the whole mesh, its fluid part is a stiffened
  harmonic extension;
- cell: incompressible, neo-Hookean or linear elastic (Hooke's law in
  the Euler-Almansi strain, or Saint Venant-Kirchhoff; see
  :mod:`dclab_hyperlut.solver.core.solid_law`), total Lagrangian, mixed P2+bubble / discontinuous
  P1 (see :data:`SOLID_ELEMENT`), condensed element by element;
- U is a global unknown fixed by zero mean axial displacement of the
  cell, which makes the net axial force on the cell vanish;
- the fluid traction reaches the cell by testing the fluid equations
  with the displacement test function as well (variationally
  consistent, no interface stress recovery).

Internal units: µm, ms, Pa (velocities in µm/ms = mm/s, viscosities in
Pa ms = mPa s). The formulation is that of the feasibility prototype
(``../shared/notes/fem-feasibility.md``); its fluid mesh tangles at D of
about 0.03-0.05, which :mod:`.remesh_whole` cures by remeshing (the model then
carries a reference map to the stress-free sphere).
"""
from __future__ import annotations

import logging

from ..core.mesh_motion import EXTENSION_VOLUME, EXTENSION_WEIGHT
from ..core.scene import Scene
from ..core.solid_law import elastic_stress
from ..core.steady_fsi import SteadyFSI, flow_units
from .mesh import MeshSpec, axisymmetric_mesh

#: Mesh motion of the fluid: "harmonic" or "barrier"
EXTENSION = "barrier"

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


class AxisymmetricFSI(SteadyFSI):
    """The discrete steady problem of one scene; see the module docstring

    Parameters
    ----------
    scene
        Geometry "cylinder"
    spec
        Mesh sizes (default: the scene's resolution preset)
    """

    axisymmetric = True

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
        spaces = [V, Pf, D, Ps, N]
        if scene.bending is not None:
            # the surface's director (:mod:`..core.surface_bending`); its
            # radial part vanishes on the axis by the hoop curvature's
            # 1 / r, without a boundary condition
            self.director = len(spaces)
            spaces.append(ng.VectorH1(mesh, order=2,
                                      definedon=mesh.Boundaries("interface")))
        self.X = ng.FESpace(spaces)
        self.gf = ng.GridFunction(self.X)
        self.lift = ng.GridFunction(V)  # e_z on the interface
        self.lift.Set(ng.CF((1, 0)), definedon=mesh.Boundaries("interface"))
        self._mu = ng.Parameter(self.units["mu"])
        self._power = ng.Parameter(1.0)  # 0: Newtonian at K, 1: power law
        self._p_out = ng.Parameter(0.0)  # outlet pressure [Pa], set_inflow
        self._build_forms()
        self.set_inflow()
        if self.director is not None and self.reference_map is None:
            # (a remeshing sets it for the state it transfers)
            self.set_director()

    # --- forms ----------------------------------------------------------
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

    def reference_gradient(self):
        """The stress-free sphere relative to this mesh

        Returns
        -------
        F0, F0tt
            ``(dX/dx)^-1`` in the meridian plane and the hoop ratio
            ``R / X_r`` (identity and 1 when the mesh is the stress-free
            state): the cell's deformation gradient from the sphere is
            ``(I + grad d) F0`` and ``(1 + d_r / R) F0tt``
        """
        ng = self.ng
        if self.reference_map is None:
            return ng.Id(2), ng.CF(1)
        Xm = self.reference_map
        return ng.Inv(ng.Grad(Xm)), ng.y / Xm[1]

    def _build_forms(self):
        ng = self.ng
        mesh = self.mesh
        sc = self.scene
        trial, test = self.X.TnT()
        (u, p, d, ps, U), (v, q, e, qs, W) = trial[:5], test[:5]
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
        F0, F0tt = self.reference_gradient()
        J0 = ng.Det(F0) * F0tt
        Ft = F * F0  # deformation gradient from the stress-free sphere
        Fttt = Ftt * F0tt
        Jt = ng.Det(Ft) * Fttt
        Ftinv = ng.Inv(Ft)
        P = (elastic_stress(sc.material, mu, Ft, Ftinv, Jt, ng.Id(2))
             + ps * Jt * Ftinv.trans)
        Ptt = (elastic_stress(sc.material, mu, Fttt, 1 / Fttt, Jt, 1)
               + ps * Jt / Fttt)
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
        a += self.pseudo_time_term(d, e, R) * ng.dx(
            definedon=mesh.Materials("cell"))
        # traction -p_out n on the outlet (n = e_z, no mesh motion there)
        a += self._p_out * v[0] * R * ng.ds(definedon=mesh.Boundaries(
            "outlet"))
        if self.director is not None:
            a += ng.Variation(
                self.bending_energy(d, trial[self.director]).Compile()
                * ng.ds(definedon=mesh.Boundaries("interface"),
                        bonus_intorder=2))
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

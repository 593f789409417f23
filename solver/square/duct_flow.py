"""Fully developed flow in a square duct: the channel flow without a cell

The undisturbed flow of the square channel is unidirectional, ``w(y, z)``
along the channel, and solves the cross-section problem

    -div(eta(|grad w|) grad w) = G  in the square,  w = 0 on the walls,

for the pressure gradient ``G = -dp/dx`` that carries the flow rate Q.

- Newtonian fluid: the series solution (Boussinesq; White, *Viscous
  Fluid Flow*, eq. 3-48), :func:`newtonian_velocity`,
  :func:`newtonian_flow_coefficient` (``Q = c W^4 G / eta``, c =
  0.0351443);
- power law (regularised as in :class:`~dclab_hyperlut.solver.core.scene.Fluid`): finite elements
  on one eighth of the cross-section (``0 <= z <= y <= W/2``; the mirror
  lines are natural boundaries of the scalar problem), Newton's method
  for ``w`` and a secant iteration on ``log G`` (``Q ~ G^(1/n)`` for the
  pure power law), :func:`developed_flow`.

Internal units as in the solver: µm, ms, Pa (``w`` in µm/ms = mm/s,
``G`` in Pa/µm, viscosities in Pa ms = mPa s).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
import numpy.typing as npt

from ..core.scene import Scene

#: Terms of the Newtonian series (odd indices 1, 3, ..., 2 TERMS - 1);
#: the flow rate's series converges like i^-5, the velocity's like i^-3
SERIES_TERMS = 200

#: Cross-section mesh size, as a fraction of the half width W/2, and the
#: polynomial order of ``w``
SECTION_MESH_SIZE = 0.05
SECTION_ORDER = 3


def newtonian_flow_coefficient(terms: int = SERIES_TERMS) -> float:
    """c in ``Q = c W^4 G / eta`` for a square duct of width W

    Returns
    -------
    c
        0.0351443... [-]
    """
    i = np.arange(1, 2 * terms, 2, dtype=float)
    s = np.sum(np.tanh(i * np.pi / 2) / i**5)
    # rectangle of half widths a = b = W/2: Q = 4/3 a^4 G/eta (1 - 192/pi^5 s)
    return 4 / 3 * (1 - 192 / np.pi**5 * s) / 16


def newtonian_velocity(y: npt.ArrayLike, z: npt.ArrayLike, width: float,
                       pressure_gradient: float, viscosity: float,
                       terms: int = SERIES_TERMS) -> npt.NDArray:
    """Axial velocity of developed Newtonian flow in a square duct

    Parameters
    ----------
    y, z
        Cross-section coordinates, the duct's axis at 0 [µm]
    width
        Channel width W [µm]
    pressure_gradient
        G = -dp/dx [Pa/µm]
    viscosity
        Viscosity [Pa ms]

    Returns
    -------
    w
        Velocity [µm/ms], zero outside the duct
    """
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    a = width / 2
    w = np.zeros(np.broadcast(y, z).shape)
    for i in range(1, 2 * terms, 2):
        k = i * np.pi / (2 * a)
        # cosh(k z) / cosh(k a) without overflow
        ratio = np.exp(k * (np.abs(z) - a)) * (1 + np.exp(-2 * k * np.abs(z))) \
            / (1 + np.exp(-2 * k * a))
        w += (-1)**((i - 1) // 2) * (1 - ratio) * np.cos(k * y) / i**3
    w *= 16 * a**2 * pressure_gradient / (viscosity * np.pi**3)
    inside = (np.abs(y) <= a) & (np.abs(z) <= a)
    return np.where(inside, w, 0.0)


@dataclass
class DevelopedFlow:
    """The developed flow of a scene's fluid in the square duct

    Attributes
    ----------
    width
        Channel width W [µm]
    flow_rate
        Flow rate of the solution [µm³/ms] (the scene's, to `rtol`)
    pressure_gradient
        G = -dp/dx [Pa/µm]
    max_speed
        Centre-line velocity [µm/ms]
    iterations
        Secant iterations on G (0 for the Newtonian series)
    section
        The cross-section solution (NGSolve GridFunction on one eighth,
        ``0 <= z <= y <= W/2``, coordinates (y, z)), None for the series
    """
    width: float
    flow_rate: float
    pressure_gradient: float
    max_speed: float
    iterations: int = 0
    section: object = field(default=None, repr=False)
    _series: tuple | None = field(default=None, repr=False)

    @property
    def mean_speed(self) -> float:
        """Q / W² [µm/ms]"""
        return self.flow_rate / self.width**2

    @property
    def wall_shear_stress(self) -> float:
        """Mean wall shear stress G W / 4 [Pa] (force balance)"""
        return self.pressure_gradient * self.width / 4

    def velocity(self, y: npt.ArrayLike, z: npt.ArrayLike) -> npt.NDArray:
        """Axial velocity [µm/ms] at cross-section points [µm]

        Any point of the square: the eighth's solution is mirrored.
        """
        y = np.abs(np.asarray(y, dtype=float))
        z = np.abs(np.asarray(z, dtype=float))
        if self._series is not None:
            return newtonian_velocity(y, z, self.width, *self._series)
        a = self.width / 2
        yy, zz = np.maximum(y, z), np.minimum(y, z)
        shape = yy.shape
        yy, zz = yy.reshape(-1), zz.reshape(-1)
        out = np.zeros(yy.size)
        inside = yy < a
        mesh = self.section.space.mesh
        pts = mesh(yy[inside], zz[inside])
        out[inside] = self.section(pts).reshape(-1)
        return out.reshape(shape)


def section_mesh(width: float, h_rel: float = SECTION_MESH_SIZE):
    """One eighth of the square cross-section, ``0 <= z <= y <= W/2``

    Boundaries: "wall" (y = W/2), "mirror" (z = 0 and z = y).
    """
    from netgen.geom2d import SplineGeometry
    import ngsolve as ng
    a = width / 2
    geo = SplineGeometry()
    p0, p1, p2 = (geo.AppendPoint(*p) for p in [(0, 0), (a, 0), (a, a)])
    geo.Append(["line", p0, p1], bc="mirror")
    geo.Append(["line", p1, p2], bc="wall")
    geo.Append(["line", p2, p0], bc="mirror")
    return ng.Mesh(geo.GenerateMesh(maxh=h_rel * a))


def developed_flow(scene: Scene, rtol: float = 1e-10,
                   h_rel: float = SECTION_MESH_SIZE,
                   order: int = SECTION_ORDER,
                   method: str | None = None) -> DevelopedFlow:
    """Developed flow of `scene`'s fluid at its flow rate in the square duct

    Parameters
    ----------
    scene
        Channel width, flow rate and fluid (its geometry is not used)
    rtol
        Relative tolerance of the flow rate
    h_rel
        Cross-section mesh size relative to W/2 (finite elements)
    order
        Polynomial order of the cross-section velocity
    method
        "series" (Newtonian only) or "fem"; default: the series for a
        Newtonian fluid, finite elements for the power law

    Returns
    -------
    flow
        The solution, see :class:`DevelopedFlow`

    Raises
    ------
    ValueError
        The series for a power-law fluid
    RuntimeError
        Newton's method or the secant iteration did not converge
    """
    from ..core.steady_fsi import flow_units
    un = flow_units(scene)
    width = scene.channel_width
    q = un["q"]
    newtonian = scene.fluid.model == "newtonian"
    method = method or ("series" if newtonian else "fem")
    if method == "series":
        if not newtonian:
            raise ValueError("The series solution is Newtonian only; use "
                             "method='fem' for a power-law fluid!")
        eta = un["K"]
        g = q * eta / (newtonian_flow_coefficient() * width**4)
        umax = float(newtonian_velocity(0.0, 0.0, width, g, eta))
        return DevelopedFlow(width, q, g, umax, _series=(g, eta))
    if method != "fem":
        raise ValueError(f"Unknown method {method!r} (series or fem)!")
    g, rate, w, its = section_flow(section_mesh(width, h_rel), 8, un, q,
                                   rtol=rtol, order=order,
                                   newtonian=newtonian)
    umax = float(w(w.space.mesh(0.0, 0.0)))
    return DevelopedFlow(width, rate, g, umax, its, section=w)


def section_flow(mesh, multiplicity: int, units: dict, flow_rate: float,
                 rtol: float = 1e-10, order: int = SECTION_ORDER,
                 newtonian: bool = False):
    """Developed flow on a cross-section mesh (finite elements)

    Parameters
    ----------
    mesh
        NGSolve mesh of the cross-section or of a symmetric part of it,
        with the boundary "wall" (no slip); other boundaries are mirrors
    multiplicity
        Copies of the mesh that make the whole cross-section
    units
        The fluid in the solver's units (:func:`dclab_hyperlut.solver.core.steady_fsi.flow_units`)
    flow_rate
        Flow rate of the whole cross-section [µm³/ms]
    rtol
        Relative tolerance of the flow rate
    order
        Polynomial order of the velocity
    newtonian
        Newtonian fluid of viscosity ``units["K"]`` instead of the power
        law

    Returns
    -------
    pressure_gradient, flow_rate, velocity, iterations
        G [Pa/µm], the solution's flow rate [µm³/ms], the velocity
        (GridFunction [µm/ms]) and the secant iterations
    """
    import ngsolve as ng
    un = units
    q = flow_rate
    fes = ng.H1(mesh, order=order, dirichlet="wall")
    w = ng.GridFunction(fes)
    v = fes.TestFunction()
    wt = fes.TrialFunction()
    G = ng.Parameter(1.0)
    n = 1.0 if newtonian else un["n"]
    g2 = ng.InnerProduct(ng.grad(wt), ng.grad(wt))
    eta = un["K"] * (g2 + un["gamma_min"]**2)**((n - 1) / 2)
    a = ng.BilinearForm(fes)
    a += (eta * ng.InnerProduct(ng.grad(wt), ng.grad(v)) - G * v) * ng.dx

    def solve(g: float) -> float:
        G.Set(g)
        res = w.vec.CreateVector()
        du = w.vec.CreateVector()
        free = fes.FreeDofs()
        for _ in range(50):
            a.Apply(w.vec, res)
            a.AssembleLinearization(w.vec)
            du.data = a.mat.Inverse(free, inverse="sparsecholesky") * res
            w.vec.data -= du
            if ng.Norm(du) <= 1e-13 * max(ng.Norm(w.vec), 1e-300):
                return ng.Integrate(multiplicity * w, mesh,
                                    order=2 * order)
        raise RuntimeError("Cross-section flow: Newton did not converge "
                           f"(G = {g:.4g} Pa/um)")

    # first guess: the stress of a Newtonian fluid at the mean shear
    # rate's viscosity (the secant on log G does the rest)
    area = multiplicity * ng.Integrate(1, mesh)
    hyd = math.sqrt(area)  # the width of a square of that area
    gw = 8 * q / hyd**3
    g = un["K"] * (gw**2 + un["gamma_min"]**2)**((n - 1) / 2) * gw * 4 / hyd
    lg, lq = math.log(g), math.log(solve(g))
    slope = 1 / n  # d log Q / d log G of the pure power law
    for it in range(1, 30):
        lg_new = lg + (math.log(q) - lq) / slope
        lq_new = math.log(solve(math.exp(lg_new)))
        if abs(lq_new - lq) > 1e-14 and abs(lg_new - lg) > 1e-14:
            slope = (lq_new - lq) / (lg_new - lg)
        lg, lq = lg_new, lq_new
        if abs(lq - math.log(q)) <= rtol:
            return math.exp(lg), math.exp(lq), w, it
    raise RuntimeError("Cross-section flow: the flow rate did not converge")

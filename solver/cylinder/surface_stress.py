"""Fluid stresses on the surface of the simulated cell

The fluid's Cauchy stress ``sigma = -p I + 2 eta(gamma) D(u)`` on the
current (deformed) interface, evaluated on the fluid side, split into the
normal stress and the shear stress along the meridian. The surface
pressure is minus the normal stress; its level is arbitrary (set by the
outlet), so the observable is its peak minus its mean over the surface.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.observables import StressPeaks

#: Points along the meridian where the stresses are evaluated
STRESS_POINTS = 401

#: Offsets of the evaluation points into the fluid, relative to their
#: distance from the cell's centre (a point on the curved boundary may
#: fall in the cell's elements, or netgen's point search miss it; the
#: next offset is tried there). Measured: after a remeshing of r = 3.09
#: um at 0.451 kPa (coarse) the search missed two points by the equator
#: up to 1e-3, and found them at 3e-3
FLUID_OFFSETS = (1e-6, 1e-4, 1e-3, 3e-3, 1e-2)


@dataclass
class SurfaceStresses(StressPeaks):
    """Fluid stresses on the cell's surface [Pa]"""
    #: points (z, r) on the current contour, rear to front [µm]
    points: np.ndarray
    #: surface pressure -n.sigma.n [Pa]
    pressure: np.ndarray
    #: shear stress t.sigma.n, t the meridian tangent rear to front [Pa]
    shear: np.ndarray
    #: surface-of-revolution weights of the points (sum: area [µm²])
    weights: np.ndarray
    #: unit tangents (rear to front) and outward normals (z, r)
    tangents: np.ndarray
    normals: np.ndarray

    def axial_force(self) -> float:
        """Net axial force of the fluid on the cell [pN] (zero for the
        steady, force-free cell, up to the discretisation)"""
        # traction sigma n = -p_s n + tau t
        fz = -self.pressure * self.normals[:, 0] \
            + self.shear * self.tangents[:, 0]
        return float(np.sum(fz * self.weights))  # Pa um^2 = pN


def surface_stresses(model, points: int = STRESS_POINTS) -> SurfaceStresses:
    """Fluid stresses on the current interface of an AxisymmetricFSI

    Parameters
    ----------
    model
        A solved :class:`~dclab_hyperlut.solver.cylinder.model.AxisymmetricFSI`
    points
        Number of points along the meridian (rear to front)

    Returns
    -------
    stresses
        Surface pressure and shear stress at the points
    """
    import ngsolve as ng

    from .remesh_whole import (deformed_contour, evaluate, first_accepted,
                               interface_reference_points)
    t = np.linspace(0, 1, points)
    ref = interface_reference_points(model, t)
    cur = deformed_contour(model, t)
    u, p, d = (model.gf.components[k] for k in range(3))
    # the stress in the current configuration, on the fluid side
    _, Du, _, eta = model.fluid_rates(u, d, model.speed())
    sigma = -p * ng.Id(2) + 2 * eta * Du
    fluid = ng.CF([1.0 if m == "fluid" else 0.0
                   for m in model.mesh.GetMaterials()])
    cf = ng.CF((sigma[0, 0], sigma[0, 1], sigma[1, 1], fluid))
    # off the axis end points: their stresses are those of the nearest
    # points just off the axis (the hoop rate is 0 / 0 on it)
    probe = ref.copy()
    probe[0], probe[-1] = ref[1] * 1e-3 + ref[0] * (1 - 1e-3), \
        ref[-2] * 1e-3 + ref[-1] * (1 - 1e-3)
    probe, found = first_accepted(
        probe, [-offset for offset in FLUID_OFFSETS],
        lambda x: evaluate(cf, model.mesh, x)[:, 3] > 0.5, ref)
    vals = np.full((points, 4), np.nan)
    vals[found] = evaluate(cf, model.mesh, probe[found])
    tan = np.gradient(cur, axis=0)
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    nrm = np.column_stack([-tan[:, 1], tan[:, 0]])  # outward
    s_zz, s_zr, s_rr = vals[:, 0], vals[:, 1], vals[:, 2]
    sn_z = s_zz * nrm[:, 0] + s_zr * nrm[:, 1]
    sn_r = s_zr * nrm[:, 0] + s_rr * nrm[:, 1]
    pressure = -(sn_z * nrm[:, 0] + sn_r * nrm[:, 1])
    shear = sn_z * tan[:, 0] + sn_r * tan[:, 1]
    # trapezoidal weights of the surface of revolution, 2 pi r ds
    ds = np.linalg.norm(np.diff(cur, axis=0), axis=1)
    w = np.zeros(points)
    w[:-1] += 0.5 * ds
    w[1:] += 0.5 * ds
    weights = 2 * np.pi * cur[:, 1] * w
    return SurfaceStresses(points=cur, pressure=pressure, shear=shear,
                           weights=weights, tangents=tan, normals=nrm)

"""Peak pressure and shear stress of the fluid on the cell's surface (square channel)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.observables import StressPeaks
from .model import SquareFSI

#: Offsets of the stress evaluation points into the fluid, relative to
#: the cell radius (a point near the curved boundary may fall in the
#: cell's elements; the next offset is tried there)
STRESS_OFFSETS = (1e-3, 3e-3, 1e-2)


@dataclass
class SquareSurfaceStresses(StressPeaks):
    """Fluid stresses on the surface of the cell in the square channel"""
    #: surface pressure -n.sigma.n and shear stress magnitude [Pa] at the
    #: points of the interface (one eighth of the channel)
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
    """Fluid stresses on the current surface of a solved SquareFSI, at
    a midpoint grid of the stress-free sphere (first mesh only)

    Evaluated on the fluid side at a midpoint grid in the polar angle
    theta (from the front) and the azimuth phi in [0, 45 deg] of the
    reference sphere; the current normal is ``F^-T N`` normalised, the
    current area element ``J |F^-T N| dA``.
    """
    if model.reference_map is not None:
        raise ValueError("the sphere is not the interface of a remeshed "
                         "mesh: use face_stresses")
    r = model.scene.radius
    th = (np.arange(n_theta) + 0.5) * np.pi / n_theta
    ph = (np.arange(n_phi) + 0.5) * (np.pi / 4) / n_phi
    T, P = (a.reshape(-1) for a in np.meshgrid(th, ph, indexing="ij"))
    N = np.column_stack([np.cos(T), np.sin(T) * np.cos(P),
                         np.sin(T) * np.sin(P)])
    dA0 = r**2 * np.sin(T) * (np.pi / n_theta) * (np.pi / 4 / n_phi)
    return _fluid_side(model, N * r, N, dA0)


def face_stresses(model: SquareFSI, order: int = 3
                  ) -> SquareSurfaceStresses:
    """Fluid stresses on the current surface of a solved SquareFSI, at
    the quadrature points of the interface's faces (any mesh, first or
    remeshed)

    Parameters
    ----------
    model
        The solved model
    order
        Order of the faces' quadrature rule (3: six points a face)
    """
    ng = model.ng
    mesh = model.mesh
    rule = ng.IntegrationRule(ng.TRIG, order)
    nq = len(rule)
    on = np.array([el.mat == "interface" for el in mesh.Elements(ng.BND)])
    # the mesh's unit normal, turned out of the cell (the stress-free
    # position X points out of the sphere's centre)
    X = model.stress_free_position()
    nu = ng.specialcf.normal(3)
    nu = ng.IfPos(ng.InnerProduct(nu, X), nu, -nu)
    cf = ng.CF((ng.x, ng.y, ng.z, nu))
    pts = mesh.MapToAllElements(rule, ng.BND)
    vals = np.asarray(cf(pts)).reshape(-1, nq, 6)[on].reshape(-1, 6)
    # each face's area, spread over its points by the rule's weights
    area = np.asarray(ng.Integrate(ng.CF(1.0), mesh, ng.BND,
                                   element_wise=True,
                                   order=2 * order))[on]
    w = np.array([ip.weight for ip in rule])
    weights = (area[:, None] * w[None, :] / w.sum()).reshape(-1)
    return _fluid_side(model, vals[:, :3], vals[:, 3:], weights)


def _fluid_side(model: SquareFSI, points: np.ndarray, normals: np.ndarray,
                areas: np.ndarray) -> SquareSurfaceStresses:
    """The fluid's stresses at points of the mesh's interface

    Parameters
    ----------
    points
        Points on the mesh's interface (mesh coordinates) [µm], (K, 3)
    normals
        The mesh's unit normals there, out of the cell, (K, 3)
    areas
        The mesh's surface area of each point [µm²], (K,)
    """
    ng = model.ng
    r = model.scene.radius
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
    vals = np.full((len(points), 20), np.nan)
    todo = np.ones(len(points), dtype=bool)
    for offset in STRESS_OFFSETS:
        X = points[todo] + normals[todo] * (r * offset)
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
    m = np.einsum("kji,kj->ki", finv, normals)  # F^-T nu
    scale = np.linalg.norm(m, axis=1)
    n = m / scale[:, None]
    sn = np.einsum("kij,kj->ki", sig, n)
    pn = np.einsum("ki,ki->k", sn, n)
    shear = np.linalg.norm(sn - pn[:, None] * n, axis=1)
    weights = model.multiplicity * jac * scale * areas
    return SquareSurfaceStresses(pressure=-pn, shear=shear, weights=weights,
                                 traction_x=sn[:, 0])

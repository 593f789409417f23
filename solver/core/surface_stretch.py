"""How far the cell's surface is stretched or compressed in its own plane

The smallest principal stretch of the cell's surface is the measure of
its rear rim's compression: an incompressible neo-Hookean surface under
plane-strain compression creases at a stretch of about 0.646 (Hong,
Zhao and Suo 2009, Appl. Phys. Lett. 95, 111901) and wrinkles at 0.544
(Biot 1963).

:func:`smallest_surface_stretch` evaluates it on the cell's surface of
any mesh, first or remeshed (what a run records);
:func:`surface_stretches` evaluates it on material points just inside
the stress-free sphere (first mesh only: the mesh is the sphere), on a
grid of polar angles from the flow direction and azimuths; each
geometry provides the right Cauchy-Green tensor restricted to the
sphere's tangent plane (:meth:`.geometry.Geometry.surface_metric`: the
square channel's from the 3D deformation gradient, the cylinder's in
the meridian plane, whose meridional and hoop directions are
principal).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .geometry import geometry_for
from .surface_bending import surface_maps

#: Polar angles [degrees] from the flow direction (+x) of the material
#: points: the rear half, where the rim is compressed
POLAR = np.linspace(60, 175, 116)

#: Azimuths [degrees] of the material points (the square channel's
#: eighth; the cylinder has the meridian plane, azimuth 0, only)
AZIMUTH = np.linspace(0, 45, 10)

#: Depth of the material points as a fraction of the cell's radius
DEPTH = 0.995

#: A neo-Hookean surface's creasing threshold (plane-strain stretch)
CREASING_STRETCH = 0.646


@dataclass(frozen=True)
class SurfaceStretches:
    """In-surface stretches at material points of the cell

    Attributes
    ----------
    polar, azimuth
        The points' angles [degrees], flattened
    smallest
        Smallest principal stretch in the sphere's tangent plane
    meridional, hoop
        Stretches along the meridian and the parallel
    """
    polar: npt.NDArray
    azimuth: npt.NDArray
    smallest: npt.NDArray
    meridional: npt.NDArray
    hoop: npt.NDArray

    def __iter__(self):
        return iter((self.polar, self.azimuth, self.smallest,
                     self.meridional, self.hoop))


def sphere_points(radius: float, polar=POLAR, azimuth=AZIMUTH,
                  depth: float = DEPTH):
    """Points on a grid in polar angle and azimuth [degrees] at `depth`
    times `radius` [µm] from the centre

    Returns
    -------
    theta, phi
        The points' angles [rad], flattened
    normal
        Unit vectors (N, 3) from the centre to the points
    points
        Their positions (N, 3) [µm]
    """
    th, az = np.meshgrid(np.radians(polar), np.radians(azimuth),
                         indexing="ij")
    th, az = th.ravel(), az.ravel()
    normal = np.column_stack([np.cos(th), np.sin(th) * np.cos(az),
                              np.sin(th) * np.sin(az)])
    return th, az, normal, depth * radius * normal


def surface_stretches(model, polar=POLAR, azimuth=AZIMUTH,
                      depth: float = DEPTH) -> SurfaceStretches:
    """In-surface stretches of `model`'s cell on its first mesh

    Parameters
    ----------
    model
        A steady model whose mesh is the stress-free sphere (no
        remeshing)
    polar, azimuth
        Angles of the material points [degrees] (the cylinder: the
        meridian plane, whatever `azimuth`)
    depth
        Depth of the points as a fraction of the radius
    """
    if model.reference_map is not None:
        raise ValueError("the first mesh only (the mesh is the sphere)")
    th, az, C = geometry_for(model.scene).surface_metric(
        model, polar, azimuth, depth)
    smallest = np.sqrt(np.linalg.eigvalsh(C)[:, 0])
    return SurfaceStretches(np.degrees(th), np.degrees(az), smallest,
                            np.sqrt(C[:, 0, 0]), np.sqrt(C[:, 1, 1]))


def smallest_surface_stretch(model) -> float:
    """The smallest principal stretch of the cell's surface from the
    stress-free sphere, over the quadrature points of the interface's
    elements, on the first mesh or a remeshed one

    The surface's deformation gradient A of the stress-free tangents
    (:func:`.surface_bending.surface_maps`): in 3D the smaller root of
    ``lambda^4 - tr(C) lambda^2 + det(C)``, ``C = P A^T A P`` on the
    tangent plane (``det C = |cof(A) N|^2``); in the meridian plane the
    smaller of the meridional stretch ``|A t|`` and the hoop stretch
    ``(r + d_r) / X_r``.
    """
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    X = model.stress_free_position()
    N, _, _, _, A = surface_maps(d, X, mesh.dim)
    if mesh.dim == 3:
        P = ng.Id(3) - ng.OuterProduct(N, N)
        C = P * A.trans * A * P
        tr = ng.Trace(C)
        area = ng.Cof(A) * N
        det = ng.InnerProduct(area, area)
        disc = ng.IfPos(tr * tr - 4 * det, tr * tr - 4 * det, 0)
        cf = ng.sqrt(0.5 * (tr - ng.sqrt(disc)))
        rule = ng.IntegrationRule(ng.TRIG, 4)
    else:
        t = ng.CF((-N[1], N[0]))
        meridional = ng.Norm(A * t)
        hoop = (ng.y + d[1]) / X[1]
        cf = ng.IfPos(meridional - hoop, hoop, meridional)
        rule = ng.IntegrationRule(ng.SEGM, 4)
    points = mesh.MapToAllElements(rule, ng.BND)
    values = np.asarray(cf(points)).reshape(-1, len(rule))
    on = np.array([el.mat == "interface" for el in mesh.Elements(ng.BND)])
    return float(values[on].min())

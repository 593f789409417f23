"""Observables of a simulated cell, computed like RT-DC computes them

RT-DC measures the projected contour: area and perimeter of its convex
hull (deformation ``1 - 2 sqrt(pi A) / P``), the rotational volume and
the inertia ratio of the contour. For the axisymmetric cell the
projected contour is the meridian section mirrored at the axis.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

#: Points along the half contour for hull and moments
CONTOUR_POINTS = 2001


@dataclass
class ShapeObservables:
    """Shape of the cell as RT-DC sees it"""
    #: projected area of the convex hull [µm²]
    area_um: float
    #: 1 - circularity of the convex hull [-]
    deform: float
    #: cell volume [µm³]
    volume: float
    #: sqrt(mu20 / mu02) of the contour (x along the flow) [-]
    inert_ratio: float
    #: engineering strain along / across the flow [-]
    strain_along: float
    strain_across: float
    #: closed contour (z, r) [µm], z along the flow, cell centred
    contour: np.ndarray

    def as_dict(self, contour: bool = False) -> dict:
        out = {k: float(getattr(self, k)) for k in
               ("area_um", "deform", "volume", "inert_ratio",
                "strain_along", "strain_across")}
        if contour:
            out["contour"] = self.contour.tolist()
        return out


def polygon_moments(points: np.ndarray) -> tuple[float, float, float, float]:
    """Area and central second moments (mu20, mu02, mu11) of a polygon
    (Green's theorem, as OpenCV's ``moments``), counter-clockwise points
    """
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    a = 0.5 * np.sum(c)
    cx = np.sum((x + xn) * c) / (6 * a)
    cy = np.sum((y + yn) * c) / (6 * a)
    m20 = np.sum((x**2 + x * xn + xn**2) * c) / 12
    m02 = np.sum((y**2 + y * yn + yn**2) * c) / 12
    m11 = np.sum((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * c) / 24
    return a, m20 - a * cx**2, m02 - a * cy**2, m11 - a * cx * cy


def shape_observables(half_contour: np.ndarray, radius: float,
                      area_exact: float | None = None,
                      perimeter_exact: float | None = None,
                      volume: float | None = None) -> ShapeObservables:
    """Observables from the half contour (rear to front, r >= 0)

    Parameters
    ----------
    half_contour
        Points (z, r) from the rear axis point to the front axis point
        [µm]
    radius
        Radius of the undeformed cell [µm] (for the strains)
    area_exact, perimeter_exact
        Area and perimeter of the projected contour integrated on the
        curved mesh [µm², µm]; the polygon's hull corrects them for
        concave parts. Without them the polygon's values are used (its
        deformation error is about pi^2/(6 N^2) for N points).
    volume
        Cell volume [µm³] (default: rotational volume of the contour)
    """
    z, r = half_contour[:, 0], half_contour[:, 1]
    z = z - 0.5 * (z.max() + z.min())  # centred along the flow
    # counter-clockwise closed contour: lower half front->rear, upper back
    upper = np.column_stack([z[::-1], r[::-1]])  # front -> rear over top
    lower = np.column_stack([z[1:-1], -r[1:-1]])  # rear -> front below
    closed = np.concatenate([upper, lower])
    if polygon_moments(closed)[0] < 0:
        closed = closed[::-1]
    area_poly, mu20, mu02, _ = polygon_moments(closed)
    perim_poly = np.sum(np.linalg.norm(np.diff(
        np.vstack([closed, closed[:1]]), axis=0), axis=1))
    hull = ConvexHull(closed)
    area = hull.volume
    perim = hull.area
    if area_exact is not None and perimeter_exact is not None:
        area = area_exact * area / area_poly
        perim = perimeter_exact * perim / perim_poly
    deform = 1 - 2 * np.sqrt(np.pi * area) / perim
    if volume is None:
        volume = np.pi * abs(np.trapezoid(r**2, z))
    return ShapeObservables(
        area_um=float(area), deform=float(deform), volume=float(volume),
        inert_ratio=float(np.sqrt(mu20 / mu02)),
        strain_along=float((z.max() - z.min()) / (2 * radius) - 1),
        strain_across=float(r.max() / radius - 1),
        contour=closed)


class StressPeaks:
    """The observables of surface stresses with `pressure`, `shear` and
    area `weights` per point"""
    pressure: np.ndarray
    shear: np.ndarray
    weights: np.ndarray

    @property
    def peak_pressure(self) -> float:
        """Largest surface pressure minus its mean over the surface [Pa]"""
        mean = np.sum(self.pressure * self.weights) / np.sum(self.weights)
        return float(np.max(self.pressure) - mean)

    @property
    def peak_shear(self) -> float:
        """Largest magnitude of the shear stress [Pa]"""
        return float(np.max(np.abs(self.shear)))

"""Meshes of the axisymmetric channel with a spherical cell (NGSolve)

The meridian half plane: z (flow direction) along x, r along y. The
cell is a half disc of radius r at the origin, drawn with exact rational
quadratic arcs and curved elements, so that the undeformed contour has
no geometric deformation (D below 1e-8).
"""
from __future__ import annotations

from dataclasses import dataclass
import logging

import numpy as np

logger = logging.getLogger(__name__)

#: Rational quadratic segments of a deformed interface per element edge
#: of the cell's size along it (each segment end is a mesh vertex)
SEGMENTS_PER_EDGE = 1

#: Mesh presets: element size on and in the cell (fraction of the cell
#: radius), on the wall next to the cell (multiple of the cell size), far
#: away [µm], channel half length (multiple of the channel radius),
#: elements at least across the gap between the undeformed cell and the
#: wall (large cells), geometry order
PRESETS = {
    "coarse": dict(cell=1 / 8, wall=2.0, far=3.0, length=8.0, gap=2,
                   order=3),
    "medium": dict(cell=1 / 16, wall=2.0, far=2.0, length=10.0, gap=3,
                   order=3),
    "fine": dict(cell=1 / 32, wall=2.0, far=1.0, length=12.0, gap=4,
                 order=3),
}

#: Largest turn of a deformed interface per element edge, as a multiple
#: of the turn per edge on the undeformed sphere (the cell's relative
#: element size); the shoulders of soft cells get shorter edges
MAX_TURN_FACTOR = 1.5


@dataclass(frozen=True)
class MeshSpec:
    """Sizes of an axisymmetric mesh [µm]"""
    channel_radius: float
    cell_radius: float
    h_cell: float
    h_wall: float
    h_far: float
    half_length: float
    order: int = 2
    #: largest turn of the interface per element edge [rad]
    max_turn: float = 0.2

    @classmethod
    def from_preset(cls, channel_radius: float, cell_radius: float,
                    resolution: str = "medium") -> "MeshSpec":
        p = PRESETS[resolution]
        h_gap = (channel_radius - cell_radius) / p["gap"]
        h_cell = min(p["cell"] * cell_radius, h_gap)
        return cls(channel_radius=channel_radius, cell_radius=cell_radius,
                   h_cell=h_cell,
                   h_wall=min(p["wall"] * h_cell, p["far"], h_gap),
                   h_far=p["far"], half_length=p["length"] * channel_radius,
                   order=p["order"],
                   max_turn=MAX_TURN_FACTOR * h_cell / cell_radius)


def interface_breakpoints(interface, spec: MeshSpec,
                          samples: int = 4001) -> np.ndarray:
    """Curve parameters of the vertices of a deformed interface

    Equidistributes ``max(1 / h_cell, |dtheta/ds| / max_turn)`` along the
    arc length s (theta the tangent angle): edges of the cell's element
    size, shorter where the contour turns faster than `spec.max_turn`
    per edge (the shoulders of soft cells).

    Parameters
    ----------
    interface
        The contour t -> (z, r) on [0, 1]
    spec
        Mesh sizes

    Returns
    -------
    t
        Increasing parameters from 0 to 1, at least 9
    """
    tf = np.linspace(0, 1, samples)
    fine = np.asarray(interface(tf))
    step = np.diff(fine, axis=0)
    ds = np.hypot(*step.T)
    arc = np.concatenate([[0], np.cumsum(ds)])
    mid = 0.5 * (arc[:-1] + arc[1:])
    theta = np.unwrap(np.arctan2(step[:, 1], step[:, 0]))
    # turn rate over half an element: the discrete contour has small
    # kinks at the old element vertices, which must not refine the mesh
    w = 0.25 * spec.h_cell
    rate = np.abs(np.interp(mid + w, mid, theta)
                  - np.interp(mid - w, mid, theta)) / (2 * w)
    cost = ds * np.maximum(1 / spec.h_cell, rate / spec.max_turn)
    acc = np.concatenate([[0], np.cumsum(SEGMENTS_PER_EDGE * cost)])
    nseg = max(8, int(np.ceil(acc[-1])))
    return np.interp(np.linspace(0, acc[-1], nseg + 1), acc, tf)


def axisymmetric_mesh(spec: MeshSpec, interface=None):
    """NGSolve mesh with materials "fluid" and "cell" and boundaries
    "inlet", "outlet", "wall", "axis" and "interface"

    Parameters
    ----------
    spec
        Mesh sizes
    interface
        The cell's contour as a spline t -> (z, r) on [0, 1] (e.g. a
        ``scipy.interpolate.CubicSpline``, called with ``nu=1`` for the
        tangent), from the rear axis point (t = 0) to the front axis point
        (t = 1), drawn as rational quadratic
        segments of about the cell's element size (netgen's
        Python-callback curves are not thread safe);
        default: the undeformed sphere, drawn with exact rational arcs
    """
    from netgen.geom2d import SplineGeometry
    import ngsolve
    rc, r, L = spec.channel_radius, spec.cell_radius, spec.half_length
    zw = min(3 * r, L / 2)  # wall refinement next to the cell
    z_rear, z_front = -r, r
    if interface is not None:
        z_rear, z_front = float(interface(0.0)[0]), float(interface(1.0)[0])
    geo = SplineGeometry()
    pts = [geo.AppendPoint(*xy) for xy in
           [(-L, 0), (z_rear, 0), (0, r), (z_front, 0), (L, 0), (L, rc),
            (zw, rc), (-zw, rc), (-L, rc)]]
    if interface is None:
        ctrl = [geo.AppendPoint(-r, r), geo.AppendPoint(r, r)]
        cell = [("spline3", (1, "c0", 2), "interface", 1, 2, spec.h_cell),
                ("spline3", (2, "c1", 3), "interface", 1, 2, spec.h_cell)]
    else:
        cell = []
        t = interface_breakpoints(interface, spec)
        nseg = len(t) - 1
        pos = np.asarray(interface(t))
        pos[[0, -1], 1] = 0.0
        tan = np.asarray(interface(t, 1))
        ids = [pts[1]] + [geo.AppendPoint(*map(float, p))
                          for p in pos[1:-1]] + [pts[3]]
        for k in range(nseg):
            a, b = pos[k], pos[k + 1]
            ta, tb = tan[k], tan[k + 1]
            # control point: intersection of the end tangents, when it
            # lies between them (else, near an inflection, the point that
            # makes the segment pass through the curve's midpoint)
            try:
                s_a, s_b = np.linalg.solve(np.column_stack([ta, -tb]), b - a)
            except np.linalg.LinAlgError:
                s_a, s_b = -1.0, 1.0
            if 0 < s_a * np.linalg.norm(ta) < np.linalg.norm(b - a) and s_b < 0:
                ctrl_pt = a + s_a * ta
            else:
                mid = np.asarray(interface(0.5 * (t[k] + t[k + 1])))
                ctrl_pt = 2 * mid - 0.5 * (a + b)
            c = geo.AppendPoint(*map(float, ctrl_pt))
            geo.Append(["spline3", ids[k], c, ids[k + 1]], bc="interface",
                       leftdomain=1, rightdomain=2,
                       maxh=min(spec.h_cell, 1.01 * np.linalg.norm(b - a)))
    seg = [  # (kind, points, bc, left, right, maxh)
        ("line", (0, 1), "axis", 1, 0, spec.h_far),
        *cell,
        ("line", (3, 4), "axis", 1, 0, spec.h_far),
        ("line", (4, 5), "outlet", 1, 0, spec.h_far),
        ("line", (5, 6), "wall", 1, 0, spec.h_far),
        ("line", (6, 7), "wall", 1, 0, spec.h_wall),
        ("line", (7, 8), "wall", 1, 0, spec.h_far),
        ("line", (8, 0), "inlet", 1, 0, spec.h_far),
        ("line", (3, 1), "axis", 0, 2, spec.h_cell),
    ]
    for kind, ids, bc, left, right, maxh in seg:
        idx = [ctrl[int(i[1])] if isinstance(i, str) else pts[i]
               for i in ids]
        geo.Append([kind, *idx], bc=bc, leftdomain=left, rightdomain=right,
                   maxh=maxh)
    geo.SetMaterial(1, "fluid")
    geo.SetMaterial(2, "cell")
    geo.SetDomainMaxH(2, spec.h_cell)
    mesh = ngsolve.Mesh(geo.GenerateMesh(maxh=spec.h_far, grading=0.3))
    mesh.Curve(spec.order)
    if interface is not None and logger.isEnabledFor(logging.DEBUG):
        edges = np.hypot(*np.diff(pos, axis=0).T)
        logger.debug("deformed interface: %d edges (shortest %.3g, median "
                     "%.3g of h_cell), %d elements", len(edges),
                     edges.min() / spec.h_cell,
                     np.median(edges) / spec.h_cell, mesh.ne)
    return mesh

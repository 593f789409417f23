"""Fresh 2D meshes of the mirror planes, keeping their boundary edges

Netgen must not split the cell's edges in the mirror planes (tried at
several gradings, :data:`MIRROR_GRADINGS`); the box edges it splits
split the kept wall, inlet and outlet triangles next to them, the axis
points the second plane adds split the first plane's triangles there.
"""
from __future__ import annotations

import logging

import numpy as np

from ...core.topology import edge_links, walk_loop
from ..planes import PLANE_TOL

logger = logging.getLogger(__name__)


#: Largest segment of a mirror plane's 2D geometry as a multiple of its
#: length (netgen must not split it)
SEGMENT_MAXH_FACTOR = 1.5


#: Mesh grading of the fluid's fresh meshes (volume, and the mirror
#: planes' first try)
GRADING = 0.3

#: Mesh gradings tried in turn for a mirror plane until netgen splits
#: none of its boundary edges (whether it does depends on the grading,
#: not monotonically: on the coarse seed at E = 3 kPa the plane z = 0
#: had one split edge at 0.3, two at 0.2 and 0.5, none at 1.0; the
#: segments' maxh, 1.5 to 3 times their length, did not matter)
MIRROR_GRADINGS = (0.3, 1.0, 0.5, 0.2, 0.7, 0.4)


def oriented(points: np.ndarray, tris: np.ndarray,
            normals: np.ndarray) -> np.ndarray:
    """Triangles (K, 3) reordered so that their right-hand normal points
    along `normals` (K, 3)"""
    p = points[tris]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = np.einsum("ki,ki->k", nrm, normals) < 0
    out = tris.copy()
    out[flip] = out[flip][:, [0, 2, 1]]
    return out


def boundary_loop(tris: np.ndarray) -> list[int]:
    """The closed chain of the edges that belong to one triangle of
    `tris` only (a planar region with one boundary loop)"""
    count: dict[tuple[int, int], int] = {}
    for t in tris:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            key = (min(a, b), max(a, b))
            count[key] = count.get(key, 0) + 1
    links = edge_links(edge for edge, c in count.items() if c == 1)
    try:
        return walk_loop(links)
    except ValueError as exc:
        raise ValueError(f"the mirror region's boundary: {exc}") from None


def mirror_mesh(loop_xy: np.ndarray, maxh: float,
                fixed: np.ndarray | None = None):
    """:func:`mirror_mesh_graded` with the first grading of
    :data:`MIRROR_GRADINGS` at which netgen splits none of the `fixed`
    polygon edges (default: all)

    Returns
    -------
    points, triangles, splits
        As :func:`mirror_mesh_graded`
    """
    n = len(loop_xy)
    fixed = np.ones(n, dtype=bool) if fixed is None else fixed
    for grading in MIRROR_GRADINGS:
        pts, tris, splits = mirror_mesh_graded(loop_xy, maxh, grading)
        bad = [k for k in splits if fixed[k]]
        if not bad:
            return pts, tris, splits
        logger.info("mirror plane at grading %g: %d fixed edges split",
                    grading, len(bad))
    raise SplitEdges(f"netgen split fixed edges {bad} of a mirror plane at "
                     f"every grading of {MIRROR_GRADINGS}")


class SplitEdges(RuntimeError):
    """Netgen split boundary edges of a planar region that must stay"""


def mirror_mesh_graded(loop_xy: np.ndarray, maxh: float,
                       grading: float = GRADING):
    """A fresh 2D netgen mesh of a planar region inside a polygon

    Parameters
    ----------
    loop_xy
        The polygon's vertices (n, 2) in the plane's coordinates (x along
        the channel, s across) [µm]
    maxh
        Largest element size [µm]
    grading
        Netgen's mesh grading

    Returns
    -------
    points, triangles
        The mesh's points (m, 2), the first n the polygon's vertices in
        their order, and its triangles (k, 3) (counter-clockwise)
    splits
        ``{k: indices of the points netgen put on the polygon edge from
        vertex k to k + 1, in that order}``
    """
    from netgen.geom2d import SplineGeometry
    from scipy.spatial import cKDTree
    n = len(loop_xy)
    area = 0.5 * np.sum(loop_xy[:, 0] * np.roll(loop_xy[:, 1], -1)
                        - np.roll(loop_xy[:, 0], -1) * loop_xy[:, 1])
    left, right = (1, 0) if area > 0 else (0, 1)
    geo = SplineGeometry()
    ids = [geo.AppendPoint(float(a), float(b)) for a, b in loop_xy]
    for k in range(n):
        length = float(np.linalg.norm(loop_xy[(k + 1) % n] - loop_xy[k]))
        geo.Append(["line", ids[k], ids[(k + 1) % n]], leftdomain=left,
                   rightdomain=right, bc="b",
                   maxh=min(maxh, SEGMENT_MAXH_FACTOR * length))
    ngm = geo.GenerateMesh(maxh=maxh, grading=grading)
    pts = np.array([[p[0], p[1]] for p in ngm.Points()])
    tris = np.array([[v.nr - 1 for v in el.vertices]
                     for el in ngm.Elements2D()], dtype=int)
    bnd = sorted({v.nr - 1 for el in ngm.Elements1D() for v in el.vertices})
    # the polygon's vertices first, in their order
    dist, idx = cKDTree(pts).query(loop_xy)
    scale = np.max(np.abs(loop_xy)) + 1.0
    if np.max(dist) > 1e-9 * scale:
        raise RuntimeError("a polygon vertex is missing in the 2D mesh")
    order = np.concatenate([idx, np.setdiff1d(np.arange(len(pts)), idx)])
    inverse = np.empty(len(pts), dtype=int)
    inverse[order] = np.arange(len(pts))
    pts, tris = pts[order], inverse[tris]
    p = pts[tris]
    signed = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
              - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    tris[signed < 0] = tris[signed < 0][:, [0, 2, 1]]
    # boundary points that are no polygon vertex: on which edge, where
    splits: dict[int, list[tuple[float, int]]] = {}
    a, b = loop_xy, np.roll(loop_xy, -1, axis=0)
    ab = b - a
    for q in inverse[bnd]:
        if q < n:
            continue
        t = np.clip(np.sum((pts[q] - a) * ab, axis=1)
                    / np.sum(ab * ab, axis=1), 0, 1)
        gap = np.linalg.norm(a + t[:, None] * ab - pts[q], axis=1)
        k = int(np.argmin(gap))
        if gap[k] > 1e-9 * scale:
            raise RuntimeError("a boundary point of the 2D mesh is off the "
                               "polygon")
        splits.setdefault(k, []).append((float(t[k]), int(q)))
    return pts, tris, {k: [q for _, q in sorted(v)]
                       for k, v in splits.items()}


def with_axis_points(loop: list[int], points: list, axis_x: list[float],
                      ex: np.ndarray, a: float) -> list[int]:
    """The polygon `loop` (indices into `points`) with the extra axis
    points at ``x in axis_x`` inserted into its axis edges; new points
    are appended to `points` (once: looked up by position)"""
    out = []
    n = len(loop)
    for k in range(n):
        u, w = loop[k], loop[(k + 1) % n]
        out.append(u)
        pu, pw = points[u], points[w]
        if np.hypot(pu[1], pu[2]) > PLANE_TOL * a or np.hypot(
                pw[1], pw[2]) > PLANE_TOL * a:
            continue
        lo, hi = sorted((pu[0], pw[0]))
        inside = sorted(x for x in axis_x if lo < x < hi)
        if pu[0] > pw[0]:
            inside = inside[::-1]
        for x in inside:
            hit = [i for i, p in enumerate(points)
                   if abs(p[0] - x) < PLANE_TOL * a
                   and np.hypot(p[1], p[2]) < PLANE_TOL * a]
            if hit:
                out.append(hit[0])
            else:
                out.append(len(points))
                points.append(x * ex)
    return out


def split_triangles(tris: list[list[int]], a: int, b: int,
                    inner: list[int]) -> list[list[int]]:
    """The triangles with the edge (a, b) replaced by the fan from their
    opposite vertex through the points `inner` (in order from a to b)"""
    out = []
    chain = [a] + list(inner) + [b]
    for t in tris:
        if a in t and b in t:
            c = [v for v in t if v not in (a, b)][0]
            out += [[p, q, c] for p, q in zip(chain[:-1], chain[1:])]
        else:
            out.append(t)
    return out


def min_angle(p: np.ndarray) -> float:
    """Smallest interior angle [deg] of triangles (K, 3, 3)"""
    best = 180.0
    for i in range(3):
        u = p[:, (i + 1) % 3] - p[:, i]
        v = p[:, (i + 2) % 3] - p[:, i]
        c = np.einsum("ki,ki->k", u, v) / (np.linalg.norm(u, axis=1)
                                            * np.linalg.norm(v, axis=1))
        best = min(best, float(np.degrees(np.arccos(np.clip(c, -1, 1))).min()))
    return best

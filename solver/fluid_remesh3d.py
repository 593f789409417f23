"""Remeshing of the fluid alone in the square channel (3D); the cell
keeps its elements

The 3D counterpart of :mod:`.fluid_remesh` for :class:`.square.SquareFSI`
(prototype). The ALE fluid mesh tangles next to a deformed cell (the
mesh Jacobian falls to zero at D of about 0.025-0.03 on the coarse
preset). :func:`remesh_fluid` builds a new, straight-sided mesh of the
current configuration from

- the cell's own tetrahedra, unchanged in number and connectivity, their
  vertices moved to their current positions ``x = X + d``, and
- a fresh netgen volume mesh of the fluid around them, whose closed
  surface is made of

  - the triangles of the walls, the inlet and the outlet, unchanged
    (the displacement is zero there),
  - the cell's boundary triangles at their current positions,
  - a fresh 2D netgen mesh of each mirror plane (z = 0 and y = z): their
    old triangles slide in the plane and are as distorted near the cell
    as the volume; the new ones keep the boundary edges of the planar
    region (the box edges, the cell's section and the channel axis, its
    fluid vertices at their current positions).

The midpoint nodes of the interface's edges are first moved to the
middle of their curves (:mod:`.midpoint_centring`,
:data:`CENTRE_MIDPOINTS`; the cell's state then changes by the curves'
P2 interpolation error). Otherwise the cell's fields are carried over
element by element, exactly: on each cell element the current position
``x`` and the stress-free position
``X`` (the reference map of :class:`.square.SquareFSI`) are the same P2
functions of the element's barycentric coordinates as before (the old
mesh's curved geometry is P2). The new displacement is zero at the old
vertices (but for the diagonal mirror's penalty leak ``d . n``: the
vertices are projected onto the plane, the leak stays in ``d``), its
edge coefficients carry the curvature of the current configuration; the
reference map is the old one (the first mesh: its geometry); the
continuous P1 solid pressure is copied vertex by vertex. The cell's
rows of the residual are then those of the old mesh: the solid part
and the incompressibility rows agree to rounding (measured); only the
diagonal mirror's penalty ``1e8 mu / h (d.n)(e.n)`` differs, by its
``h`` (curved old faces), which Newton corrects by moving the leak by
about 1e-9 µm. The interface's curvature is spread into the fluid's
displacement by a harmonic extension (:func:`extend_into_fluid`; left
on the interface's fluid elements alone, it put the smallest mesh
Jacobian at 0.39 instead of 0.63 at E = 3 kPa, and the re-solved
motion on another branch). The flow is carried over nodally (P2
velocity at the vertices and edge midpoints, P1 pressure at the
vertices) through the inverse of the old mesh motion, and re-solved
around the fixed shape before the whole problem is solved again.

Netgen must not split the cell's edges in the mirror planes (tried at
several gradings, :data:`MIRROR_GRADINGS`); the box edges it splits
split the kept wall, inlet and outlet triangles next to them, the axis
points the second plane adds split the first plane's triangles there.

Measured on the coarse seed (docs in the report of the prototype): the
transfer keeps D to 2e-10 and the volume to 1e-15; re-solving on the
new fluid mesh moves D by -0.3 % at E = 3 kPa (a new fluid mesh of the
coarse preset, one element across the gap, moves D by up to a few per
cent); the fluid's new tetrahedra have dihedral angles down to 6-18
degrees, the mesh Jacobian after re-solving is 0.6-0.7 (the straight
fluid elements next to the curved interface).
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np

from .fluid_remesh import cell_elements

logger = logging.getLogger(__name__)

#: Reference coordinates of the vertices of NGSolve's tetrahedron and
#: triangle (local vertex i at the i-th point)
_TET_VERTICES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0),
                 (0.0, 0.0, 0.0))
_TRIG_VERTICES = ((1.0, 0.0), (0.0, 1.0), (0.0, 0.0))

#: Local vertex pairs of a tetrahedron's edges (this module's order)
TET_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))

#: Largest segment of a mirror plane's 2D geometry as a multiple of its
#: length (netgen must not split it)
SEGMENT_MAXH_FACTOR = 1.5

#: Mesh grading of the fluid volume
GRADING = 0.3

#: Mesh gradings tried in turn for a mirror plane until netgen splits
#: none of its boundary edges (whether it does depends on the grading,
#: not monotonically: on the coarse seed at E = 3 kPa the plane z = 0
#: had one split edge at 0.3, two at 0.2 and 0.5, none at 1.0; the
#: segments' maxh, 1.5 to 3 times their length, did not matter)
MIRROR_GRADINGS = (0.3, 1.0, 0.5, 0.2, 0.7, 0.4)

#: Move the midpoint nodes of the cell's interface edges to the middle
#: of their curves when remeshing (:mod:`.midpoint_centring`; medium
#: seed cell, session 16: the fresh fluid mesh at 1.5 kPa starts at a
#: smallest Jacobian of 0.78 instead of 0.54, D moves by -0.08 %, and the
#: continuation reaches 1.2 kPa instead of stalling at 1.305)
CENTRE_MIDPOINTS = True

#: Tolerance of "on a plane" relative to the channel's half width
PLANE_TOL = 1e-7

#: Newton iterations of the inverse mesh motion
INVERSE_ITERATIONS = 30

#: Unit normals of the mirror planes pointing out of the domain, and the
#: in-plane unit vector across the channel
_PLANES = {"mirror_z": (np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])),
           "mirror_d": (np.array([0.0, -1.0, 1.0]) / math.sqrt(2),
                        np.array([0.0, 1.0, 1.0]) / math.sqrt(2))}

#: Outward normals of the fluid's flat outer faces
_OUTER = {"inlet": (-1.0, 0.0, 0.0), "outlet": (1.0, 0.0, 0.0),
          "wall": (0.0, 1.0, 0.0)}


def on_plane(points: np.ndarray, name: str, scale: float) -> np.ndarray:
    """Mask of the points (N, 3) on the mirror plane `name`"""
    n = _PLANES[name][0]
    return np.abs(points @ n) < PLANE_TOL * scale


class CellTopology3D:
    """The cell's elements and boundary in a 3D mesh

    Attributes
    ----------
    element_nrs, tets
        Element numbers (M,) and their vertex numbers (M, 4), local order
    vertices
        Vertex numbers of the cell, increasing (N,)
    faces
        Boundary faces of the cell: ``{name: (K, 3) vertex numbers}`` for
        "interface", "mirror_z" and "mirror_d", oriented with the normal
        out of the cell
    """

    def __init__(self, mesh):
        import ngsolve as ng
        self.element_nrs, self.tets = cell_elements(mesh)
        self.vertices = np.unique(self.tets)
        #: sorted vertex triple of each cell face -> opposite vertex
        self.opposite = {}
        for tet in self.tets:
            for k in range(4):
                tri = tuple(sorted(np.delete(tet, k).tolist()))
                self.opposite[tri] = int(tet[k])
        faces: dict[str, list] = {"interface": [], "mirror_z": [],
                                  "mirror_d": []}
        for el in mesh.Elements(ng.BND):
            if el.mat in faces:
                tri = [v.nr for v in el.vertices]
                if tuple(sorted(tri)) in self.opposite:
                    faces[el.mat].append(tri)
        self.faces = {k: np.array(v, dtype=int).reshape(-1, 3)
                      for k, v in faces.items()}


def vertex_values(gf) -> np.ndarray:
    """Values (nv, 3) of a vector H1 field at the mesh's vertices (its
    vertex dofs are its nodal values; 0 where a component has no dof, as
    in a compressed space)"""
    import ngsolve as ng
    vec = gf.vec.FV().NumPy()
    out = np.zeros((gf.space.mesh.nv, 3))
    for i in range(len(out)):
        dofs = np.array(gf.space.GetDofNrs(ng.NodeId(ng.VERTEX, i)))
        out[i, dofs >= 0] = vec[dofs[dofs >= 0]]
    return out


def vertex_positions(model) -> np.ndarray:
    """Current positions (nv, 3) of all mesh vertices: the mesh point
    plus the mesh motion (the displacement, and the wall's slide) [µm]"""
    pts = np.array([v.point for v in model.mesh.vertices])
    disp = vertex_values(model.gf.components[2])
    if getattr(model, "slides", False):
        disp += vertex_values(model.gf.components[5])
    return pts + disp


def cell_nodal_values(model, topo: CellTopology3D) -> dict[str, np.ndarray]:
    """The cell's current (``x``) and stress-free (``X``) positions on each
    of its elements, nodal P2: (M, 10, 3) at the element's vertices and
    the midpoints of the edges :data:`TET_EDGES` [µm]"""
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    ref = getattr(model, "reference_map", None)
    pts = [np.array(p) for p in _TET_VERTICES]
    pts += [0.5 * (pts[i] + pts[j]) for i, j in TET_EDGES]
    ir = ng.IntegrationRule([tuple(p) for p in pts], [1.0] * 10)
    mp = mesh.MapToAllElements(ir, ng.VOL)
    pos = np.asarray(ng.CF((ng.x, ng.y, ng.z))(mp)).reshape(-1, 10, 3)
    disp = np.asarray(d(mp)).reshape(-1, 10, 3)
    X = pos if ref is None else np.asarray(ref(mp)).reshape(-1, 10, 3)
    sel = topo.element_nrs
    return {"x": (pos + disp)[sel], "X": X[sel]}


def _orient(points: np.ndarray, tris: np.ndarray,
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
    links: dict[int, list[int]] = {}
    for (a, b), c in count.items():
        if c == 1:
            links.setdefault(a, []).append(b)
            links.setdefault(b, []).append(a)
    if any(len(v) != 2 for v in links.values()):
        raise ValueError("the mirror region's boundary is not one loop")
    start = min(links)
    loop, prev = [start], None
    while True:
        nxt = [v for v in links[loop[-1]] if v != prev]
        prev = loop[-1]
        if nxt[0] == start:
            break
        loop.append(nxt[0])
    if len(loop) != len(links):
        raise ValueError("the mirror region's boundary has several loops")
    return loop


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


def _with_axis_points(loop: list[int], points: list, axis_x: list[float],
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


class FluidSurface:
    """The closed surface of the fluid region in the current configuration

    Attributes
    ----------
    points
        (P, 3) positions [µm]: the old vertices used (by
        :attr:`old_index`), then the mirror planes' new interior points
    old_index
        ``{old vertex number: index into points}``
    triangles
        ``{boundary name: (K, 3)}`` indices into `points`, normals out of
        the fluid
    quality
        ``{mirror name: (old, new)}`` smallest angle [deg] of the plane's
        fluid triangles before (moved) and after remeshing
    outer_splits
        Points netgen put on the box edges of the mirror planes (the kept
        triangles of the walls, inlet and outlet there are split)
    axis_points
        Points the second plane's mesh put on the channel axis (the first
        plane's triangles there are split)
    """

    def __init__(self, model, topo: CellTopology3D, x_vertex: np.ndarray):
        import ngsolve as ng
        mesh = model.mesh
        spec = model.spec
        a = spec.half_width
        cell_faces = set(topo.opposite)
        outer: dict[str, list] = {k: [] for k in _OUTER}
        mirror: dict[str, list] = {k: [] for k in _PLANES}
        for el in mesh.Elements(ng.BND):
            tri = [v.nr for v in el.vertices]
            if el.mat in outer:
                outer[el.mat].append(tri)
            elif el.mat in mirror and tuple(sorted(tri)) not in cell_faces:
                mirror[el.mat].append(tri)
        points: list[np.ndarray] = []
        self.old_index: dict[int, int] = {}

        def index(v: int) -> int:
            if v not in self.old_index:
                self.old_index[v] = len(points)
                points.append(x_vertex[v])
            return self.old_index[v]

        # the cell's vertices first (old order), then the others
        for v in topo.vertices:
            index(int(v))
        outer_tris = {name: [[index(v) for v in t] for t in lst]
                      for name, lst in outer.items()}
        tris: dict[str, np.ndarray] = {}
        tris["interface"] = np.array(
            [[index(int(v)) for v in t] for t in topo.faces["interface"]])
        ncell = len(topo.vertices)  # the cell's points come first
        self.quality = {}
        self.outer_splits = 0
        ex = np.array([1.0, 0.0, 0.0])
        loops = {name: [index(v) for v in boundary_loop(np.array(lst))]
                 for name, lst in mirror.items()}
        # the planes one after the other: the second one's polygon gets
        # the points netgen put on the channel axis (their common edge)
        # in the first; the points the second one puts there, and those
        # either puts on a box edge, split the triangles next to that edge
        # (a fan from the opposite vertex) in the first plane and the kept
        # faces
        axis_x: list[float] = []
        self.axis_points = 0
        done: dict[str, list] = {}
        for name, base in loops.items():
            _, across = _PLANES[name]
            loop = _with_axis_points(base, points, axis_x, ex, a)
            lp = np.array([points[i] for i in loop])
            xy = np.column_stack([lp[:, 0], lp @ across])
            nxt = np.roll(loop, -1)
            on_axis = np.abs(xy[:, 1]) < PLANE_TOL * a
            cell = [(u < ncell and w < ncell) for u, w in zip(loop, nxt)]
            pts2, tri2, splits = mirror_mesh(xy, spec.h_far, np.array(cell))
            ids = list(loop)
            for p in pts2[len(loop):]:
                ids.append(len(points))
                points.append(p[0] * ex + p[1] * across)
            done[name] = [list(t) for t in np.array(ids)[tri2]]
            for k, inner in splits.items():
                u, w = ids[k], ids[(k + 1) % len(loop)]
                inner = [ids[q] for q in inner]
                if on_axis[k] and on_axis[(k + 1) % len(loop)]:
                    axis_x += [float(points[q][0]) for q in inner]
                    self.axis_points += len(inner)
                    for other in done:
                        if other != name:
                            done[other] = split_triangles(done[other], u, w,
                                                          inner)
                else:
                    self.outer_splits += len(inner)
                for oname in outer_tris:
                    outer_tris[oname] = split_triangles(outer_tris[oname],
                                                        u, w, inner)
        allp = np.array(points)
        for name, lst in done.items():
            tris[name] = np.array(lst)
            self.quality[name] = (min_angle(x_vertex[np.array(mirror[name])]),
                                  min_angle(allp[tris[name]]))
        for name, lst in outer_tris.items():
            tris[name] = np.array(lst)
        self.points = np.array(points)
        # normals out of the fluid
        normals = {k: np.array(v) for k, v in _OUTER.items()}
        normals.update({k: v[0] for k, v in _PLANES.items()})
        for name in list(tris):
            if name == "interface":
                continue
            tris[name] = _orient(self.points, tris[name],
                                 np.tile(normals[name], (len(tris[name]), 1)))
        # the interface: towards the cell's vertex opposite each face
        inv = {i: v for v, i in self.old_index.items()}
        opp = np.array([x_vertex[topo.opposite[tuple(sorted(
            inv[int(i)] for i in t))]] for t in tris["interface"]])
        centre = self.points[tris["interface"]].mean(axis=1)
        tris["interface"] = _orient(self.points, tris["interface"],
                                    opp - centre)
        self.triangles = tris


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


#: Vertex order of netgen's surface elements from a triangle whose
#: right-hand normal points out of the fluid
_NETGEN_ORDER = [0, 1, 2]

#: Face descriptors of the fluid's surface (name, index)
_FLUID_BCS = ("inlet", "outlet", "wall", "interface", "mirror_z", "mirror_d")


def fluid_volume_mesh(surface: FluidSurface, maxh: float):
    """Netgen's tetrahedra of the fluid inside the closed `surface`

    Returns
    -------
    points, tets
        All points (P', 3) [µm]: ``surface.points`` first (unchanged),
        then netgen's interior points; the fluid's tetrahedra (K, 4)
        (netgen's orientation)
    """
    from netgen.meshing import Element2D, FaceDescriptor, Mesh, MeshPoint, Pnt
    from scipy.spatial import cKDTree
    ngm = Mesh(dim=3)
    used = np.unique(np.concatenate([t.ravel() for t in
                                     surface.triangles.values()]))
    ids = {int(i): ngm.Add(MeshPoint(Pnt(*map(float, surface.points[i]))))
           for i in used}
    for k, name in enumerate(_FLUID_BCS, start=1):
        ngm.Add(FaceDescriptor(surfnr=k, domin=1, domout=0, bc=k))
        ngm.SetBCName(k - 1, name)
        for t in surface.triangles[name]:
            # netgen's surface elements: normal out of the domain "domin"
            ngm.Add(Element2D(k, [ids[int(v)] for v in t[_NETGEN_ORDER]]))
    ngm.GenerateVolumeMesh(maxh=maxh, grading=GRADING)
    pts = np.array([[p[0], p[1], p[2]] for p in ngm.Points()])
    tets = np.array([[v.nr - 1 for v in el.vertices]
                     for el in ngm.Elements3D()], dtype=int)
    if len(tets) == 0:
        raise RuntimeError("netgen made no fluid tetrahedra")
    nsurf = sum(len(t) for t in surface.triangles.values())
    if len(ngm.Elements2D()) != nsurf:
        raise RuntimeError("netgen changed the fluid's surface mesh")
    # netgen's points: the surface's (matched by position) and new ones
    scale = np.max(np.abs(surface.points)) + 1.0
    dist, idx = cKDTree(surface.points[used]).query(pts)
    old = dist < 1e-9 * scale
    if old.sum() != len(used):
        raise RuntimeError("netgen moved the fluid's surface points")
    number = np.empty(len(pts), dtype=int)
    number[old] = used[idx[old]]
    number[~old] = len(surface.points) + np.arange((~old).sum())
    all_pts = np.concatenate([surface.points, pts[~old]])
    return all_pts, number[tets]


def merged_mesh(topo: CellTopology3D, surface: FluidSurface,
                fluid_points: np.ndarray, fluid_tets: np.ndarray):
    """One straight-sided NGSolve mesh of the cell's old tetrahedra and the
    fluid's new ones; its first vertices are the cell's, in their old
    order (vertex ``i`` is ``surface.points[i]``)"""
    import ngsolve as ng
    from netgen.meshing import Element2D, Element3D, Mesh, MeshPoint, Pnt
    ngm = Mesh(dim=3)
    ids = [ngm.Add(MeshPoint(Pnt(*map(float, p)))) for p in fluid_points]
    fluid_idx = ngm.AddRegion("fluid", dim=3)
    cell_idx = ngm.AddRegion("cell", dim=3)
    for tet in topo.tets:
        ngm.Add(Element3D(cell_idx, [ids[surface.old_index[int(v)]]
                                     for v in tet]))
    for tet in fluid_tets:
        ngm.Add(Element3D(fluid_idx, [ids[int(v)] for v in tet]))
    regions = [(name, fluid_idx, cell_idx if name == "interface" else 0)
               for name in _FLUID_BCS]
    regions += [("cell " + name, cell_idx, 0) for name in _PLANES]
    for name, inside, outside in regions:
        fd = ngm.AddRegion(name.split()[-1], dim=2)
        desc = ngm.FaceDescriptors()[fd - 1]
        desc.domin, desc.domout = inside, outside
        if name.startswith("cell "):
            tris = topo.faces[name.split()[-1]]
            tris = np.array([[surface.old_index[int(v)] for v in t]
                             for t in tris])
            tris = _orient(fluid_points, tris, np.tile(
                _PLANES[name.split()[-1]][0], (len(tris), 1)))
        else:
            tris = surface.triangles[name]
        for t in tris:
            ngm.Add(Element2D(fd, [ids[int(v)] for v in t[_NETGEN_ORDER]]))
    return ng.Mesh(ngm)


def _edge_table(mesh) -> dict[tuple[int, int], int]:
    return {tuple(sorted(v.nr for v in e.vertices)): e.nr for e in mesh.edges}


def edge_shape_at_midpoint(mesh) -> float:
    """Value of NGSolve's quadratic H1 edge shape function at the edge's
    midpoint (measured on the first edge of `mesh`, straight sided; the
    same for every order-2 H1 space)"""
    import ngsolve as ng
    space = ng.H1(mesh, order=2)
    gf = ng.GridFunction(space)
    edge = mesh.edges[0]
    dofs = list(space.GetDofNrs(ng.NodeId(ng.EDGE, edge.nr)))
    gf.vec.FV().NumPy()[dofs[0]] = 1.0
    a, b = (np.array(mesh.vertices[v.nr].point) for v in edge.vertices)
    m = 0.5 * (a + b)
    val = float(np.asarray(gf(mesh(*m))).ravel()[0])
    if abs(val) < 1e-6:
        raise RuntimeError("the edge shape function vanishes at the midpoint")
    return val


def set_p2_nodal(gf, vertex_values: dict[int, np.ndarray],
                 edge_values: dict[tuple[int, int], np.ndarray],
                 shape_mid: float) -> None:
    """Set the vertex and edge dofs of an order-2 (vector) H1 field from
    its values at vertices (``{vertex nr: value}``) and edge midpoints
    (``{(a, b) sorted vertex nrs: value}``) of a straight mesh; other
    dofs are left as they are"""
    import ngsolve as ng
    space = gf.space
    vec = gf.vec.FV().NumPy()
    edges = _edge_table(space.mesh)
    for v, val in vertex_values.items():
        vec[list(space.GetDofNrs(ng.NodeId(ng.VERTEX, int(v))))] = val
    for (a, b), val in edge_values.items():
        bubble = val - 0.5 * (vertex_values[a] + vertex_values[b])
        dofs = list(space.GetDofNrs(ng.NodeId(ng.EDGE, edges[(a, b)])))
        vec[dofs] = bubble / shape_mid


def inverse_motion(model, x: np.ndarray) -> np.ndarray:
    """Points y of the model's mesh with ``y + d(y) = x`` (Newton), d
    the mesh motion"""
    import ngsolve as ng
    cf = ng.CF(model.mesh_motion())
    a, L = model.spec.half_width, model.spec.half_length
    eps = 1e-12 * a

    def clip(y):
        y = y.copy()
        y[:, 0] = np.clip(y[:, 0], -L + eps, L - eps)
        y[:, 1] = np.clip(y[:, 1], eps, a - eps)
        y[:, 2] = np.clip(y[:, 2], 0.0, y[:, 1])
        return y

    def evaluate(y):
        mp = model.mesh(y[:, 0].copy(), y[:, 1].copy(), y[:, 2].copy())
        return np.asarray(cf(mp)).reshape(len(y), 12)

    y = clip(x - evaluate(clip(x))[:, :3])
    for _ in range(INVERSE_ITERATIONS):
        vals = evaluate(y)
        res = y + vals[:, :3] - x
        if np.max(np.abs(res)) < 1e-10 * a:
            break
        jac = vals[:, 3:].reshape(-1, 3, 3) + np.eye(3)
        y = clip(y - np.linalg.solve(jac, res[..., None])[..., 0])
    else:
        logger.warning("inverse mesh motion: residual %.1e um",
                       np.max(np.abs(res)))
    return y


def transfer_flow(old, new, surface: FluidSurface) -> None:
    """The flow of `old` as initial guess on `new` (same physics)

    Velocity (P2: at the new fluid vertices and edge midpoints) and fluid
    pressure (P1: at the vertices) evaluated in the current configuration
    through the inverse mesh motion of `old`; the interface vertices keep
    their old pressure; the Dirichlet values of `new` are kept.
    """
    import ngsolve as ng
    from scipy.spatial import cKDTree
    mesh = new.mesh
    verts, edges = set(), set()
    for el in mesh.Elements(ng.VOL):
        if el.mat == "fluid":
            vs = [v.nr for v in el.vertices]
            verts.update(vs)
            for i in range(4):
                for j in range(i + 1, 4):
                    edges.add((min(vs[i], vs[j]), max(vs[i], vs[j])))
    verts, edges = sorted(verts), sorted(edges)
    pos = np.array([v.point for v in mesh.vertices])
    x = np.concatenate([pos[verts], 0.5 * (pos[[a for a, _ in edges]]
                                           + pos[[b for _, b in edges]])])
    y = inverse_motion(old, x)
    speed = old.speed()
    comp = old.gf.components
    in_cell = ng.CF([1.0 if m == "cell" else 0.0
                     for m in old.mesh.GetMaterials()])
    cf = ng.CF((comp[0] + speed * old.lift, comp[1], in_cell))
    vals = np.asarray(cf(old.mesh(y[:, 0].copy(), y[:, 1].copy(),
                                  y[:, 2].copy()))).reshape(len(y), 5)
    u, p, cell = vals[:, :3], vals[:, 3], vals[:, 4] > 0.5
    u[cell] = (speed, 0.0, 0.0)
    if cell.any() and (~cell).any():
        _, near = cKDTree(x[~cell]).query(x[cell])
        p[cell] = p[~cell][near]
    nv = len(verts)
    # the interface vertices (the cell's, numbered first): their old
    # pressure, at the same material point
    back = {i: v for v, i in surface.old_index.items()}
    P_old = comp[1]
    n_cell_vertices = len({v.nr for el in mesh.Elements(ng.VOL)
                           if el.mat == "cell" for v in el.vertices})
    for k, v in enumerate(verts):
        if v < n_cell_vertices:
            dofs = list(P_old.space.GetDofNrs(ng.NodeId(ng.VERTEX,
                                                        back[v])))
            p[k] = P_old.vec.FV().NumPy()[dofs[0]]
    ugf = new.gf.components[0]
    free = ugf.space.FreeDofs()
    keep = ugf.vec.FV().NumPy().copy()
    lift = new.lift.vec.FV().NumPy()
    shape_mid = edge_shape_at_midpoint(mesh)
    set_p2_nodal(ugf, dict(zip(verts, u[:nv])),
                 dict(zip(edges, u[nv:])), shape_mid)
    vec = ugf.vec.FV().NumPy()
    vec -= speed * lift
    fixed = np.array([not free[i] for i in range(len(vec))])
    vec[fixed] = keep[fixed]
    pgf = new.gf.components[1]
    pvec = pgf.vec.FV().NumPy()
    for v, val in zip(verts, p[:nv]):
        pvec[list(pgf.space.GetDofNrs(ng.NodeId(ng.VERTEX, v)))] = val
    new.gf.components[4].vec[0] = speed


def extend_into_fluid(model) -> None:
    """Replace the fluid part of the displacement by the harmonic
    extension of its values on the cell (the curvature of the interface,
    which the transfer puts on the interface edges alone)

    Laplace's equation per component on the fluid, the cell's dofs and
    the model's Dirichlet values fixed, the diagonal mirror's
    ``d . n = 0`` by the model's penalty.
    """
    import ngsolve as ng
    from .square import MIRROR_NORMALS, MIRROR_PENALTY, sparse_inverse
    mesh = model.mesh
    d = model.gf.components[2]
    D = d.space
    u, v = D.TnT()
    a = ng.BilinearForm(D)
    a += ng.InnerProduct(ng.Grad(u), ng.Grad(v)) * ng.dx(
        definedon=mesh.Materials("fluid"))
    if "mirror_d" in set(mesh.GetBoundaries()):
        n = ng.CF(MIRROR_NORMALS["mirror_d"])
        a += (MIRROR_PENALTY / ng.specialcf.mesh_size * (u * n) * (v * n)
              * ng.ds(definedon=mesh.Boundaries("mirror_d")))
    a.Assemble()
    free = ng.BitArray(D.FreeDofs())
    for el in mesh.Elements(ng.VOL):
        if el.mat == "cell":
            for dof in D.GetDofNrs(el):
                if dof >= 0:
                    free[dof] = False
    res = d.vec.CreateVector()
    res.data = a.mat * d.vec
    d.vec.data -= sparse_inverse(a.mat, free, model.inverses) * res


def remesh_fluid(model, solve: bool = True, smooth: bool = True,
                 centre: bool | None = None):
    """A new model on a mesh of the current configuration of `model`,
    the cell's elements kept (see the module docstring)

    Parameters
    ----------
    solve
        Re-solve the flow around the fixed shape (not yet the coupled
        problem)
    smooth
        Spread the interface's curvature into the fluid's displacement
        (:func:`extend_into_fluid`) instead of leaving it to the fluid
        elements at the interface
    centre
        Move the midpoint nodes of the interface's edges to the middle of
        their curves first (:func:`.midpoint_centring.centre_midpoints`;
        default :data:`CENTRE_MIDPOINTS`): the cell's state is then
        carried over up to the curves' P2 interpolation error

    Returns
    -------
    new_model
        Same scene and mesh sizes, the cell's state carried over exactly,
        the flow transferred; its attribute ``remesh_info`` holds the
        sizes, the mirror planes' triangle quality and the timings
    """
    import ngsolve as ng
    from .square import SquareFSI
    if model.domain != "eighth":
        raise NotImplementedError("fluid remeshing of the eighth channel "
                                  "only (mirror planes z = 0 and y = z)")
    t0 = time.perf_counter()
    centre = CENTRE_MIDPOINTS if centre is None else centre
    topo = CellTopology3D(model.mesh)
    nodal = cell_nodal_values(model, topo)
    if centre:
        from .midpoint_centring import centre_midpoints
        nodal = centre_midpoints(topo.tets, nodal, topo.faces["interface"])
    x_vertex = vertex_positions(model)
    x_true = x_vertex.copy()
    a = model.spec.half_width
    # the mesh's vertices on the mirror planes exactly on them (the
    # diagonal mirror holds d.n = 0 by a penalty only: the leak stays in
    # the cell's new displacement)
    orig = np.array([v.point for v in model.mesh.vertices])
    on_d = on_plane(orig, "mirror_d", a)
    n_d = _PLANES["mirror_d"][0]
    x_vertex[on_d] -= np.outer(x_vertex[on_d] @ n_d, n_d)
    x_vertex[on_plane(orig, "mirror_z", a), 2] = 0.0
    surface = FluidSurface(model, topo, x_vertex)
    t1 = time.perf_counter()
    fpts, ftets = fluid_volume_mesh(surface, model.spec.h_far)
    t2 = time.perf_counter()
    mesh = merged_mesh(topo, surface, fpts, ftets)
    # the cell's P2 fields on the new (straight) cell: nodal values
    ncell = len(topo.vertices)
    new_nr = {int(v): surface.old_index[int(v)] for v in topo.vertices}
    X_vert, X_edge, d_vert, d_edge = {}, {}, {}, {}
    for tet, xv, Xv in zip(topo.tets, nodal["x"], nodal["X"]):
        nt = [new_nr[int(v)] for v in tet]
        for j, v in enumerate(nt):
            X_vert[v] = Xv[j]
            # zero but for the diagonal mirror's leak d.n (the vertices
            # are projected onto the plane): the penalty's reaction,
            # 1e8 mu / h (d.n), is kept
            d_vert[v] = x_true[int(tet[j])] - fpts[v]
        for k, (i, j) in enumerate(TET_EDGES):
            key = (min(nt[i], nt[j]), max(nt[i], nt[j]))
            X_edge[key] = Xv[4 + k]
            straight = 0.5 * (fpts[nt[i]] + fpts[nt[j]])
            d_edge[key] = xv[4 + k] - straight
    Xgf = ng.GridFunction(ng.VectorH1(mesh, order=2))
    shape_mid = edge_shape_at_midpoint(mesh)
    set_p2_nodal(Xgf, X_vert, X_edge, shape_mid)
    new = SquareFSI(model.scene, spec=model.spec, domain=model.domain,
                    reference_map=lambda m: Xgf, mesh=mesh)
    new._mu.Set(model._mu.Get())
    new._power.Set(model._power.Get())
    new.residual_scale = model.residual_scale
    new.set_inflow()
    d_new = new.gf.components[2]
    set_p2_nodal(d_new, d_vert, d_edge, shape_mid)
    # the solid pressure, vertex by vertex
    ps_old, ps_new = model.gf.components[3], new.gf.components[3]
    po, pn = ps_old.vec.FV().NumPy(), ps_new.vec.FV().NumPy()
    for v in topo.vertices:
        src = list(ps_old.space.GetDofNrs(ng.NodeId(ng.VERTEX, int(v))))
        dst = list(ps_new.space.GetDofNrs(ng.NodeId(ng.VERTEX,
                                                    new_nr[int(v)])))
        pn[dst] = po[src]
    j_straight = new.min_jacobian()
    if smooth:
        extend_into_fluid(new)
    transfer_flow(model, new, surface)
    t3 = time.perf_counter()
    new.remesh_info = {
        "ne": mesh.ne, "nv": mesh.nv, "ndof": new.X.ndof,
        "cell_vertices": ncell, "fluid_tets": len(ftets),
        "mirror_min_angle": surface.quality,
        "outer_splits": surface.outer_splits,
        "axis_points": surface.axis_points,
        "fluid_min_angle_new": fluid_min_dihedral(fpts, ftets),
        "min_jacobian_transferred": (j_straight, new.min_jacobian()),
        "seconds": {"surface": t1 - t0, "volume": t2 - t1,
                    "model+transfer": t3 - t2}}
    if solve:
        rep = new.newton(maxit=30, freedofs=new.flow_dofs())
        new.remesh_info["flow_solve"] = rep
    return new


def fluid_min_dihedral(points: np.ndarray, tets: np.ndarray) -> float:
    """Smallest dihedral angle [deg] of tetrahedra (K, 4)"""
    p = points[tets]
    best = 180.0
    for i in range(4):
        for j in range(i + 1, 4):
            k, m = [q for q in range(4) if q not in (i, j)]
            e = p[:, j] - p[:, i]
            n1 = np.cross(e, p[:, k] - p[:, i])
            n2 = np.cross(e, p[:, m] - p[:, i])
            c = np.einsum("ki,ki->k", n1, n2) / (
                np.linalg.norm(n1, axis=1) * np.linalg.norm(n2, axis=1))
            best = min(best, float(np.degrees(np.arccos(
                np.clip(c, -1, 1))).min()))
    return best


#: Samples per interface edge of :func:`interface_section`
SECTION_SAMPLES = 64


def interface_section(model, direction: tuple[float, float]) -> np.ndarray:
    """Current contour of the cell in a mirror plane, from its boundary
    edges in that plane (any mesh, curved or remeshed)

    Parameters
    ----------
    direction
        (1, 0): the plane z = 0; (1, 1)/sqrt 2: the diagonal y = z

    Returns
    -------
    contour
        (x, rho) from the rear (smaller x) to the front axis point,
        rho the distance from the axis along `direction` [µm]
    """
    import ngsolve as ng
    cy, cz = direction
    name = "mirror_z" if abs(cz) < 1e-12 else "mirror_d"
    mesh = model.mesh
    orig = np.array([v.point for v in mesh.vertices])
    onp = on_plane(orig, name, model.spec.half_width)
    t = np.linspace(0.0, 1.0, SECTION_SAMPLES + 1)
    rule = []
    pairs = ((0, 1), (1, 2), (2, 0))
    ref = [np.array(p) for p in _TRIG_VERTICES]
    for i, j in pairs:
        rule += [tuple((1 - s) * ref[i] + s * ref[j]) for s in t]
    ir = ng.IntegrationRule(rule, [1.0] * len(rule))
    mp = mesh.MapToAllElements(ir, ng.BND)
    d = model.gf.components[2]
    cur = (np.asarray(ng.CF((ng.x, ng.y, ng.z))(mp))
           + np.asarray(d(mp))).reshape(-1, 3, len(t), 3)
    pieces = {}
    for el in mesh.Elements(ng.BND):
        if el.mat != "interface":
            continue
        vs = [v.nr for v in el.vertices]
        for k, (i, j) in enumerate(pairs):
            if onp[vs[i]] and onp[vs[j]]:
                pieces[(vs[i], vs[j])] = cur[el.nr, k]
    links: dict[int, list[int]] = {}
    for a, b in pieces:
        links.setdefault(a, []).append(b)
        links.setdefault(b, []).append(a)
    ends = [v for v, nb in links.items() if len(nb) == 1]
    start = min(ends, key=lambda v: orig[v, 0] + 0 * v)
    chain, prev = [start], None
    while len(chain) < len(links):
        nxt = [v for v in links[chain[-1]] if v != prev]
        prev = chain[-1]
        chain.append(nxt[0])
    out = []
    for a, b in zip(chain[:-1], chain[1:]):
        seg = pieces[(a, b)] if (a, b) in pieces else pieces[(b, a)][::-1]
        out.append(seg if not out else seg[1:])
    pts = np.concatenate(out)
    if pts[0, 0] > pts[-1, 0]:
        pts = pts[::-1]
    rho = pts[:, 1] * cy + pts[:, 2] * cz
    rho[[0, -1]] = 0.0
    return np.column_stack([pts[:, 0], np.clip(rho, 0.0, None)])

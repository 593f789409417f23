"""Bisection of the cell's tetrahedra where its interface bends, with the
P2 fields carried over exactly (3D, for :mod:`.fluid_remesh3d`)

A fluid remeshing keeps the cell's elements. When the cell deforms
strongly, its surface bends within single elements (the medium seed
cell's rear rim at 1.3 kPa: the midpoint of an interface edge lies 0.155
of the edge's length off its chord, against 0.06 on the sphere), and the
fresh fluid tetrahedra next to such edges start distorted.
:func:`refine_bent_edges` bisects those edges before the fluid is
remeshed around the cell.

An edge is bisected in every tetrahedron that holds it (the mesh stays
conforming without a closure step); a tetrahedron whose longest edge
(current configuration) is another one has that edge bisected first
(Rivara's longest-edge refinement, which keeps the elements' shapes).
Each child's nodal P2 values (vertices and edge midpoints) are the
parent's P2 polynomial at the child's nodes, so the refined fields are
the old ones exactly; the vertex values of the continuous P1 fields (the
pressures) are interpolated linearly along the bisected edge, exact as
well.
"""
from __future__ import annotations

import numpy as np

#: Local vertex pairs of a tetrahedron's edges, in the order of the
#: nodal arrays (the same as :data:`.fluid_remesh3d._TET_EDGES`)
TET_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))

#: An interface edge is bisected when its midpoint lies farther than this
#: fraction of its length from its chord (current configuration); the
#: sphere of the medium preset has 0.06 at most
BENT_EDGE_OFFSET = 0.1

#: Bisections of one refinement at most (Rivara's propagation included)
MAX_BISECTIONS = 2000


def p2_weights(bary: np.ndarray) -> np.ndarray:
    """Weights (K, 10) of the nodal P2 values (4 vertices, then the edge
    midpoints of :data:`TET_EDGES`) at points with barycentric
    coordinates `bary` (K, 4)"""
    lam = np.asarray(bary, dtype=float)
    w = np.empty((len(lam), 10))
    w[:, :4] = lam * (2 * lam - 1)
    for k, (i, j) in enumerate(TET_EDGES):
        w[:, 4 + k] = 4 * lam[:, i] * lam[:, j]
    return w


def _child_weights(i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Weights (10, 10) of each child's nodal values in its parent's,
    for the bisection of local edge (i, j): child A has vertex j moved
    to the midpoint, child B vertex i"""
    out = []
    for moved in (j, i):
        verts = np.eye(4)
        verts[moved] = 0.5 * (np.eye(4)[i] + np.eye(4)[j])
        nodes = [verts[k] for k in range(4)]
        nodes += [0.5 * (verts[a] + verts[b]) for a, b in TET_EDGES]
        out.append(p2_weights(np.array(nodes)))
    return out[0], out[1]


_CHILD_WEIGHTS = {(i, j): _child_weights(i, j) for i, j in TET_EDGES}


class CellRefinement:
    """The cell's tetrahedra and nodal fields, refined by edge bisection

    Parameters
    ----------
    tets
        Vertex numbers (M, 4) of the cell's tetrahedra
    fields
        ``{name: (M, 10, 3)}`` nodal P2 vector fields per tetrahedron
        (vertices, then edge midpoints in :data:`TET_EDGES` order); the
        field "x" (current positions [µm]) measures the edges
    faces
        ``{name: (K, 3)}`` boundary triangles of the cell (oriented)
    vertex_data
        ``{name: (nv, ...)}`` values at all vertex numbers of continuous
        P1 fields (and straight-mesh positions), extended linearly to new
        vertices (the P2 fields' values there are in `fields`)
    nv
        Number of vertices: new vertices are numbered from it

    Attributes
    ----------
    bisections
        ``[(a, b, m)]``: edge (a, b) was split at the new vertex m, in
        order
    """

    def __init__(self, tets: np.ndarray, fields: dict[str, np.ndarray],
                 faces: dict[str, np.ndarray],
                 vertex_data: dict[str, np.ndarray], nv: int):
        self.tets = [list(map(int, t)) for t in tets]
        self.fields = {k: list(np.asarray(v, dtype=float))
                       for k, v in fields.items()}
        self.faces = {k: [list(map(int, t)) for t in v]
                      for k, v in faces.items()}
        self.vertex_data = {k: list(np.asarray(v, dtype=float))
                            for k, v in vertex_data.items()}
        self.nv = nv
        self.bisections: list[tuple[int, int, int]] = []
        self._edge_tets: dict[tuple[int, int], set[int]] = {}
        for k, t in enumerate(self.tets):
            self._index(k, t)

    def _index(self, k: int, tet: list[int]) -> None:
        for i, j in TET_EDGES:
            key = (min(tet[i], tet[j]), max(tet[i], tet[j]))
            self._edge_tets.setdefault(key, set()).add(k)

    def _unindex(self, k: int, tet: list[int]) -> None:
        for i, j in TET_EDGES:
            key = (min(tet[i], tet[j]), max(tet[i], tet[j]))
            self._edge_tets[key].discard(k)
            if not self._edge_tets[key]:
                del self._edge_tets[key]

    def edge_length(self, k: int, i: int, j: int) -> float:
        x = self.fields["x"][k]
        return float(np.linalg.norm(x[i] - x[j]))

    def longest_edge(self, k: int) -> tuple[int, int]:
        """Sorted vertex numbers of tetrahedron k's longest edge"""
        tet = self.tets[k]
        i, j = max(TET_EDGES, key=lambda e: self.edge_length(k, *e))
        return min(tet[i], tet[j]), max(tet[i], tet[j])

    def has_edge(self, a: int, b: int) -> bool:
        return (min(a, b), max(a, b)) in self._edge_tets

    def bisect(self, a: int, b: int) -> None:
        """Bisect edge (a, b), the longest edges of its tetrahedra first
        (no-op when the edge is gone, split by an earlier bisection)"""
        key = (min(a, b), max(a, b))
        guard = 0
        while key in self._edge_tets:
            other = [self.longest_edge(k) for k in self._edge_tets[key]]
            other = [e for e in other if e != key]
            if not other:
                break
            self.bisect(*other[0])
            guard += 1
            if guard > MAX_BISECTIONS:
                raise RuntimeError("longest-edge bisection did not end")
        if key not in self._edge_tets:
            return
        if len(self.bisections) >= MAX_BISECTIONS:
            raise RuntimeError(f"more than {MAX_BISECTIONS} bisections")
        self._split(*key)

    def _split(self, a: int, b: int) -> None:
        m = self.nv
        self.nv += 1
        for data in self.vertex_data.values():
            data.append(0.5 * (data[a] + data[b]))
        for k in sorted(self._edge_tets[(a, b)]):
            tet = self.tets[k]
            i, j = sorted((tet.index(a), tet.index(b)))
            wa, wb = _CHILD_WEIGHTS[(i, j)]
            child_a, child_b = list(tet), list(tet)
            child_a[j], child_b[i] = m, m
            self._unindex(k, tet)
            self.tets[k] = child_a
            self._index(k, child_a)
            self.tets.append(child_b)
            self._index(len(self.tets) - 1, child_b)
            for name, vals in self.fields.items():
                parent = vals[k]
                vals[k] = wa @ parent
                vals.append(wb @ parent)
        for name, tris in self.faces.items():
            out = []
            for t in tris:
                if a in t and b in t:
                    out.append([m if v == b else v for v in t])
                    out.append([m if v == a else v for v in t])
                else:
                    out.append(t)
            self.faces[name] = out
        self.bisections.append((a, b, m))

    def arrays(self):
        """tets (M', 4), fields {name: (M', 10, 3)}, faces {name: (K', 3)},
        vertex data {name: (nv', ...)}"""
        return (np.array(self.tets, dtype=int),
                {k: np.array(v) for k, v in self.fields.items()},
                {k: np.array(v, dtype=int).reshape(-1, 3)
                 for k, v in self.faces.items()},
                {k: np.array(v) for k, v in self.vertex_data.items()})


def edge_offsets(tets: np.ndarray, x: np.ndarray,
                 faces: np.ndarray) -> dict[tuple[int, int], float]:
    """Distance of the midpoint of each edge of the triangles `faces`
    (K, 3) from its chord over the edge's length

    Parameters
    ----------
    tets, x
        The cell's tetrahedra (M, 4) and their nodal current positions
        (M, 10, 3) [µm]

    Returns
    -------
    ``{(a, b) sorted vertex numbers: offset}``
    """
    wanted = {(min(t[i], t[j]), max(t[i], t[j]))
              for t in faces for i, j in ((0, 1), (1, 2), (0, 2))}
    offset: dict[tuple[int, int], float] = {}
    for tet, xv in zip(tets, x):
        for k, (i, j) in enumerate(TET_EDGES):
            key = (min(tet[i], tet[j]), max(tet[i], tet[j]))
            if key in wanted and key not in offset:
                off = xv[4 + k] - 0.5 * (xv[i] + xv[j])
                offset[key] = float(np.linalg.norm(off)
                                    / np.linalg.norm(xv[j] - xv[i]))
    return offset


def bent_edges(tets: np.ndarray, x: np.ndarray, faces: np.ndarray,
               threshold: float | None = None) -> list[tuple[int, int]]:
    """The edges of `faces` whose offset (:func:`edge_offsets`) exceeds
    `threshold` (default :data:`BENT_EDGE_OFFSET`), the most bent first"""
    threshold = BENT_EDGE_OFFSET if threshold is None else threshold
    offset = edge_offsets(tets, x, faces)
    return sorted((e for e, o in offset.items() if o > threshold),
                  key=lambda e: -offset[e])


def _p2_edge(ends_a: np.ndarray, ends_b: np.ndarray, mid: np.ndarray,
             t: np.ndarray) -> np.ndarray:
    """Points (K, 3) at parameters `t` (K,) of P2 edges given by their end
    and midpoint values (K, 3)"""
    t = t[:, None]
    return (ends_a * (1 - t) * (1 - 2 * t) + ends_b * t * (2 * t - 1)
            + mid * 4 * t * (1 - t))


def centre_midpoints(tets: np.ndarray, fields: dict[str, np.ndarray],
                     faces: np.ndarray) -> dict[str, np.ndarray]:
    """The cell's P2 fields with the midpoint node of each edge of the
    triangles `faces` moved along its edge to the point of the current
    curve (field "x") that projects onto the chord's middle

    A cell's surface is sheared along itself as it deforms: the material
    point at an edge's midpoint node moves along the curve away from the
    middle (the medium seed cell at 1.5 kPa: 0.12 of the edge's length on
    its rear shoulder). The fluid's displacement on the interface is the
    same P2 function, and its fresh tetrahedra there start with a mesh
    Jacobian of ``1 - 4 * 0.12``. The curve is re-parametrised: the new
    node is the old curve's point at the parameter ``t*`` with
    ``(x(t*) - x_a) . (x_b - x_a) = |x_b - x_a|^2 / 2``, and every field
    (the stress-free positions "X" too: the material point now there) is
    evaluated at ``t*``. The curve through the three nodes changes by the
    P2 interpolation error of the old one, reparametrised.

    Parameters
    ----------
    tets, fields
        The cell's tetrahedra (M, 4) and nodal P2 fields ``{name: (M, 10,
        3)}`` (:class:`CellRefinement`)
    faces
        Triangles (K, 3) whose edges are re-centred

    Returns
    -------
    fields
        New arrays (the old ones are left as they are)
    """
    wanted = {(min(t[i], t[j]), max(t[i], t[j]))
              for t in faces for i, j in ((0, 1), (1, 2), (0, 2))}
    slots = []  # (element, local edge, flipped)
    keys = []
    for k, tet in enumerate(tets):
        for e, (i, j) in enumerate(TET_EDGES):
            key = (min(tet[i], tet[j]), max(tet[i], tet[j]))
            if key in wanted:
                slots.append((k, e, tet[i] != key[0]))
                keys.append(key)
    if not slots:
        return {name: v.copy() for name, v in fields.items()}
    first = {}
    for n, key in enumerate(keys):
        first.setdefault(key, n)
    uniq = sorted(first, key=first.get)
    rows = np.array([first[key] for key in uniq])
    el = np.array([s[0] for s in slots])
    ed = np.array([s[1] for s in slots])
    flip = np.array([s[2] for s in slots])
    ii = np.array([TET_EDGES[e][0] for e in ed])
    jj = np.array([TET_EDGES[e][1] for e in ed])
    # each edge's values oriented from its smaller vertex number
    lo = np.where(flip, jj, ii)
    hi = np.where(flip, ii, jj)

    def nodes(field):
        return field[el, lo], field[el, hi], field[el, 4 + ed]

    xa, xb, xm = (v[rows] for v in nodes(fields["x"]))
    chord = xb - xa
    target = 0.5 * np.einsum("ki,ki->k", chord, chord)
    t_lo, t_hi = np.zeros(len(rows)), np.ones(len(rows))
    for _ in range(60):
        t = 0.5 * (t_lo + t_hi)
        s = np.einsum("ki,ki->k", _p2_edge(xa, xb, xm, t) - xa, chord)
        below = s < target
        t_lo = np.where(below, t, t_lo)
        t_hi = np.where(below, t_hi, t)
    t_edge = dict(zip(uniq, 0.5 * (t_lo + t_hi)))
    t_slot = np.array([t_edge[key] for key in keys])
    out = {}
    for name, field in fields.items():
        new = field.copy()
        fa, fb, fm = nodes(field)
        new[el, 4 + ed] = _p2_edge(fa, fb, fm, t_slot)
        out[name] = new
    return out

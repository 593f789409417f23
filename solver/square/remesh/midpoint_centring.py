"""The midpoint nodes of the cell's interface edges moved to the middle
of their curves (3D, for :mod:`.remesh_fluid`)

A fluid remeshing keeps the cell's elements and puts the curvature of
the cell's surface into the P2 displacement of its edges. The cell's
surface is also sheared along itself as it deforms: the material point
at an edge's midpoint node moves along the curve away from the middle
(the medium seed cell at 1.5 kPa: 0.12 of the edge's length on its rear
shoulder, in the plane z = 0). The fluid's displacement on the interface
is the same P2 function, and the fresh fluid tetrahedra there start with
a mesh Jacobian of about ``1 - 4 * 0.12``. :func:`centre_midpoints`
re-parametrises those curves.
"""
from __future__ import annotations

import numpy as np

from ...core.topology import TET_EDGES

#: Bisection steps of the parameter of an edge's middle (2^-60)
_BISECTIONS = 60


def _edge_keys(tets: np.ndarray, faces: np.ndarray):
    """The slots (element, local edge) of the edges of `faces` (K, 3) in
    `tets` (M, 4), each slot's sorted vertex pair and whether the local
    edge runs from the larger vertex number"""
    wanted = {(min(t[i], t[j]), max(t[i], t[j]))
              for t in faces for i, j in ((0, 1), (1, 2), (0, 2))}
    el, ed, flip, keys = [], [], [], []
    for k, tet in enumerate(tets):
        for e, (i, j) in enumerate(TET_EDGES):
            key = (min(tet[i], tet[j]), max(tet[i], tet[j]))
            if key in wanted:
                el.append(k)
                ed.append(e)
                flip.append(tet[i] != key[0])
                keys.append(key)
    return np.array(el, dtype=int), np.array(ed, dtype=int), \
        np.array(flip, dtype=bool), keys


def _p2_edge(ends_a: np.ndarray, ends_b: np.ndarray, mid: np.ndarray,
             t: np.ndarray) -> np.ndarray:
    """Points (K, 3) at parameters `t` (K,) of P2 edges given by their end
    and midpoint values (K, 3)"""
    t = t[:, None]
    return (ends_a * (1 - t) * (1 - 2 * t) + ends_b * t * (2 * t - 1)
            + mid * 4 * t * (1 - t))


def _edge_nodes(field: np.ndarray, el, ed, flip):
    """A nodal P2 field's values at the slots' edges: from the smaller
    vertex number, to the larger, at the midpoint (each (S, 3))"""
    i = np.array([TET_EDGES[e][0] for e in ed], dtype=int)
    j = np.array([TET_EDGES[e][1] for e in ed], dtype=int)
    lo, hi = np.where(flip, j, i), np.where(flip, i, j)
    return field[el, lo], field[el, hi], field[el, 4 + ed]


def edge_offsets(tets: np.ndarray, x: np.ndarray,
                 faces: np.ndarray, along: bool = False) -> np.ndarray:
    """Distance of each edge's midpoint node from the chord's middle over
    the edge's length, for the edges of the triangles `faces` (K, 3)

    Parameters
    ----------
    tets, x
        The cell's tetrahedra (M, 4) and their nodal current positions
        (M, 10, 3): vertices, then the midpoints of :data:`TET_EDGES`
        [µm]
    faces
        Triangles (K, 3) whose edges are measured
    along
        Only the offset's signed component along the chord (towards the
        edge's larger vertex number), over the edge's length

    Returns
    -------
    One value per slot of an edge in an element (an edge in several
    elements repeats)
    """
    el, ed, flip, _ = _edge_keys(tets, faces)
    xa, xb, xm = _edge_nodes(x, el, ed, flip)
    offset, chord = xm - 0.5 * (xa + xb), xb - xa
    if along:
        return (np.einsum("ki,ki->k", offset, chord)
                / np.einsum("ki,ki->k", chord, chord))
    return np.linalg.norm(offset, axis=1) / np.linalg.norm(chord, axis=1)


def centre_midpoints(tets: np.ndarray, fields: dict[str, np.ndarray],
                     faces: np.ndarray) -> dict[str, np.ndarray]:
    """The cell's nodal P2 fields with the midpoint node of each edge of
    `faces` moved along its current curve (field "x") to the point over
    the chord's middle

    The new node is the old curve's point at the parameter ``t*`` with
    ``(x(t*) - x_a) . (x_b - x_a) = |x_b - x_a|^2 / 2``; every field (the
    stress-free positions too: the material point now there) takes its
    value at ``t*``. The transfer is exact but for the P2 interpolation
    error of the re-parametrised curves (measured on the coarse seed at
    5 kPa: the volume changes by -1.1e-6 and the re-solved D by -0.04 %,
    ``tests/test_solver_square.py``).

    Parameters
    ----------
    tets
        The cell's tetrahedra (M, 4)
    fields
        ``{name: (M, 10, 3)}`` nodal P2 fields per tetrahedron: vertices,
        then the edge midpoints of :data:`TET_EDGES`; "x" is the current
        position [µm]
    faces
        Triangles (K, 3) whose edges are re-centred

    Returns
    -------
    fields
        New arrays (the given ones are left as they are)
    """
    out = {name: np.array(v, dtype=float) for name, v in fields.items()}
    el, ed, flip, keys = _edge_keys(tets, faces)
    if len(el) == 0:
        return out
    xa, xb, xm = _edge_nodes(out["x"], el, ed, flip)
    chord = xb - xa
    target = 0.5 * np.einsum("ki,ki->k", chord, chord)
    t_lo, t_hi = np.zeros(len(el)), np.ones(len(el))
    for _ in range(_BISECTIONS):
        t = 0.5 * (t_lo + t_hi)
        s = np.einsum("ki,ki->k", _p2_edge(xa, xb, xm, t) - xa, chord)
        below = s < target
        t_lo = np.where(below, t, t_lo)
        t_hi = np.where(below, t_hi, t)
    # one parameter per edge (its slots agree to rounding)
    first: dict[tuple[int, int], float] = {}
    for key, t in zip(keys, 0.5 * (t_lo + t_hi)):
        first.setdefault(key, float(t))
    t_star = np.array([first[key] for key in keys])
    for name, field in fields.items():
        fa, fb, fm = _edge_nodes(np.asarray(field, dtype=float), el, ed,
                                 flip)
        out[name][el, 4 + ed] = _p2_edge(fa, fb, fm, t_star)
    return out

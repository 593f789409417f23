"""The exact interpolant in the marked cells of a grid, without SciPy

Events in the marked cells of a :class:`~dclab_hyperlut.grid.RegularGrid`
(hull boundary, kinks) are evaluated with dclab's piecewise linear
interpolant, ``scipy.interpolate.LinearNDInterpolator`` on the Delaunay
triangulation of the normalised table. Locating an event's triangle is
what needs SciPy (qhull) and its import (0.3-1 s, more than a whole
conversion of 10^6 events otherwise takes). The grid therefore stores,
once, for every marked cell the triangles whose bounding box overlaps
the cell (:class:`CellTriangles`, built by :func:`cell_triangles` from
the triangulation); an event is then evaluated by testing its cell's
triangles with qhull's own barycentric test and tolerance, in NumPy.

Semantics are those of ``LinearNDInterpolator``: a point is inside a
triangle when its barycentric coordinates (from qhull's affine
transform of the triangle) lie in ``[-EPS, 1 + EPS]``; the value is the
barycentric combination, summed in qhull's order. Where a point lies on
an edge (within EPS), either triangle may be taken: the values agree
to rounding. Differences from qhull's point location: none but those
near degenerate (flat) triangles, which qhull checks against their
neighbours with a tolerance of ``sqrt(EPS)``
(``tests/test_cell_triangles.py`` compares both on points drawn in
every marked cell).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

#: qhull's tolerance of the barycentric test (``100 * DBL_EPSILON``)
EPS = 100 * np.finfo(float).eps

#: Margin [cells] by which a cell is enlarged when its triangles are
#: collected: an event's cell is computed in single precision and with
#: the tabulated pixelation correction, within 1e-3 cells of its exact
#: position
MARGIN = 0.1

#: Side [cells] of the blocks in which triangles and cells are binned
#: when the triangles of the cells are collected
BLOCK = 16


@dataclass(frozen=True, eq=False)
class CellTriangles:
    """Triangles of the marked cells of a grid

    Attributes
    ----------
    cells
        Flat indices of the marked cells (padded grid), sorted
    start
        Cell ``cells[i]``'s triangles are
        ``triangles[start[i]:start[i + 1]]``
    triangles
        Triangle numbers, cell by cell
    vertices
        Vertices of every triangle (indices into the table), (n, 3)
    transforms
        qhull's affine transform of every triangle, (n, 3, 2): rows 0-1
        the inverse of its edge matrix, row 2 its last vertex
    values
        The table's values at its points
    """
    cells: npt.NDArray
    start: npt.NDArray
    triangles: npt.NDArray
    vertices: npt.NDArray
    transforms: npt.NDArray
    values: npt.NDArray

    #: Names of the arrays a cache stores (the values are the table's)
    STORED = ("cells", "start", "triangles", "vertices", "transforms")

    def evaluate(self, xn: npt.NDArray, yn: npt.NDArray,
                 cells: npt.NDArray) -> npt.NDArray:
        """The interpolant at normalised points in marked cells

        Parameters
        ----------
        xn, yn
            Normalised coordinates (the table's, divided by the grid's
            ``x_norm`` and ``y_norm``), 1D float64
        cells
            Flat index of each point's marked cell (padded grid)

        Returns
        -------
        z
            Values, NaN where no triangle holds the point (outside the
            hull) or the cell is not a marked cell
        """
        out = np.full(xn.shape, np.nan)
        if not self.cells.size:
            return out
        pos = np.searchsorted(self.cells, cells)
        pos = np.minimum(pos, self.cells.size - 1)
        known = self.cells[pos] == cells
        first = np.where(known, self.start[pos], 0)
        count = np.where(known, self.start[pos + 1] - self.start[pos], 0)
        todo = np.flatnonzero(count > 0)
        c = 0
        while todo.size:
            tri = self.triangles[first[todo] + c]
            tr = self.transforms[tri]
            d0 = xn[todo] - tr[:, 2, 0]
            d1 = yn[todo] - tr[:, 2, 1]
            # qhull's _barycentric_coordinates, in its order
            c0 = tr[:, 0, 0] * d0 + tr[:, 0, 1] * d1
            c1 = tr[:, 1, 0] * d0 + tr[:, 1, 1] * d1
            c2 = 1.0 - c0 - c1
            inside = ((c0 >= -EPS) & (c0 <= 1 + EPS) & (c1 >= -EPS)
                      & (c1 <= 1 + EPS) & (c2 >= -EPS) & (c2 <= 1 + EPS))
            hit = todo[inside]
            v = self.vertices[tri[inside]]
            z = self.values
            out[hit] = (c0[inside] * z[v[:, 0]] + c1[inside] * z[v[:, 1]]
                        + c2[inside] * z[v[:, 2]])
            c += 1
            todo = todo[~inside]
            todo = todo[count[todo] > c]
        return out


def cell_triangles(tri, values: npt.NDArray, marked: npt.NDArray,
                   to_cells) -> CellTriangles:
    """The triangles of every marked cell

    Parameters
    ----------
    tri
        ``scipy.spatial.Delaunay`` of the normalised table points (the
        interpolant's ``tri``)
    values
        The table's values at its points
    marked
        Marked cells of the padded grid, boolean (nx + 2, ny + 2)
    to_cells
        Function ``(xn, yn) -> (fi, fj)``: normalised coordinates to
        the padded grid's continuous cell coordinates (cell (i, j) spans
        ``[i, i + 1) x [j, j + 1)``), monotonic in each axis
    """
    vertices = np.ascontiguousarray(tri.simplices, dtype=np.int32)
    pts = tri.points[vertices]  # (n, 3, 2)
    lo_i, lo_j = to_cells(pts[..., 0].min(axis=1), pts[..., 1].min(axis=1))
    hi_i, hi_j = to_cells(pts[..., 0].max(axis=1), pts[..., 1].max(axis=1))
    ni, nj = marked.shape
    i0 = np.clip(np.floor(lo_i - MARGIN), 0, ni - 1).astype(int)
    i1 = np.clip(np.floor(hi_i + MARGIN), 0, ni - 1).astype(int)
    j0 = np.clip(np.floor(lo_j - MARGIN), 0, nj - 1).astype(int)
    j1 = np.clip(np.floor(hi_j + MARGIN), 0, nj - 1).astype(int)
    # the marked cells in the bounding box of every triangle: triangles
    # and marked cells binned in blocks of BLOCK x BLOCK cells, then each
    # marked cell tested against the boxes of its block's triangles
    bi0, bi1, bj0, bj1 = i0 // BLOCK, i1 // BLOCK, j0 // BLOCK, j1 // BLOCK
    nbj = nj // BLOCK + 1
    wj = bj1 - bj0 + 1
    size = (bi1 - bi0 + 1) * wj
    t = np.repeat(np.arange(size.size), size)
    offset = np.arange(t.size) - np.repeat(np.cumsum(size) - size, size)
    di, dj = np.divmod(offset, wj[t])
    block = (bi0[t] + di) * nbj + bj0[t] + dj
    order = np.argsort(block, kind="stable")
    block, t = block[order], t[order]
    mi, mj = np.nonzero(marked)
    mblock = (mi // BLOCK) * nbj + mj // BLOCK
    first = np.searchsorted(block, mblock, side="left")
    count = np.searchsorted(block, mblock, side="right") - first
    c = np.repeat(np.arange(mi.size), count)
    k = np.arange(c.size) - np.repeat(np.cumsum(count) - count, count)
    tris = t[np.repeat(first, count) + k]
    mi, mj = mi[c], mj[c]
    keep = ((i0[tris] <= mi) & (mi <= i1[tris]) & (j0[tris] <= mj)
            & (mj <= j1[tris]))
    flat = mi[keep] * nj + mj[keep]
    tris = tris[keep].astype(np.int32)
    order = np.lexsort((tris, flat))
    flat, tris = flat[order], tris[order]
    cells, first = np.unique(flat, return_index=True)
    start = np.append(first, flat.size).astype(np.int64)
    return CellTriangles(cells=cells.astype(np.int64), start=start,
                         triangles=tris, vertices=vertices,
                         transforms=np.ascontiguousarray(tri.transform),
                         values=np.ascontiguousarray(values, dtype=float))

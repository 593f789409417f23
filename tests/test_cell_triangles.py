"""The marked cells' triangles (:mod:`dclab_hyperlut.cell_triangles`)
against SciPy's LinearNDInterpolator, dclab's interpolant: the same
values and the same NaN, on points drawn in every marked cell and on the
table's own points and edges"""
from __future__ import annotations

import numpy as np
import pytest

from dclab_hyperlut.catalog import load_table
from dclab_hyperlut.grid import build_grid


def _points_in_cells(grid, cells, per_cell: int, rng):
    """Uniform points in the given padded cells, table units"""
    nx, ny = grid.shape
    k = np.repeat(cells, per_cell)
    i, j = np.divmod(k, ny + 2)
    x = grid.x0 + (i - 1 + rng.random(k.size)) * grid.dx
    t = grid.y0 + (j - 1 + rng.random(k.size)) * grid.dy
    return x, (np.exp(t) if grid.y_axis == "log" else t), k


def _cell_of(grid, x, y):
    nx, ny = grid.shape
    t = np.log(y) if grid.y_axis == "log" else y
    i = np.floor((x - grid.x0) / grid.dx).astype(int) + 1
    j = np.floor((t - grid.y0) / grid.dy).astype(int) + 1
    return i * (ny + 2) + j


@pytest.mark.parametrize("lut", ["HE-3D-FEM-22", "HE-2D-FEM-22",
                                 "LE-2D-FEM-19"])
def test_marked_cells_equal_scipy(lut):
    """20 points in each marked cell: bit-identical values, identical
    NaN (outside the hull)"""
    table = load_table(lut)
    grid = table.grid(table.abscissae[0])
    cells = np.flatnonzero(grid.exact_cells)
    assert cells.size > 1000
    x, y, k = _points_in_cells(grid, cells, 20, np.random.default_rng(1))
    ref = grid.evaluate_exact(x, y)
    ours = grid.evaluate_marked(x, y, k)
    # the sample holds points inside and outside the hull
    assert 0.01 < np.mean(np.isnan(ref)) < 0.99
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    np.testing.assert_array_equal(ours, ref)


def test_points_on_vertices_and_edges_equal_scipy():
    """A table on a regular lattice (many points on shared edges and on
    the hull): its points and its edges' midpoints, in the cells they
    fall in; the same values to rounding, the same NaN"""
    xs, ys = np.meshgrid(np.linspace(20, 200, 7), np.linspace(0.01, 0.1, 5))
    x, y = xs.ravel(), ys.ravel()
    z = 1 + x / 100 + 10 * y
    grid = build_grid(x, y, z, shape=(64, 48), y_axis="linear")
    tri = grid.exact.tri
    pts = tri.points[tri.simplices]  # normalised
    mids = np.concatenate([0.5 * (pts[:, a] + pts[:, b])
                           for a, b in ((0, 1), (1, 2), (0, 2))])
    probe = np.concatenate([tri.points, mids])
    px, py = probe[:, 0] * grid.x_norm, probe[:, 1] * grid.y_norm
    k = _cell_of(grid, px, py)
    marked = grid.exact_cells.reshape(-1)[k]
    px, py, k = px[marked], py[marked], k[marked]
    assert px.size > 10
    ref = grid.evaluate_exact(px, py)
    ours = grid.evaluate_marked(px, py, k)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    np.testing.assert_allclose(ours, ref, rtol=1e-14)


def test_unmarked_cell_gives_nan():
    """a cell that is not marked has no triangles: NaN, not a value"""
    table = load_table("HE-3D-FEM-22")
    grid = table.grid()
    inner = np.flatnonzero(~grid.exact_cells.reshape(-1)
                           & np.isfinite(grid.coefficients[:, 0]))[:50]
    x, y, k = _points_in_cells(grid, inner, 1, np.random.default_rng(2))
    assert np.all(np.isfinite(grid.evaluate_exact(x, y)))
    assert np.all(np.isnan(grid.evaluate_marked(x, y, k)))

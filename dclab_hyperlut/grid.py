"""Regular grid of a scattered look-up table, for bilinear lookup

dclab interpolates its scattered tables with Delaunay-based piecewise
linear interpolation (``scipy.interpolate.griddata(method="linear")``)
after dividing both axes by their maxima. That interpolant does not
depend on the Mietke scaling (scaling the abscissa by a constant factor
does not change the normalised coordinates), so it is sampled once on a
regular grid and reused for every channel width, flow rate and medium.

The grid is uniform in the abscissa (area or volume) and, when all
deformations of the table are positive, in the logarithm of the
deformation: the modulus varies like D^(-1/2) at small deformation, and
a logarithmic axis gives every deformation the same relative
resolution.

Bilinear interpolation of a piecewise linear function is exact in cells
that lie inside one triangle and has an error where an edge with a kink
crosses a cell. Cells where the bilinear value at the cell centre
differs from the exact one by more than :const:`EXACT_TOLERANCE`
(relative) are marked, and so are the cells that the convex hull of the
table crosses (a cell whose four nodes are inside the hull lies inside
it, the hull being convex). Events in marked cells are evaluated with
the exact interpolant, so that the support of the lookup is the convex
hull, as in dclab: through the triangles stored for each marked cell
(:mod:`.cell_triangles`), so that a lookup needs neither SciPy nor its
import; SciPy builds the grid and serves :func:`~.lookup.exact_lookup`. The resolution and the tolerance were chosen by
measurement, see ``docs/grid_resolution.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from .cell_triangles import CellTriangles, cell_triangles

if TYPE_CHECKING:
    from scipy.interpolate import LinearNDInterpolator

#: Default number of grid nodes (abscissa, deformation)
DEFAULT_SHAPE = (1024, 1024)

#: Version of the grid's construction: raise it with every change of
#: :func:`build_grid` that changes its result, so that grids cached on
#: disk (:mod:`.grid_cache`) by an older version are rebuilt
GRID_VERSION = 2

#: Relative bilinear error at a cell centre above which the cell is
#: evaluated with the exact interpolant
EXACT_TOLERANCE = 3e-4

Axis = Literal["linear", "log"]


@dataclass(frozen=True, eq=False)
class RegularGrid:
    """Bilinear representation of a scattered table z(x, y)

    Node (i, j) sits at ``x = x0 + i*dx`` and ``t(y) = y0 + j*dy`` with
    ``t`` the identity or the natural logarithm (:attr:`y_axis`). The
    node values are stored with a border of NaN nodes, so that every
    clamped index is valid and lookups outside the grid give NaN
    without a mask.
    """
    #: First node and node spacing along x (table units)
    x0: float
    dx: float
    #: First node and node spacing along t(y)
    y0: float
    dy: float
    #: Transform of the deformation axis
    y_axis: Axis
    #: Node values with a NaN border, shape (nx + 2, ny + 2), C order
    padded: npt.NDArray
    #: Cells (indexed by their lower-left padded node) whose events are
    #: evaluated exactly: hull boundary and large bilinear error
    exact_cells: npt.NDArray
    #: Bilinear coefficients (a, b, c, d) of each cell, flat cell index
    #: ``k * (ny + 2) + l``: ``z = a + b tx + c ty + d tx ty`` with the
    #: local coordinates tx, ty in [0, 1); NaN rows for the marked cells
    #: and the cells outside the hull; single precision (16 bytes, a
    #: quarter of a cache line per lookup; relative rounding 6e-8)
    coefficients: npt.NDArray
    #: Normalisation of the exact interpolant (dclab's axis maxima)
    x_norm: float
    y_norm: float
    #: The table's normalised points (n, 2)
    points: npt.NDArray = field(repr=False)
    #: The exact interpolant's triangles in the marked cells, with the
    #: table's values at its points
    marked: CellTriangles = field(repr=False)

    @cached_property
    def exact(self) -> "LinearNDInterpolator":
        """Exact piecewise linear interpolant in normalised coordinates
        (SciPy's, built on first use)"""
        from scipy.interpolate import LinearNDInterpolator
        return LinearNDInterpolator(self.points, self.marked.values)

    @property
    def shape(self) -> tuple[int, int]:
        """Number of nodes (nx, ny), without the border"""
        return self.padded.shape[0] - 2, self.padded.shape[1] - 2

    @property
    def nbytes(self) -> int:
        """Memory taken by the grid [B]"""
        return (self.padded.nbytes + self.exact_cells.nbytes
                + self.coefficients.nbytes)

    def nodes(self) -> tuple[npt.NDArray, npt.NDArray]:
        """Node coordinates (x, y) along both axes (table units)"""
        nx, ny = self.shape
        t = self.y0 + self.dy * np.arange(ny)
        return (self.x0 + self.dx * np.arange(nx),
                np.exp(t) if self.y_axis == "log" else t)

    def evaluate_exact(self, x: npt.ArrayLike, y: npt.ArrayLike
                       ) -> npt.NDArray:
        """Piecewise linear (dclab) value at (x, y) in table units"""
        x = np.ascontiguousarray(x, dtype=float) / self.x_norm
        y = np.ascontiguousarray(y, dtype=float) / self.y_norm
        return self.exact(x, y)

    def evaluate_marked(self, x: npt.ArrayLike, y: npt.ArrayLike,
                        cells: npt.NDArray) -> npt.NDArray:
        """:meth:`evaluate_exact` for points in marked cells, `cells`
        their flat indices (padded grid), without SciPy
        (:mod:`.cell_triangles`)"""
        x = np.ascontiguousarray(x, dtype=float) / self.x_norm
        y = np.ascontiguousarray(y, dtype=float) / self.y_norm
        return self.marked.evaluate(x, y, np.asarray(cells))


def exact_interpolant(x: npt.NDArray, y: npt.NDArray, z: npt.NDArray,
                      x_norm: float, y_norm: float) -> "LinearNDInterpolator":
    """dclab's piecewise linear interpolant of a table, normalised

    Parameters
    ----------
    x, y, z
        Scattered table: abscissa, deformation [-], Young's modulus [kPa]
    x_norm, y_norm
        Axis maxima the coordinates are divided by (as in dclab)
    """
    from scipy.interpolate import LinearNDInterpolator
    return LinearNDInterpolator(np.column_stack([x / x_norm, y / y_norm]),
                                z)


def build_grid(x: npt.ArrayLike, y: npt.ArrayLike, z: npt.ArrayLike,
               shape: tuple[int, int] = DEFAULT_SHAPE,
               y_axis: Axis | None = None,
               exact_tolerance: float = EXACT_TOLERANCE) -> RegularGrid:
    """Sample the piecewise linear interpolant of (x, y, z) on a grid

    Parameters
    ----------
    x, y, z
        Scattered table: abscissa (area [µm²] or volume [µm³]),
        deformation [-] and Young's modulus [kPa]
    shape
        Number of grid nodes (nx, ny), each at least 2
    y_axis
        "log" (default when all y > 0) or "linear"
    exact_tolerance
        Relative bilinear error at a cell centre above which the cell's
        events are evaluated exactly

    Returns
    -------
    grid
        The grid spans the bounding box of the table points.
    """
    x = np.ascontiguousarray(x, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    z = np.ascontiguousarray(z, dtype=float)
    nx, ny = (int(s) for s in shape)
    if nx < 2 or ny < 2:
        raise ValueError(f"A grid needs at least 2x2 nodes, got {shape}!")
    if not (x.size == y.size == z.size) or x.size < 3:
        raise ValueError("A table needs at least 3 points with x, y and z!")
    if not np.all(np.isfinite(x) & np.isfinite(y) & np.isfinite(z)):
        raise ValueError("A table must not contain NaN or inf!")
    if y_axis is None:
        y_axis = "log" if y.min() > 0 else "linear"
    if y_axis == "log" and y.min() <= 0:
        raise ValueError("A logarithmic deformation axis needs y > 0!")
    fwd, inv = ((np.log, np.exp) if y_axis == "log"
                else (np.asarray, np.asarray))

    x_norm, y_norm = x.max(), y.max()
    exact = exact_interpolant(x, y, z, x_norm, y_norm)

    def sample(xs: npt.NDArray, ts: npt.NDArray) -> npt.NDArray:
        # raster order keeps qhull's simplex walk short
        xx, tt = np.meshgrid(xs / x_norm, inv(ts) / y_norm, indexing="ij")
        return exact(xx.ravel(), tt.ravel()).reshape(xs.size, ts.size)

    xg = np.linspace(x.min(), x_norm, nx)
    tg = np.linspace(fwd(y.min()), fwd(y_norm), ny)
    values = sample(xg, tg)
    dx = (xg[-1] - xg[0]) / (nx - 1)
    dt = (tg[-1] - tg[0]) / (ny - 1)

    padded = np.full((nx + 2, ny + 2), np.nan)
    padded[1:-1, 1:-1] = values
    inside = ~np.isnan(padded)
    # cell (k, l) spans padded nodes k..k+1 and l..l+1
    corners = np.stack([inside[:-1, :-1], inside[1:, :-1],
                        inside[:-1, 1:], inside[1:, 1:]])
    marked = np.zeros_like(inside)
    marked[:-1, :-1] = corners.any(axis=0) & ~corners.all(axis=0)
    # the cells the hull boundary crosses: walk along every hull edge in
    # steps of a quarter cell (a cell the boundary enters is partial by
    # its corners, except near a sharp hull vertex, which this catches)
    from scipy.spatial import ConvexHull
    hull = ConvexHull(np.column_stack([x, y]))
    hx = (x[hull.simplices] - xg[0]) / dx
    ht = (fwd(y[hull.simplices]) - tg[0]) / dt
    for (x1, x2), (t1, t2) in zip(hx, ht):
        steps = int(4 * max(abs(x2 - x1), abs(t2 - t1))) + 2
        s = np.linspace(0, 1, steps)
        ci = np.floor(x1 + s * (x2 - x1)).astype(int) + 1
        cj = np.floor(t1 + s * (t2 - t1)).astype(int) + 1
        marked[np.clip(ci, 1, nx - 1), np.clip(cj, 1, ny - 1)] = True
    # cells with a kink: bilinear centre value against the exact one
    centre = sample(0.5 * (xg[1:] + xg[:-1]), 0.5 * (tg[1:] + tg[:-1]))
    bilinear = 0.25 * (values[1:, 1:] + values[:-1, 1:]
                       + values[1:, :-1] + values[:-1, :-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        kink = np.abs(bilinear / centre - 1) > exact_tolerance
    marked[1:-2, 1:-2] |= kink
    # events clamped into the border cells are outside the bounding box
    marked[0, :] = marked[nx:, :] = False
    marked[:, 0] = marked[:, ny:] = False
    coef = np.full(padded.shape + (4,), np.nan)
    v00, v10 = padded[:-1, :-1], padded[1:, :-1]
    v01, v11 = padded[:-1, 1:], padded[1:, 1:]
    coef[:-1, :-1] = np.stack([v00, v10 - v00, v01 - v00,
                               v11 - v10 - v01 + v00], axis=-1)
    coef[marked] = np.nan

    def to_cells(xn, yn):
        with np.errstate(divide="ignore"):
            return ((xn * x_norm - xg[0]) / dx + 1,
                    (fwd(yn * y_norm) - tg[0]) / dt + 1)

    grid = RegularGrid(x0=float(xg[0]), dx=float(dx), y0=float(tg[0]),
                       dy=float(dt), y_axis=y_axis, padded=padded,
                       exact_cells=marked,
                       coefficients=coef.reshape(-1, 4).astype(np.float32),
                       x_norm=float(x_norm), y_norm=float(y_norm),
                       points=exact.points,
                       marked=cell_triangles(exact.tri, z, marked,
                                             to_cells))
    grid.__dict__["exact"] = exact  # built already (cached_property)
    return grid

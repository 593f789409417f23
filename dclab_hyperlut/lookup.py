"""Fast bilinear lookup of a :class:`~dclab_hyperlut.grid.RegularGrid`

The events are processed in chunks that fit the processor caches, on a
few threads (NumPy releases the GIL in its loops), in single precision,
with the pixelation correction (tabulated per call) and the Mietke
scaling folded into the index arithmetic. Peak extra memory is the
output array plus a few chunks per thread.

NaN semantics (as scipy's RegularGridInterpolator with
``fill_value=nan`` and as dclab's griddata): an event with a NaN
coordinate, or outside the convex hull of the table, gives NaN. Events
in grid cells crossed by the hull boundary are evaluated with the exact
piecewise linear interpolant.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import os
import threading
from typing import Callable

import numpy as np
import numpy.typing as npt

from .grid import RegularGrid

#: Largest number of events per chunk; smaller inputs are split into
#: about four chunks per thread, so that the temporaries stay small
#: against the input arrays
CHUNK_SIZE = 65536

#: Floating-point type of the bilinear lookup: single precision halves
#: the memory traffic and doubles the SIMD width; its relative rounding
#: error in the modulus is below 2e-6 (``tests/test_table.py``)
WORK_DTYPE = np.float32

#: Pixelation correction: tabulated points per grid column
#: (:func:`pixelation_cells`)
PIXELATION_SUBCELLS = 4

#: Number of threads for large inputs; environment variable
#: ``DCLAB_HYPERLUT_NUM_THREADS`` (set it to 1 when running one process
#: per core)
NUM_THREADS = int(os.environ.get("DCLAB_HYPERLUT_NUM_THREADS",
                                 min(4, os.cpu_count() or 1)))

_executor: ThreadPoolExecutor | None = None
_executor_lock = threading.Lock()


def _get_executor(workers: int) -> ThreadPoolExecutor:
    global _executor
    with _executor_lock:
        if _executor is None or _executor._max_workers != workers:
            if _executor is not None:
                _executor.shutdown(wait=False)
            _executor = ThreadPoolExecutor(
                max_workers=workers, thread_name_prefix="dclab-hyperlut")
        return _executor


def pixelation_cells(y_delta: Callable, ax: float, bx: float,
                     n_cells: int) -> npt.NDArray:
    """Pixelation correction tabulated for linear interpolation

    Row ``i`` holds ``(delta_i, delta_(i+1) - delta_i)`` with ``delta_i``
    the exact correction at the padded grid coordinate
    ``fx = i / PIXELATION_SUBCELLS`` (``x = (fx - bx) / ax`` in the
    experiment's units), for `n_cells` grid columns. The correction is
    a sum of decaying exponentials of the area; its linear interpolant
    is off by ``h^2/8 max|delta''|``: below 2e-8 in deformation over the
    supports of dclab's tables for channels of 15-40 µm and pixels of
    0.2-0.7 µm (``tests/test_pxcorr.py``).
    """
    nodes = (np.arange(n_cells * PIXELATION_SUBCELLS + 1, dtype=float)
             / PIXELATION_SUBCELLS - bx) / ax
    delta = np.asarray(y_delta(nodes), dtype=float)
    return np.column_stack([delta[:-1], np.diff(delta)]).astype(WORK_DTYPE)


def _lookup_chunk(grid: RegularGrid, x: npt.NDArray, y: npt.NDArray,
                  out: npt.NDArray, ax: float, bx: float,
                  delta_cells: npt.NDArray | None,
                  factor: float | npt.NDArray
                  ) -> tuple[npt.NDArray, npt.NDArray]:
    """Bilinear values of one chunk written to `out`

    Returns the chunk indices of the events that must be evaluated
    with the exact interpolant, and their cell indices.

    The padded grid coordinate is ``fx = x * ax + bx`` (the Mietke length
    factor is folded into `ax`) and ``fy = (t(y - delta) - y0) / dy +
    1``, with the pixelation correction `delta` interpolated from
    `delta_cells` (:func:`pixelation_cells`). Everything up to the
    scaling by `factor` is computed in single precision
    (:data:`WORK_DTYPE`).
    """
    nx, ny = grid.shape
    f32 = WORK_DTYPE
    with np.errstate(invalid="ignore", divide="ignore"):
        fx = np.multiply(x, ax, dtype=f32)
        fx += f32(bx)
        # clamp into the padded grid (border cells are NaN); NaN stays
        # NaN, casts to a negative integer, which `take` clips to the
        # border cell 0
        np.clip(fx, f32(0.5), f32(nx + 0.5), out=fx)
        if delta_cells is None:
            fy = y.astype(f32)
        else:
            fy = np.multiply(fx, f32(PIXELATION_SUBCELLS))
            isub = np.floor(fy)
            fy -= isub
            dc = delta_cells.take(isub.astype(np.intp), axis=0, mode="clip")
            fy *= dc[:, 1]
            fy += dc[:, 0]
            np.subtract(y, fy, out=fy, casting="same_kind")
        ix = np.floor(fx)
        fx -= ix
        if grid.y_axis == "log":
            np.log(fy, out=fy)
        fy *= f32(1 / grid.dy)
        fy += f32(1 - grid.y0 / grid.dy)
        np.clip(fy, f32(0.5), f32(ny + 0.5), out=fy)
        iy = np.floor(fy)
        fy -= iy
        ix *= f32(ny + 2)
        ix += iy
        k = ix.astype(np.intp)
    coef = grid.coefficients.take(k, axis=0, mode="clip")
    # z = a + tx (b + ty d) + ty c
    z = np.multiply(coef[:, 3], fy)
    z += coef[:, 1]
    z *= fx
    z += coef[:, 0]
    fy *= coef[:, 2]
    z += fy
    np.multiply(z, factor, out=out, dtype=np.float64)
    # NaN: outside the hull, or a marked cell (hull boundary, kink) whose
    # events are evaluated exactly
    nan = np.flatnonzero(np.isnan(z))
    cells = k.take(nan, mode="clip")
    exact = grid.exact_cells.reshape(-1).take(cells, mode="clip")
    return nan[exact], cells[exact]


def bilinear_lookup(grid: RegularGrid, x: npt.NDArray, y: npt.NDArray,
                    x_factor: float = 1.0,
                    y_delta: Callable | None = None,
                    factor: float | npt.NDArray = 1.0,
                    num_threads: int | None = None) -> npt.NDArray:
    """Look up ``factor * z(x * x_factor, y - y_delta(x))``

    Parameters
    ----------
    grid
        The table on its regular grid
    x
        Abscissa of the events in the experiment's units (area [µm²]
        or volume [µm³]), 1D float64
    y
        Deformation [-] of the events, 1D float64, same size as `x`
    x_factor
        Converts `x` to the table's units (Mietke length factor)
    y_delta
        Optional function of `x` that returns the deformation
        correction to subtract (pixelation)
    factor
        Scales the looked-up values (Mietke modulus factor); a number
        or one value per event
    num_threads
        Threads to use (default :const:`NUM_THREADS`)

    Returns
    -------
    z
        Values at the events, NaN outside the table
    """
    size = x.size
    out = np.empty(size)
    ax = x_factor / grid.dx
    bx = 1 - grid.x0 / grid.dx
    factor_is_array = np.ndim(factor) > 0
    if not factor_is_array:
        factor = float(factor)

    delta_cells = (None if y_delta is None
                   else pixelation_cells(y_delta, ax, bx, grid.shape[0] + 1))
    workers = NUM_THREADS if num_threads is None else int(num_threads)
    chunk = int(min(CHUNK_SIZE, max(4096, -(-size // (4 * workers)))))

    def work(start: int) -> tuple[npt.NDArray, npt.NDArray]:
        stop = min(start + chunk, size)
        fac = factor[start:stop] if factor_is_array else factor
        idx, cells = _lookup_chunk(grid, x[start:stop], y[start:stop],
                                   out[start:stop], ax, bx, delta_cells,
                                   fac)
        return idx + start, cells

    starts = range(0, size, chunk)
    if workers > 1 and len(starts) > 1:
        parts = list(_get_executor(min(workers, len(starts))).map(
            work, starts))
    else:
        parts = [work(start) for start in starts]
    if parts:
        idx = np.concatenate([p[0] for p in parts])
        if idx.size:
            cells = np.concatenate([p[1] for p in parts])
            xe = x[idx]
            ye = y[idx] if y_delta is None else y[idx] - y_delta(xe)
            ze = grid.evaluate_marked(xe * x_factor, ye, cells)
            out[idx] = ze * (factor[idx] if factor_is_array else factor)
    return out


def exact_lookup(grid: RegularGrid, x: npt.NDArray, y: npt.NDArray,
                 x_factor: float = 1.0,
                 y_delta: Callable | None = None,
                 factor: float | npt.NDArray = 1.0) -> npt.NDArray:
    """Like :func:`bilinear_lookup`, with the exact interpolant for all

    This reproduces dclab's piecewise linear interpolation (up to
    rounding in the normalisation). Events are sorted by grid cell
    first, which keeps qhull's point location short.
    """
    xt = x * x_factor
    yt = y if y_delta is None else y - y_delta(x)
    nx, ny = grid.shape
    with np.errstate(invalid="ignore", divide="ignore"):
        tt = np.log(yt) if grid.y_axis == "log" else yt
        ix = np.nan_to_num((xt - grid.x0) / grid.dx, nan=-1)
        iy = np.nan_to_num((tt - grid.y0) / grid.dy, nan=-1)
    key = np.clip(ix, -1, nx).astype(np.intp) * (ny + 2) \
        + np.clip(iy, -1, ny).astype(np.intp)
    order = np.argsort(key, kind="stable")
    out = np.empty(x.size)
    out[order] = grid.evaluate_exact(xt[order], yt[order])
    out *= factor
    return out

"""Dense table records from a sparse sampling of runs

A table is looked up by piecewise linear interpolation in the (area,
deformation) plane. Between sparse runs that interpolation is the
table's largest error: 140 runs (10 radii x 14 moduli) leave 4 % in E
at the 95th percentile (``validation/table_densify.py``), while each
run's own error is below 1 %. The runs, though, sample smooth functions
of the cell's radius and modulus, area(r, E) and D(r, E), and these
interpolate far better in (log r, log E) than the table's E does in
(area, D).

:func:`densify` adds records on a grid `factor` times finer than the
sampling in both directions: along each radius, a shape-preserving cubic
(PCHIP) in log E through its runs (log D, the other columns
linear); then at each modulus a PCHIP in log r across the radii whose runs
reach it, in contiguous stretches of the radius order (no radius is
bridged where a neighbour did not converge). Nothing is extrapolated:
the dense records lie inside each radius's range of moduli and between
radii that reached them. The runs themselves stay in the table.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator

#: Dense steps per sampling step, in log r and in log E (4: within
#: 0.1 % of 8 at 10 x 14 runs, ``validation/table_densify.py``)
FACTOR = 4

#: Columns interpolated in their logarithm (the others linearly)
LOG_COLUMNS = ("deform",)


#: Relative tolerance within which moduli and radii are the same node
_SAME = 1e-9


def _refine(nodes: np.ndarray, factor: int) -> np.ndarray:
    """`nodes` (sorted) with `factor` - 1 equidistant points inserted in
    each interval"""
    if len(nodes) < 2:
        return nodes.copy()
    t = np.arange(factor) / factor
    inner = (nodes[:-1, None] + t * np.diff(nodes)[:, None]).ravel()
    return np.append(inner, nodes[-1])


def _pchip(x: np.ndarray, y: np.ndarray):
    """PCHIP through (x, y) (x increasing), linear for two points"""
    if len(x) == 2:
        return lambda xx: y[0] + (np.asarray(xx)[..., None] - x[0]) \
            / (x[1] - x[0]) * (y[1] - y[0])
    return PchipInterpolator(x, y, axis=0, extrapolate=False)


def _interpolate(x: np.ndarray, y: np.ndarray, xx: np.ndarray
                 ) -> np.ndarray:
    """:func:`_pchip` of every column of `y` at `xx` within the range of
    `x` (one point: its own value there), NaN outside; a column with NaN
    (a quantity some runs lack) in each contiguous stretch of its
    finite points (no run that lacks it is bridged)"""
    out = np.full((len(xx), y.shape[1]), np.nan)
    whole = np.isfinite(y).all(axis=0)
    pieces = [(np.arange(len(x)), np.flatnonzero(whole))]
    pieces += [(seg, [k]) for k in np.flatnonzero(~whole)
               for seg in _segments(np.isfinite(y[:, k]))]
    for seg, cols in pieces:
        if not len(cols):
            continue
        xs, ys = x[seg], y[np.ix_(seg, cols)]
        inside = (xx >= xs[0]) & (xx <= xs[-1])
        out[np.ix_(inside, cols)] = (ys[0] if len(seg) == 1
                                     else _pchip(xs, ys)(xx[inside]))
    return out


def _segments(mask: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the contiguous True stretches of `mask`"""
    idx = np.flatnonzero(mask)
    if not idx.size:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    return np.split(idx, breaks)


def densify(records: pd.DataFrame, factor: int = FACTOR) -> pd.DataFrame:
    """Records on a grid `factor` times finer in log r and log E

    Parameters
    ----------
    records
        One row per run: ``radius`` [µm], ``emodulus`` [kPa] and the
        values to interpolate (``area_um`` [µm²] first, ``deform`` and
        any other numeric column); every value positive where it is
        interpolated in its logarithm (`LOG_COLUMNS`); a column other
        than the area may be NaN for some runs (a quantity they lack):
        it is interpolated between neighbouring runs that have it, and
        NaN next to a run that lacks it
    factor
        Dense steps per sampling step (1 returns the runs)

    Returns
    -------
    dense
        The runs and the interpolated records, the same columns, sorted
        by modulus and radius

    Raises
    ------
    ValueError
        A missing ``radius`` or ``emodulus`` column, `factor` below 1, a
        non-positive value in a logarithmic column or two runs of the
        same radius and modulus
    """
    for col in ("radius", "emodulus"):
        if col not in records:
            raise ValueError(f"densify needs the column {col!r}!")
    if int(factor) != factor or factor < 1:
        raise ValueError(f"factor must be a positive integer, got {factor}!")
    values = [c for c in records.columns if c not in ("radius", "emodulus")]
    logs = [c in LOG_COLUMNS for c in values]
    data = records[values].to_numpy(dtype=float, copy=True)
    if (data[:, logs] <= 0).any():
        raise ValueError(f"densify interpolates {LOG_COLUMNS} in their "
                         "logarithm; they must be positive!")
    if records.duplicated(["radius", "emodulus"]).any():
        raise ValueError("densify got two runs of the same radius and "
                         "modulus!")
    if factor == 1 or len(records) < 2:
        return records.sort_values(["emodulus", "radius"]) \
            .reset_index(drop=True)
    data[:, logs] = np.log(data[:, logs])
    # the coordinates: log r (D ~ r^3 at small D), log E (D ~ E^-2);
    # the dense grids hold the sampling's coordinates exactly, so that
    # the range comparisons below are exact
    xr = np.log(records["radius"].to_numpy(dtype=float))
    s = np.log(records["emodulus"].to_numpy(dtype=float))

    radii = np.unique(xr)
    moduli = np.unique(s)
    s_dense = _refine(moduli, factor)
    r_dense = _refine(radii, factor)

    # along E, per radius: value at every dense modulus in its range
    along = np.full((len(radii), len(s_dense), len(values)), np.nan)
    for i, rr in enumerate(radii):
        on = np.flatnonzero(xr == rr)
        on = on[np.argsort(s[on])]
        inside = (s_dense >= s[on[0]]) & (s_dense <= s[on[-1]])
        along[i, inside] = _interpolate(s[on], data[on], s_dense[inside])

    # across radii, per dense modulus, in contiguous stretches
    rows = []
    for j, sj in enumerate(s_dense):
        for seg in _segments(np.isfinite(along[:, j, 0])):
            lo, hi = radii[seg[0]], radii[seg[-1]]
            here = r_dense[(r_dense >= lo) & (r_dense <= hi)]
            vals = _interpolate(radii[seg], along[seg, j], here)
            for rr, v in zip(here, vals):
                rows.append((np.exp(rr), np.exp(sj), *v))
    dense = pd.DataFrame(rows, columns=["radius", "emodulus", *values])
    # the sampled radii and moduli exactly, not through their coordinates
    for col in ("radius", "emodulus"):
        nodes = np.unique(records[col].to_numpy(dtype=float))
        at = np.clip(np.searchsorted(nodes, dense[col]), 1, len(nodes) - 1)
        for near in (nodes[at - 1], nodes[at]):
            same = np.isclose(dense[col], near, rtol=_SAME, atol=0)
            dense.loc[same, col] = near[same]
    for col, is_log in zip(values, logs):
        if is_log:
            dense[col] = np.exp(dense[col])

    # the runs themselves replace the dense nodes at their (r, E)
    taken = pd.MultiIndex.from_frame(records[["radius", "emodulus"]])
    dense = dense[~pd.MultiIndex.from_frame(
        dense[["radius", "emodulus"]]).isin(taken)]
    out = pd.concat([records[["radius", "emodulus", *values]], dense],
                    ignore_index=True)
    return out.sort_values(["emodulus", "radius"]).reset_index(drop=True)

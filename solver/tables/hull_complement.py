"""Records on the convex hull beyond the smallest and largest radius

dclab interpolates a table piecewise linearly on the Delaunay
triangulation of its records, inside their convex hull. A table's
records along its smallest and its largest radius are not on a straight
line in the (area, deformation) plane: the area of a cell of fixed
radius falls as it stiffens, along a curve. Between that curve and the
hull's chord from its stiffest to its softest record lies a sliver (half
a µm² wide at r = 9.46 µm in the square channel) whose triangles join
records of very different moduli (30 and 1.8 kPa on one triangle), so
an event there gets a modulus that is wrong by up to a factor 17.

:func:`complement_edges` fills the slivers as Wittwer et al. filled
HE-2D-FEM-22 and HE-3D-FEM-22 near their hull: each isoelasticity line
is continued beyond the edge radius to the hull, linearly in log r from
its last two radii (every column linear), and a record with the line's
modulus is added where the continuation meets the hull (a thousandth of
the way short of it, :data:`INSIDE`). Continuations longer than
`max_step` radius steps are not made: only the slivers are filled,
nothing beyond the hull is added, and the hull stays the same.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import ConvexHull

#: Longest continuation, in steps of the edge's last radius step
MAX_STEP = 1.0

#: Records this fraction of their continuation short of the hull: on
#: it (1e-9) they are collinear with the hull's chord, and the
#: near-degenerate triangles slowed qhull's point location 30 times
#: (HE-3D-NGS-26's grid: 4.9 s instead of 0.17 s); at 1e-3 the sliver
#: left has 0.00016 % of the hull's area (0.157 % without the records)
INSIDE = 1e-3


def _hull_exit(hull: ConvexHull, start: np.ndarray,
               direction: np.ndarray) -> np.ndarray:
    """Parameter t >= 0 where start + t direction leaves the hull (per
    row; inf where it never does)"""
    normal, offset = hull.equations[:, :2], hull.equations[:, 2]
    dot = direction @ normal.T
    # n.(p + t d) + b = 0 on a facet; the exit is the smallest t > 0 over
    # the facets the line moves towards
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -(start @ normal.T + offset) / dot
    t = np.where(dot > 0, t, np.inf)
    return np.clip(t.min(axis=1), 0, None)


def complement_edges(records: pd.DataFrame,
                     max_step: float = MAX_STEP) -> pd.DataFrame:
    """Records on the hull that continue the isoelasticity lines beyond
    the smallest and largest radius

    Parameters
    ----------
    records
        The table's records, on a grid of radii and moduli (as
        :func:`.densify.densify` makes them): ``radius`` [µm],
        ``emodulus`` [kPa], ``area_um`` [µm²], ``deform`` and other
        numeric columns
    max_step
        Longest continuation, in units of the step between the edge
        radius and its neighbour

    Returns
    -------
    added
        The new records (same columns), on the convex hull of `records`
        in the plane (area / max area, D / max D) that dclab triangulates
    """
    cols = list(records.columns)
    radii = np.unique(records["radius"].to_numpy(dtype=float))
    if len(radii) < 2:
        return records.iloc[:0].copy()
    area, deform = (records[c].to_numpy(dtype=float)
                    for c in ("area_um", "deform"))
    scale = np.array([area.max(), deform.max()])
    hull = ConvexHull(np.column_stack([area, deform]) / scale)
    added = []
    for edge, inner in ((radii[0], radii[1]), (radii[-1], radii[-2])):
        at_edge = records[records["radius"] == edge].set_index("emodulus")
        at_inner = records[records["radius"] == inner].set_index("emodulus")
        both = at_edge.index.intersection(at_inner.index)
        if not len(both):
            continue
        p0 = at_edge.loc[both].drop(columns="radius")
        p1 = at_inner.loc[both].drop(columns="radius")
        # per unit step in log r, every column linear (D too: over at
        # most one step of 1-4 % in r the difference to log D is second
        # order), so that the path is straight and meets the hull exactly
        step = p0 - p1
        xy = ["area_um", "deform"]
        t = _hull_exit(hull, p0[xy].to_numpy() / scale,
                       step[xy].to_numpy() / scale)
        keep = np.isfinite(t) & (t > 1e-9) & (t <= max_step)
        if not keep.any():
            continue
        # inside the hull, so that it stays the same
        tk = t[keep][:, None] * (1 - INSIDE)
        new = p0[keep] + tk * step[keep]
        new["radius"] = edge * (edge / inner) ** tk[:, 0]
        new = new.reset_index()  # emodulus back as a column
        added.append(new[cols])
    if not added:
        return records.iloc[:0].copy()
    return pd.concat(added, ignore_index=True)

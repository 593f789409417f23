"""Records on the hull beyond the edge radii (solver/hull_complement.py)

Reference: a smooth analytical table, area = pi r^2 (1 - K / E) and
D = C r^3 / E^2, whose isoradius lines are curved as the solver's are;
its modulus at any (area, D) is found by a root solve.
"""
import numpy as np
import pandas as pd
import pytest
from scipy.interpolate import LinearNDInterpolator
from scipy.optimize import brentq
from scipy.spatial import ConvexHull

from dclab_hyperlut.solver.tables.hull_complement import complement_edges

K, C = 0.3, 2e-4


def analytic(r, e):
    return np.pi * r**2 * (1 - K / e), C * r**3 / e**2


def true_modulus(area, deform):
    """E [kPa] of the analytical table at (area [µm²], D)"""
    def f(r):
        return analytic(r, np.sqrt(C * r**3 / deform))[0] - area
    r = brentq(f, 1.0, 20.0)
    return np.sqrt(C * r**3 / deform)


@pytest.fixture
def records():
    rr, ee = np.meshgrid(np.geomspace(4, 9, 6), np.geomspace(1, 30, 12))
    area, deform = analytic(rr, ee)
    return pd.DataFrame({"radius": rr.ravel(), "emodulus": ee.ravel(),
                         "area_um": area.ravel(), "deform": deform.ravel(),
                         "volume": 4 / 3 * np.pi * rr.ravel()**3})


def lookup(records, area, deform):
    x, y = records["area_um"].max(), records["deform"].max()
    return LinearNDInterpolator(
        np.column_stack([records["area_um"] / x, records["deform"] / y]),
        records["emodulus"])(area / x, deform / y)


def sliver_points(records):
    """Points between the largest radius's line and the hull's chord"""
    edge = records[records["radius"] == records["radius"].max()]
    stiff = edge.loc[edge["emodulus"].idxmax()]
    soft = edge.loc[edge["emodulus"].idxmin()]
    s = np.linspace(0.1, 0.9, 9)
    deform = stiff["deform"] + s * (soft["deform"] - stiff["deform"])
    chord = stiff["area_um"] + s * (soft["area_um"] - stiff["area_um"])
    # the line's area at these D, by the analytical table
    e = np.sqrt(C * edge["radius"].iloc[0]**3 / deform)
    line = analytic(edge["radius"].iloc[0], e)[0]
    assert np.all(chord > line + 0.1)  # a sliver wider than 0.1 µm²
    return 0.5 * (chord + line), deform


def test_complement_fills_the_sliver(records):
    area, deform = sliver_points(records)
    truth = np.array([true_modulus(a, d) for a, d in zip(area, deform)])
    before = lookup(records, area, deform)
    added = complement_edges(records)
    after = lookup(pd.concat([records, added]), area, deform)
    # without: 2 to 7 times the modulus; with: within 3 % of it
    assert np.max(np.abs(before / truth - 1)) > 0.5
    np.testing.assert_allclose(after, truth, rtol=0.03)


def test_complement_keeps_the_hull(records):
    added = complement_edges(records)
    assert len(added) > 0
    assert list(added.columns) == list(records.columns)
    scale = records[["area_um", "deform"]].max().to_numpy()
    both = pd.concat([records, added])
    h0 = ConvexHull(records[["area_um", "deform"]].to_numpy() / scale)
    h1 = ConvexHull(both[["area_um", "deform"]].to_numpy() / scale)
    assert h1.volume == pytest.approx(h0.volume, rel=1e-9)
    # beyond the edge radii, by at most one radius step, on known moduli
    radii = np.unique(records["radius"])
    outside = (added["radius"] > radii[-1]) | (added["radius"] < radii[0])
    assert outside.all()
    assert added["radius"].max() <= radii[-1]**2 / radii[-2] * (1 + 1e-12)
    assert added["radius"].min() >= radii[0]**2 / radii[1] * (1 - 1e-12)
    assert set(added["emodulus"]) <= set(records["emodulus"])


def test_complement_of_a_single_radius_is_empty(records):
    one = records[records["radius"] == records["radius"].min()]
    assert complement_edges(one).empty

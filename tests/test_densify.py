"""Densified tables (:mod:`dclab_hyperlut.solver.tables.densify`)"""

import numpy as np
import pandas as pd
import pytest

from dclab_hyperlut.solver.tables.densify import densify


def power_runs(radii, emoduli):
    """Runs of D = 0.01 (r/5)^3 E^-2, area = pi r^2 (1 + D)"""
    r, e = (a.ravel() for a in np.meshgrid(radii, emoduli))
    d = 0.01 * (r / 5)**3 / e**2
    return pd.DataFrame({"radius": r, "emodulus": e, "deform": d,
                         "area_um": np.pi * r**2 * (1 + d)})


def test_power_law_is_reproduced_and_runs_kept():
    runs = power_runs([3.0, 5.0, 7.0, 9.0], [0.5, 1.0, 2.0, 4.0, 8.0])
    dense = densify(runs, 4)
    assert len(dense) == (3 * 4 + 1) * (4 * 4 + 1)
    kept = dense.merge(runs, on=["radius", "emodulus"], suffixes=("", "_r"))
    assert len(kept) == len(runs)
    np.testing.assert_array_equal(kept["deform"], kept["deform_r"])
    # a power law is linear in (log r, log E): reproduced to rounding
    expect = 0.01 * (dense["radius"] / 5)**3 / dense["emodulus"]**2
    np.testing.assert_allclose(dense["deform"], expect, rtol=1e-10)
    assert dense["radius"].between(3, 9).all()
    assert dense["emodulus"].between(0.5, 8).all()
    pd.testing.assert_frame_equal(
        densify(runs, 1), runs.sort_values(["emodulus", "radius"])
        .reset_index(drop=True))


def test_no_radius_is_bridged_and_nothing_extrapolated():
    runs = power_runs([3.0, 5.0, 7.0], [0.5, 1.0, 2.0, 4.0])
    # the middle radius stalled below 2 kPa
    runs = runs[~((runs["radius"] == 5.0) & (runs["emodulus"] < 2.0))]
    dense = densify(runs, 4)
    soft = dense[dense["emodulus"] < 2.0 - 1e-9]
    assert len(soft) and soft["radius"].isin([3.0, 7.0]).all()
    stiff = dense[dense["emodulus"] >= 2.0 - 1e-9]
    assert stiff["radius"].between(3.0, 7.0).all() \
        and stiff["radius"].nunique() == 9


@pytest.mark.parametrize("change, match", [
    (lambda df: df.drop(columns="radius"), "radius"),
    (lambda df: df.assign(deform=-df["deform"]), "positive"),
    (lambda df: pd.concat([df, df.iloc[:1]]), "same radius and modulus"),
])
def test_bad_input(change, match):
    runs = power_runs([3.0, 5.0], [1.0, 2.0])
    with pytest.raises(ValueError, match=match):
        densify(change(runs))
    with pytest.raises(ValueError, match="positive integer"):
        densify(runs, 0)


def test_reference_runs_from_a_sparse_sampling():
    """HE-2D-FEM-22's own runs as the truth (dclab live): a 10 x 14
    sampling of them, densified, looks up E within 0.6 % (95th
    percentile) for 0.002 < D < 0.02, where the raw 84 runs are more
    than 3 % off (measured 0.23 % and 6.6 %,
    ``validation/table_densify.py``)"""
    from dclab.features.emodulus import load_lut

    from dclab_hyperlut.solver.tables.reference_runs import (
        GRIDS, all_reference_runs, lookup_error, subsample)
    lut, _ = load_lut("HE-2D-FEM-22")
    truth = all_reference_runs(lut, GRIDS["HE-2D-FEM-22"])
    runs = subsample(truth, 10, 14)
    assert len(runs) == 84
    p95 = {}
    for factor in (1, 4):
        dev, d = lookup_error(densify(runs, factor), truth)
        band = (d > 0.002) & (d <= 0.02)
        assert band.sum() > 5000
        p95[factor] = np.percentile(dev[band], 95)
    assert p95[4] < 0.006 and p95[1] > 0.03


def test_a_quantity_some_runs_lack_is_not_bridged():
    """A column with NaN at some runs (the square channel's surface
    stresses after a remeshing): interpolated between neighbouring runs
    that have it, exactly for data linear in (log r, log E); NaN next
    to a run that lacks it (no interpolation across it, along E or
    across radii); the other columns as without the hole"""
    runs = power_runs([3.0, 5.0, 7.0, 9.0], [0.5, 1.0, 2.0, 4.0, 8.0])
    runs["stress"] = 100 + 10 * np.log(runs["radius"]) \
        - 20 * np.log(runs["emodulus"])
    full = densify(runs, 4)
    holed = runs.copy()
    holed.loc[(holed["radius"] == 5.0) & (holed["emodulus"] == 2.0),
              "stress"] = np.nan
    dense = densify(holed, 4)
    np.testing.assert_array_equal(dense["deform"], full["deform"])
    expect = 100 + 10 * np.log(dense["radius"]) \
        - 20 * np.log(dense["emodulus"])
    ok = np.isfinite(dense["stress"])
    np.testing.assert_allclose(dense["stress"][ok], expect[ok], rtol=1e-10)
    r, e = dense["radius"], dense["emodulus"]
    # around the hole: NaN between the neighbouring runs
    near = r.between(3.01, 6.99) & e.between(1.01, 3.99)
    assert near.any() and not ok[near].any()
    # away from it: as without the hole
    far = (e <= 1.0) | (e >= 4.0) | (r >= 7.0) | (r <= 3.0)
    np.testing.assert_allclose(dense["stress"][far], full["stress"][far],
                               rtol=1e-12)

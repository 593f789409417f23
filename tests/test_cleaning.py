"""Cleaning a campaign's runs: planted outliers, determinism, the soft end"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dclab_hyperlut.solver.campaign.sampling import sampling_plan
from dclab_hyperlut.solver.campaign.store import read_runs
from dclab_hyperlut.solver.tables.cleaning import clean_runs, ransac_polyfit

from campaign_fakes import TESTS, deform_of


def synthetic_runs(num_radii=12, num_emoduli=25, outliers=15, seed=1):
    """Runs on deform_of(E, r) with 0.3 % noise and planted outliers"""
    rows = [(r, e, deform_of(e, r)) for r, es in
            sampling_plan(num_radii, num_emoduli).items() for e in es]
    runs = pd.DataFrame(rows, columns=["radius", "emodulus", "deform"])
    rng = np.random.default_rng(seed)
    runs["deform"] *= 1 + 0.003 * rng.standard_normal(len(runs))
    planted = rng.choice(runs.index[runs["deform"] > 2e-3], outliers,
                         replace=False)
    runs.loc[planted, "deform"] *= rng.choice([0.6, 0.8, 1.15, 1.4],
                                              outliers)
    return runs, set(planted)


@pytest.mark.parametrize("fit", ["emodulus", "deform"])
@pytest.mark.parametrize("model", ["per-radius", "global"])
def test_cleaning_removes_planted_outliers_only(model, fit):
    runs, planted = synthetic_runs()
    small = set(runs.index[runs["deform"] <= 5e-4])
    assert len(small) == 25
    # the global cubic log E(log D, log r) is 3.2 % off this synthetic
    # law at its smallest softest corner (a model error, not an outlier)
    threshold = 0.04 if (model, fit) == ("global", "emodulus") else None
    cleaned, report = clean_runs(runs, model=model, fit=fit,
                                 threshold=threshold)
    removed = report.removed
    is_small = removed["reason"].str.startswith("small deformation")
    assert set(removed.index[is_small]) == small
    assert set(removed.index[~is_small]) == planted  # all, and only them
    assert len(cleaned) == len(runs) - len(small) - len(planted)
    assert set(cleaned.index).isdisjoint(small | planted)
    summary = report.summary()
    assert summary["removed_outliers"] == 15
    assert summary["removed_small_deformation"] == 25
    assert summary["checked"] == len(runs) - 25
    text = report.describe()
    assert len(text.splitlines()) == 1 + 40 and "off the fit" in text


def test_cleaning_is_deterministic_and_reports_unchecked():
    runs, _ = synthetic_runs()
    a, rep_a = clean_runs(runs, seed=3)
    b, rep_b = clean_runs(runs, seed=3)
    assert a.index.equals(b.index) and rep_a.removed.equals(rep_b.removed)
    few = runs[runs["emodulus"] > 5]  # 4-5 moduli per radius
    _, rep = clean_runs(few)
    assert rep.unchecked > 0
    with pytest.raises(ValueError):
        clean_runs(runs, model="spline")
    with pytest.raises(ValueError, match="Unknown cleaning fit"):
        clean_runs(runs, fit="area_um")


def test_cleaning_keeps_a_steep_soft_end():
    """At the soft end of a radius D(E) steepens (local slope -4.6 between
    the two softest runs of r = 4.33 um in HE-2D-NGS-26's store, against
    -2.2 at moderate D): a cubic log D(log E) calls the softest valid run
    a 13.4 % outlier, the curve log E(log D) keeps every run, and still
    finds a run of the soft end spoilt by 10 % in D (E = 0.655 kPa:
    3.2 % in E)"""
    store = TESTS.parent / "lut_data" / "stores" / "HE-2D-NGS-26-coarse.h5"
    runs = read_runs(store)
    runs = runs[runs["converged"] & np.isclose(runs["radius"], 4.3295,
                                                atol=1e-3)]
    runs = runs.sort_values("emodulus").reset_index(drop=True)
    assert runs["emodulus"].iloc[0] == pytest.approx(0.507, abs=1e-3)
    slope = np.diff(np.log(runs["deform"])) / np.diff(np.log(runs["emodulus"]))
    assert slope[0] < -4
    _, by_d = clean_runs(runs, fit="deform")
    outliers = by_d.removed[~by_d.removed["reason"].str.startswith("small")]
    assert list(outliers.index) == [0]
    kept, by_e = clean_runs(runs)
    assert (by_e.summary()["removed_outliers"] == 0
            and len(kept) == (runs["deform"] > 5e-4).sum())
    for factor in (1.1, 0.9):
        spoilt = runs.copy()
        spoilt.loc[4, "deform"] *= factor
        _, report = clean_runs(spoilt)
        outliers = report.removed[~report.removed["reason"].str.startswith(
            "small")]
        assert list(outliers.index) == [4]


def test_ransac_line():
    x = np.linspace(0, 1, 30)
    y = 2 + 3 * x
    y[[4, 17]] += 5
    design = np.column_stack([np.ones_like(x), x])
    coef, inliers = ransac_polyfit(
        design, y, lambda y, f: np.abs(y - f) < 0.1, seed=0)
    assert coef == pytest.approx([2, 3])
    assert set(np.flatnonzero(~inliers)) == {4, 17}

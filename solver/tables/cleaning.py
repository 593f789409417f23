"""Cleaning the converged runs before they become a table

As for the published hyperelastic tables (Wittwer et al. 2023): runs
with a deformation at or below :data:`DEFORM_MIN` (5e-4, where the
observables are dominated by discretisation error) are dropped, and
outliers are found by polynomial regression with RANSAC.

The curve of a radius (``fit``):

- ``"emodulus"`` (default): ``log E`` is a polynomial of degree
  `degree` (3) in ``log D``. At the soft end of a radius D(E) steepens
  towards a fold of the steady branch (local slope d ln D / d ln E from
  -2 down to -5, docs/solver-campaigns.md), which a cubic in log E cannot follow;
  E(D) stays smooth there. The residual is the table's own error, in E;
- ``"deform"``: ``log D`` is a polynomial in ``log E`` (the form of the
  published cleaning; it removes valid runs at a steep soft end: r =
  4.33 um, E = 0.507 kPa of HE-2D-NGS-26's store, 13.4 % "off", is
  within 0.84 % in E of the other curve).

The model (``model``):

- ``"per-radius"`` (default): one curve per radius;
- ``"global"``: a polynomial of total degree `degree` in the curve's
  variable and ``log r`` over the whole table (for sparse radii).

A run is an outlier when the fitted variable differs from the RANSAC
fit by more than ``threshold`` relative (default 2.5 % in E, or 5 % in
D with ``fit="deform"``; the same run at the small-deformation slope
E ~ D^-1/2) or, at small deformation, by more than an absolute
deformation `atol` (default 1e-4; in E through that slope:
``|E - E_fit| > max(threshold, atol / (2 D)) * E_fit``). The converged
runs differ from a smooth curve by the discretisation error (0.25-0.5 %
per remeshing, see docs/solver-campaigns.md); a run that converged to a wrong
state, or was spoilt by a failed remeshing, lies further off. RANSAC
(implemented here in NumPy, deterministic for a given seed) fits exact
polynomials through random minimal subsets, keeps the one with the most
inliers and refits on them by least squares.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import pandas as pd

#: Runs with a deformation at or below this are dropped [-]
DEFORM_MIN = 5e-4

#: Default relative outlier threshold of each curve (``fit``) [-]
THRESHOLD = {"emodulus": 0.025, "deform": 0.05}

#: Default absolute outlier threshold on the deformation [-]
ATOL = 1e-4

CleaningModel = Literal["per-radius", "global"]
CleaningFit = Literal["emodulus", "deform"]


@dataclass
class CleaningReport:
    """What :func:`clean_runs` removed, and why

    Attributes
    ----------
    removed
        One row per removed run, indexed like the input: ``radius``
        [µm], ``emodulus`` [kPa], ``deform``, ``fit`` (the curve's
        value of the fitted variable, E or D, NaN for small
        deformations), ``residual`` (value / fit - 1) and ``reason``
    checked
        Number of runs the outlier model judged
    unchecked
        Runs kept unjudged (radii with too few runs for the model)
    settings
        The model, degree, thresholds and seed
    """
    removed: pd.DataFrame
    checked: int
    unchecked: int
    settings: dict

    def summary(self) -> dict:
        """Counts by reason and the settings (JSON-serialisable)"""
        small = int(self.removed["reason"].str.startswith("small").sum())
        return {"removed_small_deformation": small,
                "removed_outliers": int(len(self.removed) - small),
                "checked": int(self.checked),
                "unchecked": int(self.unchecked), **self.settings}

    def describe(self) -> str:
        """The report as text, one line per removed run"""
        s = self.summary()
        var = "log E(log D)" if s["fit"] == "emodulus" else "log D(log E)"
        lines = [f"cleaning ({s['model']} {var}, degree {s['degree']}, "
                 f"threshold {s['threshold']:.1%} / {s['atol']:g}): removed "
                 f"{s['removed_small_deformation']} runs with D <= "
                 f"{s['deform_min']:g} and {s['removed_outliers']} outliers "
                 f"of {s['checked']} checked"
                 + (f"; {s['unchecked']} runs unchecked (too few per radius)"
                    if s["unchecked"] else "")]
        for row, rec in self.removed.iterrows():
            res = (f", residual {rec['residual']:+.1%}"
                   if np.isfinite(rec["residual"]) else "")
            lines.append(f"  row {row}: r = {rec['radius']:.4g} um, E = "
                         f"{rec['emodulus']:.4g} kPa, D = {rec['deform']:.5g}"
                         f"{res}: {rec['reason']}")
        return "\n".join(lines)


def ransac_polyfit(design: npt.NDArray, y: npt.NDArray,
                   is_inlier, trials: int = 300, seed: int = 0,
                   rng: np.random.Generator | None = None
                   ) -> tuple[npt.NDArray, npt.NDArray]:
    """Linear least squares robust to outliers (RANSAC)

    Parameters
    ----------
    design
        Design matrix (n, p) of the model ``y = design @ coef``
    y
        Observations (n,)
    is_inlier
        Function (y, y_fit) -> boolean array: which points agree
    trials
        Random minimal subsets (p points) tried
    seed
        Seed of the random subsets (when `rng` is None)
    rng
        Random generator to draw from

    Returns
    -------
    coef
        Least-squares coefficients on the inliers of the best subset,
        refitted until the inliers do not change
    inliers
        Boolean mask of the inliers of the final fit
    """
    n, p = design.shape
    if n < p:
        raise ValueError(f"RANSAC needs at least {p} points, got {n}!")
    rng = rng if rng is not None else np.random.default_rng(seed)
    best, best_score = None, (-1, -np.inf)
    for _ in range(trials):
        idx = rng.choice(n, size=p, replace=False)
        coef, *_ = np.linalg.lstsq(design[idx], y[idx], rcond=None)
        fit = design @ coef
        inl = is_inlier(y, fit)
        score = (int(inl.sum()), -float(np.sum((y[inl] - fit[inl])**2)))
        if score > best_score:
            best, best_score = inl, score
    inliers = best
    for _ in range(10):  # refit on the inliers until stable
        if inliers.sum() < p:
            break
        coef, *_ = np.linalg.lstsq(design[inliers], y[inliers], rcond=None)
        new = is_inlier(y, design @ coef)
        if np.array_equal(new, inliers):
            break
        inliers = new
    return coef, inliers


def _design(x: npt.NDArray, log_r: npt.NDArray | None, degree: int
            ) -> npt.NDArray:
    """Monomials of total degree <= `degree` in x (and log r)"""
    cols = []
    for i in range(degree + 1):
        if log_r is None:
            cols.append(x**i)
            continue
        for j in range(degree + 1 - i):
            cols.append(x**i * log_r**j)
    return np.column_stack(cols)


def _agrees(value: npt.NDArray, fit: npt.NDArray, rel: npt.NDArray
            ) -> npt.NDArray:
    """Whether each value lies within its relative tolerance of the fit"""
    return np.abs(value - fit) <= rel * fit


def clean_runs(runs: pd.DataFrame, model: CleaningModel = "per-radius",
               degree: int = 3, threshold: float | None = None,
               atol: float = ATOL, deform_min: float = DEFORM_MIN,
               seed: int = 0, trials: int = 300,
               fit: CleaningFit = "emodulus"
               ) -> tuple[pd.DataFrame, CleaningReport]:
    """Drop small deformations and outliers from converged runs

    Parameters
    ----------
    runs
        Converged runs with the columns ``radius`` [µm], ``emodulus``
        [kPa] and ``deform`` (e.g. from :func:`dclab_hyperlut.solver.campaign.store.read_runs`)
    model
        "per-radius" or "global" (see the module docstring)
    degree
        Degree of the polynomial
    threshold
        Relative outlier threshold on the fitted variable [-] (default
        :data:`THRESHOLD` of `fit`)
    atol
        Absolute outlier threshold on the deformation [-]
    deform_min
        Runs with ``deform <= deform_min`` (or not finite) are dropped
    seed
        Seed of RANSAC's random subsets
    trials
        RANSAC subsets per fit
    fit
        The curve: "emodulus" (log E in log D) or "deform" (log D in
        log E), see the module docstring

    Returns
    -------
    cleaned
        The runs kept (same index and columns)
    report
        What was removed and why
    """
    if model not in ("per-radius", "global"):
        raise ValueError(f"Unknown cleaning model {model!r}!")
    if fit not in THRESHOLD:
        raise ValueError(f"Unknown cleaning fit {fit!r} (use one of "
                         f"{sorted(THRESHOLD)})!")
    threshold = THRESHOLD[fit] if threshold is None else float(threshold)
    settings = {"model": model, "fit": fit, "degree": int(degree),
                "threshold": threshold, "atol": float(atol),
                "deform_min": float(deform_min), "seed": int(seed),
                "trials": int(trials)}
    deform = runs["deform"].to_numpy(dtype=float)
    small = ~(np.isfinite(deform) & (deform > deform_min))
    keep = runs[~small]
    # relative tolerance of each run on the fitted variable
    tol = pd.Series(np.nan, index=runs.index)
    d_keep = keep["deform"].to_numpy(dtype=float)
    tol[keep.index] = np.maximum(
        threshold, atol / d_keep / (2 if fit == "emodulus" else 1))
    curve = pd.Series(np.nan, index=runs.index)
    rng = np.random.default_rng(seed)
    groups = ([keep] if model == "global" else
              [grp for _, grp in keep.groupby(keep["radius"].round(9))])
    argument = "deform" if fit == "emodulus" else "emodulus"
    checked = unchecked = 0
    for grp in groups:
        x = np.log(grp[argument].to_numpy(dtype=float))
        log_r = (np.log(grp["radius"].to_numpy(dtype=float))
                 if model == "global" else None)
        design = _design(x - x.mean() if len(x) else x,
                         None if log_r is None else log_r - log_r.mean(),
                         degree)
        if len(grp) < design.shape[1] + 2:
            unchecked += len(grp)
            continue
        y = np.log(grp[fit].to_numpy(dtype=float))
        rel = tol[grp.index].to_numpy()

        def is_inlier(y, y_fit, rel=rel):
            with np.errstate(over="ignore"):  # wild minimal subsets
                return _agrees(np.exp(y), np.exp(y_fit), rel)

        coef, _ = ransac_polyfit(design, y, is_inlier, trials=trials,
                                 rng=rng)
        curve[grp.index] = np.exp(design @ coef)
        checked += len(grp)
    value = runs[fit].to_numpy(dtype=float)
    v_fit = curve.to_numpy()
    outlier = ~small & np.isfinite(v_fit) & ~np.isnan(value) \
        & ~_agrees(value, v_fit, tol.to_numpy())
    removed = runs.loc[small | outlier, ["radius", "emodulus", "deform"]
                       ].copy()
    removed["fit"] = v_fit[small | outlier]
    removed["residual"] = value[small | outlier] / removed["fit"] - 1
    name = "E" if fit == "emodulus" else "D"
    removed["reason"] = np.where(
        small[small | outlier], f"small deformation (D <= {deform_min:g})",
        [f"outlier: {abs(r):.1%} off the fit in {name}"
         for r in removed["residual"]])
    report = CleaningReport(removed=removed, checked=checked,
                            unchecked=unchecked, settings=settings)
    return runs[~(small | outlier)], report

"""Cleaning the converged runs before they become a table

As for the published hyperelastic tables (Wittwer et al. 2023): runs
with a deformation at or below :data:`DEFORM_MIN` (5e-4, where the
observables are dominated by discretisation error) are dropped, and
outliers are found by polynomial regression with RANSAC.

The model (``model``):

- ``"per-radius"`` (default): for each radius, ``log D`` is a
  polynomial of degree `degree` (3) in ``log E`` (D falls like E^-2 at
  small deformation and flattens at large ones: smooth in log-log);
- ``"global"``: ``log D`` is a polynomial of total degree `degree` in
  ``(log E, log r)`` over the whole table (for sparse radii).

A run is an outlier when its deformation differs from the RANSAC fit by
more than ``threshold`` relative (default 5 %) and `atol` absolute
(default 1e-4): ``|D - D_fit| > max(threshold * D_fit, atol)``. The
converged runs differ from a smooth curve by the discretisation error
(0.25-0.5 % per remeshing, see docs/solver.md); a run that converged to
a wrong state, or was spoilt by a failed remeshing, lies further off.
RANSAC (implemented here in NumPy, deterministic for a given seed)
fits exact polynomials through random minimal subsets, keeps the one
with the most inliers and refits on them by least squares.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import pandas as pd

#: Runs with a deformation at or below this are dropped [-]
DEFORM_MIN = 5e-4

#: Default relative outlier threshold on the deformation [-]
THRESHOLD = 0.05

#: Default absolute outlier threshold on the deformation [-]
ATOL = 1e-4

CleaningModel = Literal["per-radius", "global"]


@dataclass
class CleaningReport:
    """What :func:`clean_runs` removed, and why

    Attributes
    ----------
    removed
        One row per removed run, indexed like the input: ``radius``
        [µm], ``emodulus`` [kPa], ``deform``, ``fit`` (the model's
        deformation, NaN for small ones), ``residual`` (``D/D_fit - 1``)
        and ``reason``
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
        lines = [f"cleaning ({s['model']}, degree {s['degree']}, threshold "
                 f"{s['threshold']:.1%} / {s['atol']:g}): removed "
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


def _design(log_e: npt.NDArray, log_r: npt.NDArray | None, degree: int
            ) -> npt.NDArray:
    """Monomials of total degree <= `degree` in log E (and log r)"""
    cols = []
    for i in range(degree + 1):
        if log_r is None:
            cols.append(log_e**i)
            continue
        for j in range(degree + 1 - i):
            cols.append(log_e**i * log_r**j)
    return np.column_stack(cols)


def clean_runs(runs: pd.DataFrame, model: CleaningModel = "per-radius",
               degree: int = 3, threshold: float = THRESHOLD,
               atol: float = ATOL, deform_min: float = DEFORM_MIN,
               seed: int = 0, trials: int = 300
               ) -> tuple[pd.DataFrame, CleaningReport]:
    """Drop small deformations and outliers from converged runs

    Parameters
    ----------
    runs
        Converged runs with the columns ``radius`` [µm], ``emodulus``
        [kPa] and ``deform`` (e.g. from :func:`.store.read_runs`)
    model
        "per-radius" or "global" (see the module docstring)
    degree
        Degree of the polynomial
    threshold
        Relative outlier threshold on the deformation [-]
    atol
        Absolute outlier threshold on the deformation [-]
    deform_min
        Runs with ``deform <= deform_min`` (or not finite) are dropped
    seed
        Seed of RANSAC's random subsets
    trials
        RANSAC subsets per fit

    Returns
    -------
    cleaned
        The runs kept (same index and columns)
    report
        What was removed and why
    """
    if model not in ("per-radius", "global"):
        raise ValueError(f"Unknown cleaning model {model!r}!")
    settings = {"model": model, "degree": int(degree),
                "threshold": float(threshold), "atol": float(atol),
                "deform_min": float(deform_min), "seed": int(seed),
                "trials": int(trials)}
    deform = runs["deform"].to_numpy(dtype=float)
    small = ~(np.isfinite(deform) & (deform > deform_min))
    fit = pd.Series(np.nan, index=runs.index)
    keep = runs[~small]
    rng = np.random.default_rng(seed)

    def is_inlier(y, y_fit):
        with np.errstate(over="ignore"):  # wild minimal subsets
            d, d_fit = np.exp(y), np.exp(y_fit)
        return np.abs(d - d_fit) <= np.maximum(threshold * d_fit, atol)

    groups = ([keep] if model == "global" else
              [grp for _, grp in keep.groupby(keep["radius"].round(9))])
    checked = unchecked = 0
    for grp in groups:
        log_e = np.log(grp["emodulus"].to_numpy(dtype=float))
        log_r = (np.log(grp["radius"].to_numpy(dtype=float))
                 if model == "global" else None)
        design = _design(log_e - log_e.mean() if len(log_e) else log_e,
                         None if log_r is None else log_r - log_r.mean(),
                         degree)
        if len(grp) < design.shape[1] + 2:
            unchecked += len(grp)
            continue
        y = np.log(grp["deform"].to_numpy(dtype=float))
        coef, _ = ransac_polyfit(design, y, is_inlier, trials=trials,
                                 rng=rng)
        fit[grp.index] = np.exp(design @ coef)
        checked += len(grp)
    d_fit = fit.to_numpy()
    outlier = ~small & np.isfinite(d_fit) & ~np.isnan(deform) \
        & (np.abs(deform - d_fit) > np.maximum(threshold * d_fit, atol))
    removed = runs.loc[small | outlier, ["radius", "emodulus", "deform"]
                       ].copy()
    removed["fit"] = d_fit[small | outlier]
    removed["residual"] = removed["deform"] / removed["fit"] - 1
    removed["reason"] = np.where(
        small[small | outlier], f"small deformation (D <= {deform_min:g})",
        [f"outlier: {abs(r):.1%} off the fit" for r in removed["residual"]])
    report = CleaningReport(removed=removed, checked=checked,
                            unchecked=unchecked, settings=settings)
    return runs[~(small | outlier)], report

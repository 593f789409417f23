"""The reference tables' own runs: HE-2D-FEM-22's and HE-3D-FEM-22's records by radius

HE-2D-FEM-22 and HE-3D-FEM-22 are not tables of isoelastics drawn after
the fact: each record is one COMSOL run, on a grid of radii equidistant
in r² (HE-2D-FEM-22: 200 radii from sqrt(30/pi) to sqrt(290/pi) µm;
HE-3D-FEM-22: 51 radii, step 1.66 µm² from 3.09 µm) and the table's
moduli. The radius of a record is not stored, but it can be recovered:
on a stiff isoelastic with all its small radii (2D: E = 3.196 kPa, the
first 134 records by area; 3D: 3.674 kPa, 47) record k is radius k, and
a radius is then followed along the other isoelastics, where records are
missing, by predicting its area from its last two records (linear in
1/E) and taking the record within 0.23 grid steps of it. The check that
the 2D grid is the table's: the 134 stiff records' areas, with the small
area change of a stiff cell taken from this solver's own runs
(``--store``), fit a line in r² with an rms residual of 0.006 µm², a
70th of the step (printed).

This gives the reference solver's D and area for a given cell at a
given modulus, to compare with this solver's run of the same cell,
without the table's interpolation in (area, D).

Usage::

    python validation/reference_runs.py --radius 7.82 --emodulus 1.0
    python validation/reference_runs.py --reference HE-3D-FEM-22 \\
        --radius 7.82 --emodulus 1.0 5.0
    python validation/reference_runs.py --store \\
        lut_data/stores/HE-2D-NGS-26-coarse.h5
"""
from __future__ import annotations

import argparse
import math

from dclab.features.emodulus import load_lut
import numpy as np
import pandas as pd
from scipy.interpolate import LinearNDInterpolator

from dclab_hyperlut.solver.campaign.store import read_runs

#: The radius grids of the reference tables: first radius [µm], step in
#: r² [µm²], the stiff isoelastic [kPa] on which record k (by area) is
#: radius k, and how many radii it has without a gap. HE-2D-FEM-22: 200
#: radii from sqrt(30/pi) to sqrt(290/pi) µm (checked by `check_grid`);
#: HE-3D-FEM-22: fitted to its first 20 records on E = 3.674 kPa (D <
#: 0.003, area pi r² taken as exact: r0 3.0882 µm, step 1.6614 µm², 51
#: radii to 290 µm²)
GRIDS = {
    "HE-2D-FEM-22": dict(r_min=math.sqrt(30.0 / math.pi),
                         step=(290.0 - 30.0) / math.pi / 199,
                         start=3.196, count=134),
    "HE-3D-FEM-22": dict(r_min=3.0882, step=1.6614, start=3.674,
                         count=47),
}
#: Largest distance of a record from a radius's predicted area, in
#: steps of the grid's area pi dr²
CAPTURE = 0.23
#: Largest distance (in grid steps) at which a radius takes the records
#: of the nearest grid radius alone (7.82 µm in HE-2D-FEM-22: 0.08
#: steps, 0.1 % in area)
NEAREST = 0.1
#: Isoelastics with fewer records are left out (isolated records
#: between the sampled moduli)
MIN_RECORDS = 20


def grid_index(radius: float, grid: dict) -> float:
    """Fractional index of `radius` [µm] on a reference's `grid`"""
    return (radius**2 - grid["r_min"]**2) / grid["step"]


def track(lut: np.ndarray, k: int, grid: dict
          ) -> list[tuple[float, float, float]]:
    """(E [kPa], area [µm²], D) of the records of radius index `k`, by
    descending E: from the grid's stiff isoelastic both ways, each record
    predicted from the last two (linear in 1/E)"""
    area, deform, emod = lut[:, 0], lut[:, 1], lut[:, 2]
    capture = CAPTURE * math.pi * grid["step"]
    start = np.isclose(emod, grid["start"])
    order = np.argsort(area[start])
    first = (grid["start"], area[start][order][k], deform[start][order][k])
    moduli = [e for e in np.unique(emod)
              if (emod == e).sum() >= MIN_RECORDS]
    branches = []
    for side in (sorted(e for e in moduli if e < grid["start"])[::-1],
                 sorted(e for e in moduli if e > grid["start"])):
        hist = [first]
        for e in side:
            here = emod == e
            if len(hist) > 1:
                (e1, a1, d1), (e2, a2, d2) = hist[-2:]
                t = (1 / e - 1 / e2) / (1 / e2 - 1 / e1)
                pred = a2 + t * (a2 - a1)
            else:
                pred = hist[-1][1]
            j = np.argmin(abs(area[here] - pred))
            if abs(area[here][j] - pred) < capture:
                hist.append((float(e), float(area[here][j]),
                             float(deform[here][j])))
        branches.append(hist)
    down, up = branches
    return up[:0:-1] + down


def at_modulus(hist: list[tuple[float, float, float]], emodulus: float
               ) -> tuple[float, float] | None:
    """Area [µm²] and D of a track at `emodulus` [kPa], between the two
    records around it (area linear in 1/E, D linear in log-log: D ~ E^-2
    at small D); None outside the track"""
    es = np.array([h[0] for h in hist])
    if not es.min() <= emodulus <= es.max():
        return None
    i = int(np.searchsorted(-es, -emodulus))
    i = min(max(i, 1), len(es) - 1)
    (e1, a1, d1), (e2, a2, d2) = hist[i - 1], hist[i]
    t = (1 / emodulus - 1 / e1) / (1 / e2 - 1 / e1)
    s = math.log(emodulus / e1) / math.log(e2 / e1)
    return a1 + t * (a2 - a1), math.exp(math.log(d1)
                                        + s * math.log(d2 / d1))


def reference_run(lut: np.ndarray, radius: float, emodulus: float,
                  grid: dict) -> tuple[float, float] | None:
    """The reference's area [µm²] and D of a cell of `radius` [µm] at
    `emodulus` [kPa], interpolated linearly in r² between the two grid
    radii around it, or the nearer one within `NEAREST` of the radius
    where the other's records end above `emodulus` (None otherwise)"""
    k = grid_index(radius, grid)
    k0 = min(max(int(math.floor(k)), 0), grid["count"] - 2)
    w = k - k0
    if not -NEAREST <= w <= 1 + NEAREST:
        return None
    ends = [at_modulus(track(lut, kk, grid), emodulus)
            for kk in (k0, k0 + 1)]
    if None not in ends:
        return tuple((1 - w) * np.array(ends[0]) + w * np.array(ends[1]))
    near = ends[0] if w < 0.5 else ends[1]
    if min(abs(w), abs(1 - w)) <= NEAREST and near is not None:
        return near
    return None


def all_reference_runs(lut: np.ndarray, grid: dict) -> pd.DataFrame:
    """Every tracked record: radius [µm], emodulus [kPa], area_um, deform"""
    rows = []
    for k in range(grid["count"]):
        radius = np.sqrt(grid["r_min"]**2 + k * grid["step"])
        rows += [(radius, e, a, d) for e, a, d in track(lut, k, grid)]
    return pd.DataFrame(rows, columns=["radius", "emodulus", "area_um",
                                       "deform"])


def subsample(truth: pd.DataFrame, nr: int, ne: int) -> pd.DataFrame:
    """The runs of an `nr` x `ne` sampling of the truth"""
    radii = np.unique(truth["radius"])
    moduli = np.unique(truth["emodulus"])
    pick_r = radii[np.unique(np.round(np.linspace(0, len(radii) - 1, nr))
                             .astype(int))]
    s = np.linspace(moduli.max()**-0.5, moduli.min()**-0.5, ne)
    pick_e = np.unique([moduli[np.argmin(abs(moduli - t))] for t in s**-2])
    return truth[truth["radius"].isin(pick_r)
                 & truth["emodulus"].isin(pick_e)].reset_index(drop=True)


def lookup_error(table: pd.DataFrame, truth: pd.DataFrame
                 ) -> tuple[np.ndarray, np.ndarray]:
    """|E / E_true - 1| and D of the truth's records inside the table"""
    norm = np.array([truth["area_um"].max(), truth["deform"].max()])
    pts = table[["area_um", "deform"]].to_numpy() / norm
    interp = LinearNDInterpolator(pts, table["emodulus"].to_numpy())
    valid = truth[truth["deform"] > 5e-4]
    est = interp(valid[["area_um", "deform"]].to_numpy() / norm)
    ok = np.isfinite(est)
    dev = np.abs(est[ok] / valid["emodulus"].to_numpy()[ok] - 1)
    return dev, valid["deform"].to_numpy()[ok]


def check_grid(lut: np.ndarray, grid: dict, store: str | None) -> None:
    """Print the stiff records' fit of a grid (with the area change of a
    stiff cell from the store's runs near the stiff isoelastic, if given)
    and its rms residual"""
    area, emod = lut[:, 0], lut[:, 2]
    start = np.isclose(emod, grid["start"])
    a = np.sort(area[start])[:grid["count"]]
    k = np.arange(grid["count"])
    growth = 0.0 * a
    if store is not None:
        runs = read_runs(store)
        runs = runs[runs["converged"].astype(bool)]
        moduli = runs["emodulus"].unique()
        e_near = moduli[np.argmin(abs(moduli - grid["start"]))]
        near = runs[runs["emodulus"] == e_near].sort_values("radius")
        g = near["area_um"] / (math.pi * near["radius"]**2) - 1
        r = np.sqrt(a / math.pi)
        for _ in range(5):
            growth = np.interp(r, near["radius"], g)
            r = np.sqrt(a / math.pi / (1 + growth))
    r2 = a / math.pi / (1 + growth)
    fit = np.polyfit(k, r2, 1)
    res = r2 - np.polyval(fit, k)
    print(f"stiff records (E = {grid['start']} kPa): r0 = "
          f"{math.sqrt(fit[1]):.4f} um, step in r^2 {fit[0]:.5f} um^2 "
          f"(grid: {grid['r_min']:.4f}, {grid['step']:.5f}), "
          f"rms residual {res.std():.4f} um^2")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default="HE-2D-FEM-22",
                    choices=sorted(GRIDS))
    ap.add_argument("--radius", type=float, nargs="*", default=[7.82])
    ap.add_argument("--emodulus", type=float, nargs="+", default=[1.0])
    ap.add_argument("--store", default=None,
                    help="compare each converged run of this store")
    args = ap.parse_args()
    lut, _ = load_lut(args.reference)
    grid = GRIDS[args.reference]
    check_grid(lut, grid, args.store)
    if args.store is None:
        for r in args.radius:
            for e in args.emodulus:
                ref = reference_run(lut, r, e, grid)
                text = ("outside the tracked records" if ref is None else
                        f"area {ref[0]:.2f} um^2, D {ref[1]:.5f}")
                print(f"r = {r} um (grid index "
                      f"{grid_index(r, grid):.2f}), E = {e} kPa: {text}")
        return
    runs = read_runs(args.store)
    runs = runs[runs["converged"].astype(bool)].sort_values(
        ["radius", "emodulus"], ascending=[True, False])
    print("| r [um] | E [kPa] | D ours | D ref | D ours / D ref | "
          "area ours / area ref |")
    print("|---|---|---|---|---|---|")
    ratios = []
    for _, run in runs.iterrows():
        ref = reference_run(lut, run["radius"], run["emodulus"], grid)
        if ref is None or run["deform"] <= 5e-4:
            continue
        rd, ra = run["deform"] / ref[1], run["area_um"] / ref[0]
        ratios.append((rd, ra))
        print(f"| {run['radius']:.2f} | {run['emodulus']:.3f} | "
              f"{run['deform']:.5f} | {ref[1]:.5f} | {rd:.4f} | {ra:.5f} |")
    rd, ra = np.array(ratios).T
    print(f"\n{len(rd)} runs: median |D/D_ref - 1| "
          f"{np.median(abs(rd - 1)):.4f}, 95th pct "
          f"{np.percentile(abs(rd - 1), 95):.4f}; median |A/A_ref - 1| "
          f"{np.median(abs(ra - 1)):.5f}, largest {abs(ra - 1).max():.5f}")


if __name__ == "__main__":
    main()

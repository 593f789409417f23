"""Grid resolution: interpolation error against the scattered table vs memory

For each dclab built-in table and grid size, events uniformly distributed
inside the convex hull of the table (area uniform; deformation half
uniform, half log-uniform) are looked up on the grid and compared with
the exact piecewise linear interpolant that dclab uses. Prints the share
of events above 1e-3 relative error, the 99.9th percentile and maximum of
the relative error, the share of cells evaluated exactly, the memory of
the grid and the lookup time (1e6 events, one thread, no pixelation).

Usage::

    python benchmarks/bm_grid_resolution.py [--sizes 256 512 1024]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import dclab_hyperlut as dh
from dclab_hyperlut.grid import build_grid
from dclab_hyperlut.lookup import bilinear_lookup


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", type=int,
                    default=[256, 384, 512, 768, 1024, 2048])
    ap.add_argument("--luts", nargs="+",
                    default=["HE-2D-FEM-22", "HE-3D-FEM-22", "LE-2D-FEM-19"])
    ap.add_argument("--events", type=float, default=1e6)
    args = ap.parse_args()
    rng = np.random.default_rng(314159)
    n = int(args.events)
    print("| LUT | grid | memory [MB] | exact cells | events > 1e-3 | "
          "p99.9 rel. error | max rel. error | build [s] | lookup [ms] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for lut in args.luts:
        table = dh.load_table(lut)
        x, y, z = (table.column(c) for c in ("area_um", "deform",
                                              "emodulus"))
        exact = build_grid(x, y, z, (16, 16))
        area = rng.uniform(x.min(), x.max(), 3 * n)
        deform = np.concatenate([
            rng.uniform(y.min(), y.max(), 3 * n // 2),
            np.exp(rng.uniform(np.log(y.min()), np.log(y.max()),
                               3 * n - 3 * n // 2))])
        ref = exact.evaluate_exact(area, deform)
        inside = np.flatnonzero(np.isfinite(ref))[:n]
        area, deform, ref = area[inside], deform[inside], ref[inside]
        for size in args.sizes:
            t0 = time.perf_counter()
            grid = build_grid(x, y, z, (size, size))
            t_build = time.perf_counter() - t0
            times = []
            for _ in range(5):
                t0 = time.perf_counter()
                emod = bilinear_lookup(grid, area, deform, num_threads=1)
                times.append(time.perf_counter() - t0)
            rel = np.abs(emod / ref - 1)
            assert not np.any(np.isnan(emod)), "NaN inside the hull"
            print(f"| {lut} | {size}x{size} | {grid.nbytes / 1e6:.1f} | "
                  f"{grid.exact_cells.mean():.2%} | "
                  f"{np.mean(rel > 1e-3):.1e} | "
                  f"{np.percentile(rel, 99.9):.1e} | {rel.max():.1e} | "
                  f"{t_build:.2f} | {np.median(times) * 1e3:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()

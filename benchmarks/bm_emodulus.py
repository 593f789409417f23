"""Benchmark: dclab_hyperlut.get_emodulus against dclab's get_emodulus

Same process, same inputs: uniformly random events over the table support
region (area 30-250 um^2, deformation 0.002-0.08), 0.59 % MC-PBS,
buyukurganci-2022 at 24 degC, 20 um, 0.04 uL/s, pixelation correction at
0.34 um/px. Prints the median wall time over repetitions, events/s, the
speed ratio, the agreement and the peak extra memory of our call
(tracemalloc, relative to the two input arrays).

Usage::

    python benchmarks/bm_emodulus.py            # 1e5, 1e6, 1e7 events
    python benchmarks/bm_emodulus.py --sizes 1e5 1e6 --repeat 5
"""
from __future__ import annotations

import argparse
import time
import tracemalloc
import warnings

from dclab.features.emodulus import get_emodulus as dclab_get_emodulus
import numpy as np

import dclab_hyperlut


def median_time(func, repeat: int) -> tuple[float, np.ndarray]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", type=float,
                    default=[1e5, 1e6, 1e7])
    ap.add_argument("--luts", nargs="+",
                    default=["HE-2D-FEM-22", "HE-3D-FEM-22"])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--temperature-array", action="store_true",
                    help="one temperature per event (22-26 degC)")
    args = ap.parse_args()
    rng = np.random.default_rng(314159)
    print("| LUT | events | dclab [s] | ours [s] | ours [events/s] | ratio | "
          "within 1e-3 | peak extra memory / inputs |")
    print("|---|---|---|---|---|---|---|---|")
    for lut in args.luts:
        dclab_hyperlut.load_table(lut).grid()  # one-off cost, not timed
        for size in args.sizes:
            n = int(size)
            area = rng.uniform(30, 250, n)
            deform = rng.uniform(0.002, 0.08, n)
            temp = rng.uniform(22, 26, n) if args.temperature_array \
                else 24.0
            kw = dict(deform=deform, area_um=area, medium="0.59% MC-PBS",
                      channel_width=20.0, flow_rate=0.04, px_um=0.34,
                      temperature=temp, lut_data=lut,
                      visc_model="buyukurganci-2022")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                # dclab at 1e7 takes ~20 s per call: fewer repetitions
                rep_d = max(1, args.repeat if n <= 1e6 else 2)
                t_d, ref = median_time(lambda: dclab_get_emodulus(**kw),
                                       rep_d)
                t_o, ours = median_time(
                    lambda: dclab_hyperlut.get_emodulus(**kw), args.repeat)
                tracemalloc.start()
                dclab_hyperlut.get_emodulus(**kw)
                _, peak = tracemalloc.get_traced_memory()
                tracemalloc.stop()
            both = np.isfinite(ref) & np.isfinite(ours)
            within = np.mean(np.abs(ours[both] / ref[both] - 1) <= 1e-3)
            inputs = area.nbytes + deform.nbytes
            print(f"| {lut} | {n:.0e} | {t_d:.3f} | {t_o:.4f} | "
                  f"{n / t_o:.3g} | {t_d / t_o:.0f}x | {within:.5%} | "
                  f"{peak / inputs:.2f} |", flush=True)


if __name__ == "__main__":
    main()

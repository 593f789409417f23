"""Benchmark: dclab-hyperlut convert, files/s and events/s

Writes synthetic measurements (dclab_hyperlut.example) into a temporary
folder, converts them with 1 and with N parallel jobs (new outputs each
time), and prints the wall time, files/s and events/s; also the time of a
second run that skips everything.

Usage::

    python benchmarks/bm_convert.py [--files 8] [--events 1e5] [--jobs 2]
"""
from __future__ import annotations

import argparse
import pathlib
import shutil
import tempfile
import time

from dclab_hyperlut import default_lut
from dclab_hyperlut.convert import convert
from dclab_hyperlut.example import write_example_rtdc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", type=int, default=8)
    ap.add_argument("--events", type=float, default=1e5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--luts", nargs="+", default=None)
    args = ap.parse_args()
    luts = args.luts or [default_lut()]
    n = int(args.events)
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp) / "in"
        folder.mkdir()
        for i in range(args.files):
            write_example_rtdc(folder / f"m{i:03d}.rtdc", size=n, seed=i)
        print("| LUT | files x events | jobs | seconds | files/s | "
              "events/s |")
        print("|---|---|---|---|---|---|")
        for k, lut in enumerate(luts):  # a table may come twice
            for jobs in sorted({1, args.jobs}):
                out = pathlib.Path(tmp) / f"out{k}-{jobs}"
                t0 = time.perf_counter()
                summary = convert([folder], output_dir=out, jobs=jobs,
                                  lut_data=lut)
                dt = time.perf_counter() - t0
                assert summary.count("converted") == args.files, summary
                print(f"| {lut} | {args.files} x {n:.0e} | {jobs} | "
                      f"{dt:.2f} | {args.files / dt:.2f} | "
                      f"{args.files * n / dt:.3g} |", flush=True)
            t0 = time.perf_counter()
            summary = convert([folder], output_dir=out, jobs=args.jobs,
                              lut_data=lut)
            dt = time.perf_counter() - t0
            assert summary.count("skipped") == args.files
            print(f"| {lut} | {args.files} x {n:.0e}, all skipped | "
                  f"{args.jobs} | {dt:.2f} | {args.files / dt:.1f} | - |")
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()

"""``dclab-hyperlut example``: Young's modulus of a synthetic measurement"""
from __future__ import annotations

import argparse
import pathlib
import tempfile
import time
import warnings


def example(output: str | pathlib.Path | None = None, events: int = 100000,
            lut_data: str | None = None) -> dict:
    """Write the example measurement, compute its Young's modulus with
    this package and with dclab, and compare

    Parameters
    ----------
    output
        Where to write the example .rtdc file (default: a temporary
        folder, removed afterwards)
    events
        Number of events
    lut_data
        Table (default :func:`dclab_hyperlut.default_lut`)

    Returns
    -------
    summary
        Events, share inside the table, median E [kPa], seconds taken
        by this package (lookup; the one-off grid build separately) and
        by dclab, agreement with dclab and with the true moduli of the
        synthetic cells
    """
    import dclab
    import numpy as np

    from ..catalog import default_lut, load_table
    from ..dataset import emodulus
    from ..example import example_events, write_example_rtdc
    lut_data = lut_data or default_lut()
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(output or pathlib.Path(tmp) / "example.rtdc")
        write_example_rtdc(path, size=events)
        truth = example_events(size=events)["emodulus_true"]
        with dclab.new_dataset(path) as ds:
            for feat in ("area_um", "deform", "temp"):
                np.asarray(ds[feat])  # read from disk before timing
            t0 = time.perf_counter()
            load_table(lut_data).grid()
            t_grid = time.perf_counter() - t0
            t0 = time.perf_counter()
            ours = emodulus(ds, lut_data=lut_data)
            t_ours = time.perf_counter() - t0
            ds.config["calculation"] = {
                "emodulus lut": lut_data,
                "emodulus medium": ds.config["setup"]["medium"],
                "emodulus viscosity model": "buyukurganci-2022"}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                theirs = np.asarray(ds["emodulus"])
                t_dclab = time.perf_counter() - t0
    both = np.isfinite(ours) & np.isfinite(theirs)
    cells = np.isfinite(truth) & np.isfinite(ours)
    return {
        "file": str(output) if output else None,
        "lut": lut_data,
        "events": int(events),
        "inside_table": float(np.mean(np.isfinite(ours))),
        "median_emodulus_kpa": float(np.nanmedian(ours)),
        "seconds": t_ours,
        "seconds_grid": t_grid,
        "seconds_dclab": t_dclab,
        "same_nan_as_dclab": bool(np.array_equal(np.isnan(ours),
                                                 np.isnan(theirs))),
        "max_rel_diff_dclab": float(np.max(np.abs(ours[both] / theirs[both]
                                                  - 1))),
        "median_rel_error_truth": float(np.median(
            np.abs(ours[cells] / truth[cells] - 1))),
    }


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "example", help="Young's modulus of a synthetic measurement",
        description="Write a synthetic RT-DC measurement (cells on the "
                    "isoelasticity lines of HE-3D-FEM-22, with pixelation "
                    "and noise), compute its Young's modulus with "
                    "dclab-hyperlut and with dclab, and compare.")
    ap.add_argument("--events", type=int, default=100000,
                    help="number of events (default 100000)")
    ap.add_argument("--output", help="keep the example .rtdc file here")
    ap.add_argument("--lut", help="table (default: %(default)s)",
                    default=None)
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    s = example(output=args.output, events=args.events, lut_data=args.lut)
    print(f"example measurement: {s['events']} events"
          + (f", written to {s['file']}" if s["file"] else ""))
    print(f"table {s['lut']}: {s['inside_table']:.1%} of the events inside, "
          f"median Young's modulus {s['median_emodulus_kpa']:.3f} kPa")
    print(f"dclab-hyperlut {s['seconds']:.3f} s (and {s['seconds_grid']:.2f} s "
          "once for the table's grid), dclab "
          f"{s['seconds_dclab']:.3f} s ({s['seconds_dclab'] / s['seconds']:.0f}x)")
    print(f"against dclab: same NaN events {s['same_nan_as_dclab']}, largest "
          f"relative difference {s['max_rel_diff_dclab']:.1e}")
    print(f"against the true moduli of the synthetic cells: median relative "
          f"error {s['median_rel_error_truth']:.2%}")
    return 0

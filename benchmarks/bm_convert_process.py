"""Benchmark: `dclab-hyperlut convert` against dclab's own path, as
whole processes (start-up, imports, table, I/O included)

dclab's path is what a user writes without this package: one Python
process that, for each file, sets ``ds.config["calculation"]`` (table,
the file's medium, viscosity model buyukurganci-2022; the temperature is
the file's ``temp`` feature) and calls ``ds.export.hdf5(path,
features=["emodulus"], basins=True)``. Ours is the command line,
``dclab-hyperlut convert`` (``-j 2`` for the batch). Cases: (a) one file
of 10^6 events, (b) 16 files of 10^5 events; both with HE-3D-FEM-22 and
HE-2D-FEM-22. Each command runs once untimed (page cache, grid cache
warm, as for a user's second run), then ``--repeats`` times with new
outputs; the medians are reported, with the ratio dclab / ours.

Usage::

    python benchmarks/bm_convert_process.py [--repeats 5] [--quick]

Writes the Markdown table also to benchmarks/results_convert_process.md.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent

DCLAB_SCRIPT = """\
import sys
import warnings

import dclab

lut, out_dir, paths = sys.argv[1], sys.argv[2], sys.argv[3:]
for path in paths:
    with dclab.new_dataset(path) as ds:
        ds.config["calculation"] = {
            "emodulus lut": lut,
            "emodulus medium": ds.config["setup"]["medium"],
            "emodulus viscosity model": "buyukurganci-2022"}
        name = path.rsplit("/", 1)[-1].replace(".rtdc", "_dclab.rtdc")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds.export.hdf5(f"{out_dir}/{name}", features=["emodulus"],
                           basins=True)
"""


def timed(cmd: list[str], out_dir: pathlib.Path, env: dict) -> float:
    """Wall time [s] of one process writing into an empty `out_dir`"""
    shutil.rmtree(out_dir, ignore_errors=True)
    out_dir.mkdir(parents=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:4])} ... failed:\n{proc.stderr}")
    return elapsed


def startup(env: dict, repeats: int) -> dict[str, float]:
    """Median wall time [s] of the light commands"""
    out = {}
    for argv in (["--version"], ["--help"], ["convert", "--help"], ["luts"]):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "dclab_hyperlut", *argv],
                           env=env, capture_output=True, check=True)
            times.append(time.perf_counter() - t0)
        out[" ".join(argv)] = statistics.median(times)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true",
                    help="10x fewer events (a smoke test)")
    ap.add_argument("--output", default=str(HERE /
                                             "results_convert_process.md"))
    args = ap.parse_args()
    scale = 10 if args.quick else 1
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                       if p])
    sys.path.insert(0, str(ROOT))
    from dclab_hyperlut.example import write_example_rtdc

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        script = tmp / "dclab_path.py"
        script.write_text(DCLAB_SCRIPT)
        for folder in ("in1", "in16"):
            (tmp / folder).mkdir()
        one = write_example_rtdc(tmp / "in1" / "big.rtdc",
                                 size=1_000_000 // scale, seed=1)
        batch = [write_example_rtdc(tmp / "in16" / f"m{i:02d}.rtdc",
                                    size=100_000 // scale, seed=i)
                 for i in range(16)]
        cases = [("1 x 10^6", [one], []),
                 ("16 x 10^5", batch, ["-j", "2"])]
        for lut in ("HE-3D-FEM-22", "HE-2D-FEM-22"):
            for label, paths, jobs in cases:
                out = tmp / "out"
                ours = [sys.executable, "-m", "dclab_hyperlut", "convert",
                        "--lut", lut, "--no-progress", "-o", str(out),
                        *jobs, *map(str, paths)]
                theirs = [sys.executable, str(script), lut, str(out),
                          *map(str, paths)]
                timed(ours, out, env)  # warm-up: page cache, grid cache
                timed(theirs, out, env)
                t_ours, t_dclab = [], []
                for _ in range(args.repeats):  # interleaved: same noise
                    t_ours.append(timed(ours, out, env))
                    t_dclab.append(timed(theirs, out, env))
                rows.append((lut, label, " ".join(jobs) or "-",
                             statistics.median(t_dclab),
                             statistics.median(t_ours),
                             min(t_dclab), min(t_ours)))
                print(rows[-1], flush=True)
    light = startup(env, 7)

    lines = [
        f"Whole processes, median of {args.repeats} interleaved repeats "
        f"(min in brackets), warm page cache and grid cache; "
        f"{platform.node()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}"
        + (", --quick (10x fewer events)" if args.quick else "") + ".",
        "",
        "| table | files x events | convert | dclab [s] | convert [s] | "
        "dclab / convert |",
        "|---|---|---|---|---|---|"]
    for lut, label, jobs, td, to, td_min, to_min in rows:
        lines.append(f"| {lut} | {label} | {jobs} | {td:.2f} ({td_min:.2f}) "
                     f"| {to:.2f} ({to_min:.2f}) | {td / to:.2f} |")
    lines += ["", "Start-up, `python -m dclab_hyperlut ...`, median of 7:",
              "", "| command | seconds |", "|---|---|"]
    lines += [f"| `{cmd}` | {sec:.2f} |" for cmd, sec in light.items()]
    text = "\n".join(lines) + "\n"
    print(text)
    pathlib.Path(args.output).write_text(text)


if __name__ == "__main__":
    main()

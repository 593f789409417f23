"""Tables of other scenes against the reference table scaled with
Mietke's laws (docs/validation-cylinder.md, "Tables for other scenes")

Builds with ``dclab-hyperlut table`` (coarse preset, 5 radii x 14
moduli, the ranges mapped to the scene) a cylinder table for each of
three scenes in a 30 um channel at 0.16 uL/s: the seed paper's
in-silico scaling experiment's two MC-PBS media at 24 degC (flow indices
0.657 and 0.517 against the reference's 0.604) and a Newtonian fluid of
5 mPa s (the apparent viscosity of the first). The runs go to
``validation/scene_tables/<name>.runs.h5`` (the same command resumes).
Then, at every record of each scene's table (area, D), the modulus of
HE-2D-NGS-26 (coarse preset, 20 um, 0.04 uL/s, the seed paper's power
law) scaled to the scene is compared with the scene table's own:
``E_scaled / E_scene - 1``, the error of Mietke's scaling (the two
tables share the preset).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/scene_scaling.py [-j 2] \\
        [--no-run] [--figure docs/figures/scene_scaling.png]
"""
from __future__ import annotations

import argparse
import pathlib
import warnings

import numpy as np

HERE = pathlib.Path(__file__).parent / "scene_tables"
WIDTH, FLOW, TEMPERATURE = 30.0, 0.16, 24.0
REFERENCE = "HE-2D-NGS-26"
#: name -> (the fluid's options of ``dclab-hyperlut table``, label)
SCENES = {
    "mcpbs049": (["--medium", "0.49% MC-PBS", "--temperature",
                  str(TEMPERATURE)], "0.49 % MC-PBS, 24 degC"),
    "mcpbs083": (["--medium", "0.83% MC-PBS", "--temperature",
                  str(TEMPERATURE)], "0.83 % MC-PBS, 24 degC"),
    "newtonian5": (["--viscosity", "5.0"], "Newtonian, 5 mPa s"),
}
SAMPLING = ["--resolution", "coarse", "--radii", "5", "--emoduli", "14",
            "--min-step", "0.02"]
#: Deformation above which the errors are also summarised (the
#: comparisons with HE-2D-FEM-22 use the same split)
DEFORM_SPLIT = 0.005


def build(name: str, jobs: int) -> pathlib.Path:
    """Run (or resume) the campaign of a scene and build its table"""
    from dclab_hyperlut.cli import main
    fluid, _ = SCENES[name]
    output = HERE / f"{name}.h5"
    code = main(["table", "--geometry", "cylinder", "--channel-width",
                 str(WIDTH), "--flow-rate", str(FLOW), *fluid, *SAMPLING,
                 "-j", str(jobs), "--no-install", "--no-progress",
                 "-o", str(output),
                 "--identifier", f"HE-2D-{name.capitalize()}-26"])
    if code != 0:
        raise SystemExit(f"the table of {name} failed (exit {code})")
    return output


def scaling_errors(path: pathlib.Path, at: str = "records"):
    """(area [um^2], D, E_scene [kPa], E_scaled / E_scene - 1) at the
    records of a scene's table, or at its converged runs with D above
    the tables' 5e-4 (`at` "runs": the direct simulations, without the
    table's interpolation between them)"""
    import dclab_hyperlut as dh
    from dclab_hyperlut.viscosity import PowerLaw
    table = dh.load_table(path)
    fluid = table.fluid
    medium = (float(fluid.viscosity) if fluid.model == "newtonian"
              else PowerLaw(fluid.m, fluid.n))
    rec = table.records
    if at == "runs":
        from dclab_hyperlut.solver.campaign.store import read_runs
        rec = read_runs(path.with_suffix(".runs.h5"))
        rec = rec[rec["converged"].astype(bool).to_numpy()
                  & (rec["deform"] > 5e-4).to_numpy()]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scaled = dh.get_emodulus(
            rec["deform"], rec["area_um"], medium=medium,
            channel_width=table.channel_width, flow_rate=table.flow_rate,
            px_um=0, temperature=None, visc_model=None, lut_data=REFERENCE)
    return (np.asarray(rec["area_um"]), np.asarray(rec["deform"]),
            np.asarray(rec["emodulus"]), scaled / rec["emodulus"] - 1)


def timing(path: pathlib.Path) -> tuple[int, int, float]:
    """(runs stored, converged, runs' seconds)"""
    from dclab_hyperlut.solver.campaign.store import read_runs
    runs = read_runs(path.with_suffix(".runs.h5"))
    return (len(runs), int(runs["converged"].sum()),
            float(runs["seconds"].sum()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--no-run", action="store_true",
                    help="only compare the tables already built")
    ap.add_argument("--figure", help="write the errors over the plane")
    args = ap.parse_args()
    results, runs = {}, {}
    for name in SCENES:
        path = HERE / f"{name}.h5"
        if not args.no_run:
            path = build(name, args.jobs)
        results[name] = scaling_errors(path), timing(path)
        runs[name] = scaling_errors(path, at="runs")
    print("| scene | at | points | inside both | median | 95th pct | "
          f"median, D > {DEFORM_SPLIT} | 95th pct, D > {DEFORM_SPLIT} | "
          "mean (signed) | runs (converged) | runs' s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, ((area, deform, emod, err), times) in results.items():
        for at, (_, dfm, _, e) in (("records", (area, deform, emod, err)),
                                   ("runs", runs[name])):
            ok = np.isfinite(e)
            big = ok & (dfm > DEFORM_SPLIT)
            a = np.abs(e[ok]) * 100
            b = np.abs(e[big]) * 100
            print(f"| {SCENES[name][1]} | {at} | {e.size} | {ok.sum()} | "
                  f"{np.median(a):.2f} % | {np.percentile(a, 95):.2f} % | "
                  f"{np.median(b):.2f} % | {np.percentile(b, 95):.2f} % | "
                  f"{np.mean(e[ok]) * 100:+.2f} % | {times[0]} ({times[1]}) "
                  f"| {times[2]:.0f} |")
    if args.figure:
        _figure(results, args.figure)


def _figure(results, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results),
                                                       3.8),
                             sharey=True, constrained_layout=True)
    for ax, (name, ((area, deform, _, err), _)) in zip(axes,
                                                       results.items()):
        ok = np.isfinite(err)
        art = ax.scatter(area[ok], deform[ok], c=err[ok] * 100, s=6,
                         cmap="RdBu_r", vmin=-5, vmax=5)
        ax.set_title(SCENES[name][1], fontsize=10)
        ax.set_xlabel("area [um$^2$]")
    axes[0].set_ylabel("deformation")
    fig.colorbar(art, ax=axes, label="scaled HE-2D-NGS-26 / scene table "
                                     "- 1 [%]")
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()

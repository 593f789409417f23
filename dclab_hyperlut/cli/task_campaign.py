"""``dclab-hyperlut campaign``: the runs of a table, stored as they finish"""
from __future__ import annotations

import argparse
import sys

from .scene_options import (add_runner_arguments, add_sampling_arguments,
                            add_scene_arguments, sampling_from_args,
                            scene_from_args)

EPILOG = """\
Radii are equidistant in r^2, Young's moduli in E^(-1/2). Each finished
run (converged or not) is appended to STORE (HDF5) at once; running the
same command again resumes: runs in the store are skipped, and so are
the moduli at and below a stalled continuation (--retry-failed runs
them again). Build the table with 'dclab-hyperlut build-table STORE'.

--like OTHER takes the radii and moduli of OTHER's converged runs
instead of the sampling: the same table at another --resolution, as far
as OTHER reached (no time spent searching for the soft edge again).
--only-radii keeps some of the radii, as printed (e.g. 4.33 9.12): with
--retry-failed and a smaller --min-step, it searches again where these
continuations stalled sooner than wanted.
--min-step trades reach at a stall for time: the continuation's step is
halved after each failure down to this relative change of E (default
0.002; each failed step of a medium-preset cell costs about 100 s).
--chord-contraction X lets Newton's method reuse its last Jacobian for
a step that cuts the residual X-fold (0.25: about half the time of a
continuation; default 0, Newton's method; docs/solver-cost.md).

exit codes: 0 every planned run stored, 1 a radius failed (run again to
resume it) or a bad scene, 2 bad command line.
"""


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "campaign", help="simulate the runs of a table (solver extra)",
        description="Simulate a cell at every radius and Young's modulus "
                    "of the sampling, in parallel, one continuation per "
                    "radius, and store every run as it finishes.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("store", metavar="STORE", help="run store (HDF5)")
    add_sampling_arguments(ap)
    add_scene_arguments(ap, cell=False)
    add_runner_arguments(ap)
    ap.add_argument("--like", metavar="OTHER",
                    help="the radii and moduli of the converged runs of "
                         "the run store OTHER (same scene up to the "
                         "resolution), instead of the sampling")
    ap.add_argument("--lacking", metavar="NAME",
                    help="with --like: only the radii where a converged "
                         "run of OTHER lacks the stored quantity NAME")
    ap.add_argument("--only-radii", metavar="UM", type=float, nargs="+",
                    help="only these radii [um] of the sampling or of "
                         "--like, as printed (matched to 0.5 %%)")
    for flag, what in (
            ("--retry-failed", "run not-converged runs again"),
            ("--contour", "store the contours (about 64 kB per run)"),
            ("--no-progress", "no progress bar")):
        ap.add_argument(flag, action="store_true", help=what)
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..solver.campaign.planning import moduli_reached, only_radii
    from ..solver.campaign.runner import run_campaign
    try:
        scene = scene_from_args(args)
        if args.lacking and not args.like:
            raise ValueError("--lacking needs --like OTHER")
        if args.like:
            emoduli = moduli_reached(args.like, scene, lacking=args.lacking)
            radii = list(emoduli)
        else:
            radii, emoduli = sampling_from_args(args, scene)
        if args.only_radii:
            radii, emoduli = only_radii(radii, emoduli, args.only_radii)
        summary = run_campaign(
            args.store, scene, radii, emoduli, executor=args.scheduler,
            jobs=args.jobs, progress=not args.no_progress,
            retry_failed=args.retry_failed, contour=args.contour,
            min_step=args.min_step,
            chord_contraction=args.chord_contraction)
    except (ValueError, ImportError, OSError) as exc:
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    for error in summary.errors:
        print(f"FAILED: {error}", file=sys.stderr)
    print(summary.describe())
    return 0 if not summary.errors else 1

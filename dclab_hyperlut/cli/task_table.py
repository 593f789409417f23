"""``dclab-hyperlut table``: a look-up table for the user's own scene

The campaign (``campaign``), the table (``build-table``) and its
installation in the user's tables folder, in one command.
"""
from __future__ import annotations

import argparse
import datetime
import pathlib
import re
import shutil
import sys

from .scene_options import (add_runner_arguments, add_sampling_arguments,
                            add_scene_arguments, sampling_from_args,
                            scene_from_args)

EPILOG = """\
The runs go to OUTPUT's run store (OUTPUT with the suffix .runs.h5) as
they finish: the same command again resumes the campaign. The table is
written to OUTPUT and copied to the user's tables folder
($DCLAB_HYPERLUT_TABLES, else ~/.local/share/dclab-hyperlut/tables),
where 'import dclab_hyperlut' finds it by its identifier for
get_emodulus, convert and dclab ('--no-install': OUTPUT alone).

example:
  dclab-hyperlut table --geometry cylinder --channel-width 30 \\
      --flow-rate 0.16 --medium "0.49% MC-PBS" --temperature 25 \\
      --resolution coarse -o my-scene.h5

exit codes: 0 the table was written, 1 a radius failed (run again to
resume it), too few runs or a bad scene, 2 bad command line.
"""


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "table", help="a look-up table for your own scene (solver extra)",
        description="Simulate the runs of a table for a scene of your own "
                    "(channel, flow rate, medium), build and clean the "
                    "table and install it for use by identifier.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", required=True, metavar="FILE",
                    help="the table (HDF5)")
    ap.add_argument("--identifier", metavar="ID",
                    help="the table's identifier, dclab's pattern "
                         "material-dimension-method-year (default: from "
                         "OUTPUT's name, e.g. my-scene.h5 -> "
                         "HE-2D-Myscene-YY)")
    add_scene_arguments(ap, cell=False, medium=True)
    add_sampling_arguments(ap)
    add_runner_arguments(ap)
    ap.add_argument("--min-runs", type=int, metavar="N",
                    help="fewest valid runs to build from (default 20)")
    ap.add_argument("--no-install", action="store_true",
                    help="do not copy the table to the user's tables "
                         "folder")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar")
    ap.set_defaults(run=run)


def identifier_from_name(path: pathlib.Path, scene) -> str:
    """``<HE|LE>-<2D|3D>-<Name>-<yy>`` from a file name: its letters and
    digits, the first upper case (a leading digit gets a "U")"""
    from ..solver.tables.build import default_identifier
    material, dim, _, _ = default_identifier(scene).split("-")
    name = re.sub(r"[^A-Za-z0-9]", "", path.stem) or "User"
    name = name[0].upper() + name[1:]
    if not name[0].isalpha():
        name = "U" + name
    year = datetime.date.today().strftime("%y")
    return f"{material}-{dim}-{name}-{year}"


def run(args: argparse.Namespace) -> int:
    from ..catalog import lut_data_dir, register_with_dclab, user_tables_dir
    from ..solver.campaign.runner import run_campaign
    from ..solver.tables.build import build_table, check_identifier
    output = pathlib.Path(args.output)
    store = output.with_suffix(".runs.h5")
    try:
        scene = scene_from_args(args)
        identifier = args.identifier or identifier_from_name(output, scene)
        check_identifier(identifier, scene)  # dclab's identifiers too
        shipped = {p.stem for p in lut_data_dir().glob("*.h5")}
        if identifier in shipped:
            raise ValueError(f"{identifier!r} is a shipped table's "
                             "identifier; choose another (--identifier)")
        radii, emoduli = sampling_from_args(args, scene)
        summary = run_campaign(
            store, scene, radii, emoduli, executor=args.scheduler,
            jobs=args.jobs, progress=not args.no_progress,
            min_step=args.min_step,
            chord_contraction=args.chord_contraction)
        for error in summary.errors:
            print(f"FAILED: {error}", file=sys.stderr)
        print(summary.describe())
        if summary.errors:
            print("ERROR: the campaign is incomplete; run the same command "
                  "again to resume it", file=sys.stderr)
            return 1
        options = {} if args.min_runs is None else {"min_runs": args.min_runs}
        built = build_table(store, identifier=identifier, output=output,
                            scene=scene, **options)
    except (ValueError, ImportError, OSError) as exc:
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    print(built.report.describe())
    print(f"table {identifier}: {len(built.table.records)} records from "
          f"{built.counts['valid']} valid runs, written to {built.path}")
    if not args.no_install:
        folder = user_tables_dir()
        folder.mkdir(parents=True, exist_ok=True)
        installed = folder / f"{identifier}.h5"
        shutil.copyfile(built.path, installed)
        register_with_dclab([installed])
        print(f"installed as {identifier} in {folder}")
    return 0

"""``dclab-hyperlut convert``: store the Young's modulus with .rtdc files"""
from __future__ import annotations

import argparse
import signal
import sys

#: The viscosity model of MC-PBS by default (``dataset.DEFAULT_VISC_MODEL``,
#: repeated so that ``convert --help`` imports neither dclab nor SciPy)
DEFAULT_VISC_MODEL = "buyukurganci-2022"

EPILOG = """\
Settings come from each file's metadata (channel width, flow rate, pixel
size, medium, the per-event 'temp' feature or [setup] temperature); the
options override them. Outputs <stem>_hyperlut.rtdc hold 'emodulus', the
input's metadata, a file basin to the input (or copies of its features)
and the logs 'dclab-hyperlut' and 'dclab-hyperlut-warnings'. Inputs are
never modified.

exit codes: 0 all files converted or skipped, 1 a file failed, an
output was in conflict (see --force) or there was nothing to convert, 2
bad command line, 128 + N stopped by signal N (130 Ctrl-C, 143 SIGTERM,
129 SIGHUP).
"""


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "convert", help="store the Young's modulus with .rtdc files",
        description="Compute the Young's modulus of RT-DC measurements and "
                    "write it, with the input's metadata and a basin to "
                    "the input, to <stem>_hyperlut.rtdc.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+", metavar="PATH",
                    help=".rtdc files or folders")
    ap.add_argument("-r", "--recursive", action="store_true",
                    help="walk folders recursively")
    ap.add_argument("-o", "--output-dir", metavar="DIR",
                    help="write the outputs here (mirroring the folder "
                         "tree with -r) instead of next to the inputs")
    ap.add_argument("--lut", metavar="ID_OR_PATH",
                    help="look-up table (default: dclab's square-channel "
                         "table HE-3D-FEM-22; see 'dclab-hyperlut luts')")
    medium = ap.add_mutually_exclusive_group()
    medium.add_argument("--medium", help="medium name, e.g. '0.59%% MC-PBS'")
    medium.add_argument("--viscosity", type=float, metavar="MPA_S",
                        help="viscosity of the medium [mPa s]")
    medium.add_argument("--power-law", type=float, nargs=2,
                        metavar=("M", "N"),
                        help="power-law medium: consistency M [Pa s^n] and "
                             "flow index N")
    ap.add_argument("--temperature", type=float, metavar="DEGC",
                    help="temperature [degC] (default: the 'temp' feature, "
                         "else [setup] temperature)")
    ap.add_argument("--viscosity-model", default=DEFAULT_VISC_MODEL,
                    choices=["buyukurganci-2022", "herold-2017"],
                    help="viscosity model of MC-PBS (default %(default)s)")
    ap.add_argument("--pixel-size", type=float, metavar="UM",
                    help="pixel size [um] (default: [imaging] pixel size)")
    ap.add_argument("--channel-width", type=float, metavar="UM",
                    help="channel width [um] (default: from the file)")
    ap.add_argument("--flow-rate", type=float, metavar="UL_S",
                    help="flow rate [uL/s] (default: from the file)")
    ap.add_argument("--copy-features", action="store_true",
                    help="copy the input's features instead of a basin")
    ap.add_argument("--force", action="store_true",
                    help="overwrite outputs made with other settings")
    ap.add_argument("-j", "--jobs", type=int, metavar="N",
                    help="files in parallel (default: number of cores)")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar")
    ap.add_argument("--debug", action="store_true",
                    help="show tracebacks")
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..convert import ConversionInterrupted, convert
    from ..errors import describe_error

    def say(line: str) -> None:
        # above the progress bar, if any
        tqdm.write(line, file=sys.stderr)

    def report(res) -> None:
        if res.status in ("failed", "conflict"):
            say(f"{res.status.upper()}: {res.path_in}: {res.message}")
        elif res.status == "converted" and res.few_valid:
            say(f"WARNING: {res.path_in}: {res.describe_valid()} (the rest "
                "lie outside the table)")
        for note in res.notes:
            say(f"note: {res.path_in}: {note}")

    try:
        summary = convert(
            args.paths, output_dir=args.output_dir, recursive=args.recursive,
            lut_data=args.lut, medium=args.medium,
            temperature=args.temperature, visc_model=args.viscosity_model,
            viscosity=args.viscosity, power_law=args.power_law,
            px_um=args.pixel_size, channel_width=args.channel_width,
            flow_rate=args.flow_rate, copy_features=args.copy_features,
            force=args.force, jobs=args.jobs,
            progress=not args.no_progress, debug=args.debug,
            on_result=report)
    except ConversionInterrupted as exc:
        if exc.summary is not None:
            print(exc.summary.describe())
        print(f"Interrupted by {signal.Signals(exc.signum).name}: no "
              "output was started after it; the files in progress were "
              "not written.", file=sys.stderr)
        return 128 + exc.signum
    except ValueError as exc:  # impossible settings, before any file
        if args.debug:
            raise
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:
        if args.debug:
            raise
        print(f"ERROR: {describe_error(exc)}", file=sys.stderr)
        return 1
    for folder in summary.empty_folders:
        say(f"WARNING: {folder}: no .rtdc file"
            + ("" if args.recursive else " (-r walks subfolders)"))
    for res in summary.results:
        if res.status == "skipped":
            print(f"skipped: {res.path_in}: {res.message}")
    if not summary.results:
        print("Nothing to convert.", file=sys.stderr)
        return 1
    print(summary.describe())
    return 0 if summary.ok else 1

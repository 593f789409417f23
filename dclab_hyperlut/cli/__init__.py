"""Command line: ``dclab-hyperlut <command> ...``

Each command lives in ``task_<command>.py`` with ``add_parser`` (its
argparse sub-parser) and ``run`` (what the console script calls), and
wraps a documented Python function.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from .._version import __version__

#: Commands in the order of ``--help``: name -> (module, one-line help).
#: Only the module of the command that runs is imported (the others
#: import dclab, SciPy or the solver); the help lines are repeated here
#: for ``dclab-hyperlut --help`` (a test checks they agree).
TASKS = {
    "convert": ("task_convert", "store the Young's modulus with .rtdc files"),
    "plot": ("task_plot", "PNG of a table's isoelasticity lines"),
    "luts": ("task_luts", "list the available look-up tables"),
    "example": ("task_example", "Young's modulus of a synthetic measurement"),
    "simulate": ("task_simulate",
                 "simulate one cell in a channel (solver extra)"),
    "campaign": ("task_campaign",
                 "simulate the runs of a table (solver extra)"),
    "build-table": ("task_build_table",
                    "build a look-up table from a run store"),
    "table": ("task_table",
              "a look-up table for your own scene (solver extra)"),
}


def task_module(command: str):
    """The module ``task_<command>`` of a command (imported on demand)"""
    return importlib.import_module(f".{TASKS[command][0]}", __name__)


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``dclab-hyperlut``

    Parameters
    ----------
    command
        Build the full sub-parser of this command only, and a
        placeholder (its help line) for the others; default: every
        command in full
    """
    ap = argparse.ArgumentParser(
        prog="dclab-hyperlut",
        description="Hyperelastic Young's-modulus look-up tables for RT-DC.")
    ap.add_argument("--version", action="version",
                    version=f"dclab-hyperlut {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (_, help_line) in TASKS.items():
        if command is None or name == command:
            task_module(name).add_parser(sub)
        else:
            sub.add_parser(name, help=help_line, add_help=False)
    return ap


def _command(argv: list[str]) -> str | None:
    """The command named on a command line (the first non-option)"""
    for arg in argv:
        if arg == "--":
            continue
        if not arg.startswith("-"):
            return arg if arg in TASKS else None
    return None


#: Exit code after Ctrl-C (128 + SIGINT, as a shell reports it)
EXIT_INTERRUPTED = 130
#: Exit code when stdout's reader has gone (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code"""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser(_command(argv) or "").parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        if getattr(args, "debug", False):
            raise
        print("Interrupted.", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader stopped reading (`| head`): no traceback, and none
        # from the interpreter's last flush of stdout either
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE

"""Command line: ``dclab-hyperlut <command> ...``

Each command lives in ``task_<command>.py`` with ``add_parser`` (its
argparse sub-parser) and ``run`` (what the console script calls), and
wraps a documented Python function.
"""
from __future__ import annotations

import argparse
import os
import sys

from . import (task_build_table, task_campaign, task_convert, task_example,
               task_luts, task_plot, task_simulate)
from .._version import __version__

#: Commands in the order of ``--help``
TASKS = [task_convert, task_plot, task_luts, task_example, task_simulate,
         task_campaign, task_build_table]


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``dclab-hyperlut``"""
    ap = argparse.ArgumentParser(
        prog="dclab-hyperlut",
        description="Hyperelastic Young's-modulus look-up tables for RT-DC.")
    ap.add_argument("--version", action="version",
                    version=f"dclab-hyperlut {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for task in TASKS:
        task.add_parser(sub)
    return ap


#: Exit code after Ctrl-C (128 + SIGINT, as a shell reports it)
EXIT_INTERRUPTED = 130
#: Exit code when stdout's reader has gone (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code"""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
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

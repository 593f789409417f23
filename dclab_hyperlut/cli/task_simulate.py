"""``dclab-hyperlut simulate``: one steady fluid-structure simulation"""
from __future__ import annotations

import argparse
import json
import logging
import sys

from .scene_options import (add_chord_argument, add_scene_arguments,
                            scene_from_args)


def add_parser(subparsers) -> None:
    ap = subparsers.add_parser(
        "simulate", help="simulate one cell in a channel (solver extra)",
        description="Steady shape and speed of one cell in a channel. "
                    "Every option defaults to the seed paper's scene "
                    "(20 um, 0.04 uL/s, 0.6 % MC-PBS power law, "
                    "neo-Hookean, incompressible). Progress (the "
                    "continuation's steps in E) goes to stderr.")
    add_scene_arguments(ap, cell=True)
    add_chord_argument(ap)
    ap.add_argument("--json", action="store_true",
                    help="print one JSON object on one line, with a "
                         "\"units\" map of its quantities")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress on stderr")
    ap.set_defaults(run=run)


class _Stderr(logging.Handler):
    """Log records as lines on the current ``sys.stderr``"""

    def emit(self, record):
        print(self.format(record), file=sys.stderr, flush=True)


def _progress_to_stderr() -> None:
    """The continuation's steps (its INFO log) on stderr, once per
    process"""
    log = logging.getLogger("dclab_hyperlut.solver.core.continuation")
    if not any(isinstance(h, _Stderr) for h in log.handlers):
        log.addHandler(_Stderr())
    log.setLevel(logging.INFO)


def run(args: argparse.Namespace) -> int:
    if not args.quiet:
        _progress_to_stderr()
    try:
        from ..solver import simulate
        result = simulate(scene_from_args(args),
                          chord_contraction=args.chord_contraction)
    except ImportError as exc:
        print(f"ERROR: the solver needs NGSolve: pip install "
              f"'dclab-hyperlut[solver]' ({exc})", file=sys.stderr)
        return 1
    except (ValueError, NotImplementedError) as exc:
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result.as_dict(units=True)))
    else:
        if result.converged:
            print(f"deform {result.deform:.6f}, area {result.area_um:.3f} "
                  f"um^2, volume {result.volume:.2f} um^3, inertia ratio "
                  f"{result.inert_ratio:.5f}, cell speed "
                  f"{result.cell_speed:.5f} m/s")
        else:
            print(f"NOT CONVERGED: {result.reason} (residual "
                  f"{result.residual:.2e})")
        print(f"{result.ndof} degrees of freedom, {result.seconds:.1f} s")
    return 0 if result.converged else 1

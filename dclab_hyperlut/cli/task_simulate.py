"""``dclab-hyperlut simulate``: one steady fluid-structure simulation"""
from __future__ import annotations

import argparse
import json
import sys


def add_parser(subparsers) -> None:
    from ..solver.scene import Fluid, Scene
    default = Scene()
    ap = subparsers.add_parser(
        "simulate", help="simulate one cell in a channel (solver extra)",
        description="Steady shape and speed of one cell in a channel. "
                    "Every option defaults to the seed paper's scene "
                    "(20 um, 0.04 uL/s, 0.6 %% MC-PBS power law, "
                    "neo-Hookean, incompressible).")
    ap.add_argument("--geometry", choices=["cylinder", "square"],
                    default=default.geometry)
    ap.add_argument("--radius", type=float, default=default.radius,
                    help="cell radius [um] (default %(default)s)")
    ap.add_argument("--emodulus", type=float, default=default.emodulus,
                    help="Young's modulus [kPa] (default %(default)s)")
    ap.add_argument("--channel-width", type=float,
                    default=default.channel_width,
                    help="channel width [um] (default %(default)s)")
    ap.add_argument("--flow-rate", type=float, default=default.flow_rate,
                    help="flow rate [uL/s] (default %(default)s)")
    fluid = ap.add_mutually_exclusive_group()
    fluid.add_argument("--viscosity", type=float, metavar="MPA_S",
                       help="Newtonian fluid of this viscosity [mPa s]")
    fluid.add_argument("--power-law", type=float, nargs=2,
                       metavar=("M", "N"),
                       default=(Fluid().m, Fluid().n),
                       help="power-law fluid, M [Pa s^n] and N (default "
                            "%(default)s)")
    ap.add_argument("--material", choices=["neo-hookean", "linear-elastic"],
                    default=default.material)
    ap.add_argument("--inertia", action="store_true",
                    help="include the fluid's inertia")
    ap.add_argument("--resolution", choices=["coarse", "medium", "fine"],
                    default=default.resolution)
    ap.add_argument("--json", action="store_true",
                    help="print one JSON object on one line")
    ap.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    try:
        from ..solver import Fluid, Scene, simulate
        fluid = (Fluid("newtonian", viscosity=args.viscosity)
                 if args.viscosity is not None else
                 Fluid("power-law", m=args.power_law[0],
                       n=args.power_law[1]))
        scene = Scene(geometry=args.geometry, channel_width=args.channel_width,
                      flow_rate=args.flow_rate, fluid=fluid,
                      material=args.material, emodulus=args.emodulus,
                      radius=args.radius, inertia=args.inertia,
                      resolution=args.resolution)
        result = simulate(scene)
    except ImportError as exc:
        print(f"ERROR: the solver needs NGSolve: pip install "
              f"'dclab-hyperlut[solver]' ({exc})", file=sys.stderr)
        return 1
    except (ValueError, NotImplementedError) as exc:
        print(f"ERROR: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result.as_dict()))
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

"""Where one radius's continuation spends its time: a timed DEBUG trace

Runs ``run.continuation`` for one radius along the moduli a campaign
``--like`` the coarse store gives it (as ``dclab-hyperlut campaign``
does), with the solver's DEBUG log on stderr, each line prefixed by the
milliseconds since the start; one ``RESULT`` JSON line per result on
stdout; at the end the seconds spent in continuation steps, in
successful and in failed remeshings (the time up to each event of
``dclab_hyperlut.solver.core.continuation``'s log, attributed to that event), and the
unknowns after each remeshing.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/trace_continuation.py \\
        9.608 medium --chord-contraction 0.25 2> trace.log

(session 12: the medium campaign's r = 9.61 and 3.09 um)
"""
from __future__ import annotations

import argparse
import json
import logging
import time

from dclab_hyperlut.solver import Scene

from dclab_hyperlut.solver.core import continuation as run
from dclab_hyperlut.solver.campaign.planning import moduli_reached


class Ledger(logging.Handler):
    """Seconds between the continuation's log events, by kind"""

    def __init__(self):
        super().__init__(logging.DEBUG)
        self.last = time.perf_counter()
        self.seconds = {"steps": 0.0, "remeshings": 0.0,
                        "failed remeshings": 0.0}
        self.count = dict.fromkeys(self.seconds, 0)

    def emit(self, record):
        msg = record.getMessage()
        if msg.startswith("remeshed at"):
            return  # follows the remeshing's own line at once
        if msg.startswith("remesh") and "failed" in msg:
            kind = "failed remeshings"
        elif msg.startswith("after remesh"):
            kind = "failed remeshings"
        elif msg.startswith("remesh"):
            kind = "remeshings"
        else:
            kind = "steps"
        now = time.perf_counter()
        self.seconds[kind] += now - self.last
        self.count[kind] += 1
        self.last = now


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("radius", type=float, help="[um], nearest store radius")
    ap.add_argument("resolution", choices=["coarse", "medium", "fine"])
    ap.add_argument("--chord-contraction", type=float, default=0.0)
    ap.add_argument("--min-step", type=float, default=0.02)
    ap.add_argument("--like", default="lut_data/stores/HE-2D-NGS-26-coarse.h5")
    ap.add_argument("--emoduli", type=float, nargs="+",
                    help="[kPa] instead of the store's")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING,
                        format="%(relativeCreated)9.0f %(name)s %(message)s")
    logging.getLogger("dclab_hyperlut.solver").setLevel(logging.DEBUG)
    ledger = Ledger()
    logging.getLogger("dclab_hyperlut.solver.core.continuation").addHandler(ledger)
    plan = moduli_reached(args.like, Scene(resolution=args.resolution))
    radius = min(plan, key=lambda k: abs(k - args.radius))
    scene = Scene(radius=radius, resolution=args.resolution)
    emoduli = args.emoduli or list(plan[radius])
    print(json.dumps({"radius": radius, "emoduli": emoduli}))
    t0 = time.perf_counter()
    ndof = []
    for result in run.continuation(scene, emoduli,
                                   min_step=args.min_step,
                                   chord_contraction=args.chord_contraction):
        d = result.as_dict()
        ndof.append(d["ndof"])
        keys = ("converged", "reason", "seconds", "emodulus_reached",
                "deform", "remeshings", "remesh_failures", "ndof")
        print("RESULT", json.dumps({"emodulus": d["scene"]["emodulus"]}
                                   | {k: d[k] for k in keys}), flush=True)
    total = time.perf_counter() - t0
    print(json.dumps({"seconds": total,
                      "by kind": {k: round(v, 1)
                                  for k, v in ledger.seconds.items()},
                      "events": ledger.count,
                      "unknowns": sorted(set(ndof), key=ndof.index)}))


if __name__ == "__main__":
    main()

"""Full-remeshing threshold: one continuation per radius at a given
`run.FULL_REMESH_TURN`, through the campaign's moduli; one JSON line per
run (compare with a store's runs at the default)

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/remesh_threshold.py 1.0 out.jsonl \\
        8.04506123 8.59759438 9.1167016
"""
import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from dclab_hyperlut.solver import run, sampling  # noqa: E402
from dclab_hyperlut.solver.core.scene import Scene  # noqa: E402


def main() -> None:
    run.FULL_REMESH_TURN = float(sys.argv[1])
    radii = [float(r) for r in sys.argv[3:]]
    emoduli = sampling.sample_emoduli(14)
    with open(sys.argv[2], "a", encoding="utf-8") as out:
        for r in radii:
            for res in run.continuation(Scene(radius=r, resolution="coarse"),
                                        emoduli):
                rec = {"turn": run.FULL_REMESH_TURN, "radius": r,
                       "emodulus": res.scene["emodulus"],
                       "reached": res.emodulus_reached,
                       "converged": res.converged, "deform": res.deform,
                       "area_um": res.area_um, "seconds": res.seconds,
                       "reason": res.reason}
                out.write(json.dumps(rec) + "\n")
                out.flush()


if __name__ == "__main__":
    main()

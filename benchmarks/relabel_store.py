"""Rename the solid law of the runs in a store (one-off migration)

The runs of ``lut_data/stores/LE-2D-NGS-validation-coarse.h5`` (now
``LE-2D-NGS-validation-svk-coarse.h5``; session 7) were computed with Saint Venant-Kirchhoff under the name "linear-elastic",
which now names Hooke's law in the Euler-Almansi strain
(:mod:`dclab_hyperlut.solver.core.solid_law`). This rewrites the store with
the scenes' ``material`` renamed and the run and family keys computed
anew; every other column, the contours and the row order are kept. The
old file is kept beside it with the suffix ``.bak`` until the new one is
written.

Usage::

    python benchmarks/relabel_store.py \\
        lut_data/stores/LE-2D-NGS-validation-coarse.h5 \\
        --old linear-elastic --new saint-venant-kirchhoff
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import shutil

from dclab_hyperlut.solver.campaign.store import (append_runs, family_key,
                                         read_runs, run_key)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    args = ap.parse_args()
    path = pathlib.Path(args.store)
    runs = read_runs(path, contour=True, latest=False)
    records, renamed = [], 0
    for _, row in runs.iterrows():
        rec = {k: v for k, v in row.items()
               if not (isinstance(v, float) and math.isnan(v))}
        scene = json.loads(rec["scene"])
        if scene["material"] == args.old:
            scene["material"] = args.new
            renamed += 1
        rec["scene"] = scene
        rec["versions"] = json.loads(rec["versions"] or "{}")
        rec["key"], rec["family"] = run_key(scene), family_key(scene)
        if rec.get("contour") is None:
            rec.pop("contour", None)
        records.append(rec)
    backup = path.with_suffix(path.suffix + ".bak")
    shutil.move(path, backup)
    append_runs(path, records)
    check = read_runs(path, contour=True, latest=False)
    assert len(check) == len(runs), (len(check), len(runs))
    backup.unlink()
    print(f"{path}: {renamed} of {len(runs)} runs renamed "
          f"{args.old!r} -> {args.new!r}")


if __name__ == "__main__":
    main()

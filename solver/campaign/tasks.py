"""One radius of a campaign: the task a worker runs, and its outcome
"""
from __future__ import annotations

from dataclasses import dataclass
import json
import os
import pathlib
import traceback
from typing import Callable, Iterable, Sequence

from ..core.scene import Scene
from .executors import SINGLE_THREADED
from .store import run_record

#: A runner: (scene, moduli [kPa]) -> one RunResult per modulus, from
#: stiff to soft (:func:`dclab_hyperlut.solver.core.continuation.continuation`)
Runner = Callable[[Scene, Sequence[float]], Iterable]


@dataclass(frozen=True)
class RadiusTask:
    """The moduli of one radius, solved in one continuation

    Parameters
    ----------
    scene
        The scene with the task's radius [µm]
    emoduli
        Young's moduli [kPa] not yet in the store
    shard
        JSON-lines file for the results (written only if its folder
        exists where the task runs)
    runner
        The runner (None: the solver's continuation)
    contour
        Keep the contours
    min_step
        The continuation's smallest step (None: the runner's default;
        :func:`dclab_hyperlut.solver.core.continuation.continuation`)
    chord_contraction
        Newton's chord steps (None: the runner's default; see
        :func:`dclab_hyperlut.solver.core.continuation.continuation`)
    """
    scene: Scene
    emoduli: tuple[float, ...]
    shard: str
    runner: Runner | None = None
    contour: bool = False
    min_step: float | None = None
    chord_contraction: float | None = None


@dataclass
class TaskOutcome:
    """What a task returns: its records and its error, if any"""
    records: list[dict]
    error: str | None = None


def solve_radius(task: RadiusTask) -> TaskOutcome:
    """Run one task (in a worker): records to the shard as they come

    Parameters
    ----------
    task
        The radius, its moduli and its shard

    Returns
    -------
    outcome
        The records (:func:`.store.run_record`) and the error (a
        traceback) if the runner raised
    """
    os.environ.update(SINGLE_THREADED)
    runner = task.runner
    if runner is None:
        from ..core.continuation import continuation as runner
    shard = pathlib.Path(task.shard)
    write = shard.parent.is_dir()  # the parent's folder, if shared
    records: list[dict] = []
    options = {name: value for name, value in
               (("min_step", task.min_step),
                ("chord_contraction", task.chord_contraction))
               if value is not None}
    try:
        for result in runner(task.scene, list(task.emoduli), **options):
            rec = run_record(result, contour=task.contour)
            records.append(rec)
            if write:
                with open(shard, "a", encoding="utf-8") as fd:
                    fd.write(json.dumps(rec) + "\n")
                    fd.flush()
                    os.fsync(fd.fileno())
    except Exception:
        return TaskOutcome(records, traceback.format_exc())
    return TaskOutcome(records)

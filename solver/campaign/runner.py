"""Campaigns: many runs, in parallel, stored as they finish, resumable

``run_campaign(store, scene, radii, emoduli)`` simulates every
(radius, Young's modulus) pair of the sampling (see :mod:`.sampling`)
and appends each finished run to the run store (:mod:`.store`).

One task per radius: :func:`dclab_hyperlut.solver.core.continuation.continuation`
goes from the rigid cell down through the radius's moduli, stiff to
soft, and yields one result per modulus. How a result reaches the store
while its radius is still running:

1. the worker appends the result as one JSON line to the task's shard
   file ``<store>.shards/<task>.jsonl`` (flushed and fsync'ed: a worker
   killed afterwards loses nothing);
2. the parent, the only writer of the store, polls the shards every
   `poll` seconds and appends their new lines to the store (a half
   written last line is left for the next poll);
3. when a task ends, its returned results (the same records) are
   appended if a shard did not bring them already (workers without the
   store's file system: see below), and its shard is deleted;
4. at the start of every campaign, shards left by a killed campaign
   are merged first.

Runs are keyed by their whole scene (:func:`.store.run_key`), so a
record is never stored twice, and a resumed campaign skips the runs the
store holds, converged or not. A radius whose continuation stalled
(a not-converged run stored at some modulus) is not tried again at that
modulus or softer ones unless ``retry_failed=True``. A task that raised
or whose worker died leaves its unfinished moduli out of the store: the
next campaign runs them.

Executors (one code path, ``concurrent.futures``):

- default: ``jobs`` local processes (``ProcessPoolExecutor``, "spawn"
  start method), started with ``OMP_NUM_THREADS=OPENBLAS_NUM_THREADS=
  MKL_NUM_THREADS=1`` (one single-threaded solver per core); on Linux
  they die with the parent (a campaign killed with kill -9 leaves no
  workers computing);
- a Dask scheduler address (``"tcp://host:8786"``): tasks go to the
  cluster's workers through ``distributed.Client(address)
  .get_executor()`` (extra ``distributed``);
- any ``concurrent.futures.Executor`` (e.g. a ``ThreadPoolExecutor``).

On a SLURM cluster with dask-jobqueue (``pip install dask-jobqueue``),
one worker process per core, single-threaded, on a file system shared
with the parent (so that the shards reach it during a radius)::

    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(
        cores=8, processes=8, memory="16GB", walltime="24:00:00",
        job_script_prologue=["export OMP_NUM_THREADS=1",
                             "export OPENBLAS_NUM_THREADS=1"])
    cluster.scale(jobs=4)  # 4 nodes, 32 workers
    run_campaign("runs.h5", Scene(), radii, emoduli,
                 executor=cluster.scheduler_address)

(A script that starts local processes needs the usual guard
``if __name__ == "__main__":`` around the campaign: the "spawn" workers
import it.) From the command line, with a scheduler started elsewhere:
``dclab-hyperlut campaign runs.h5 --scheduler tcp://host:8786``.
Without a shared file system the results of a radius reach the store
when its task ends.
"""
from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass, field
import os
import pathlib
import time
from typing import Callable, Sequence
import uuid

from ..core.continuation import SOFTEST_REASON, checked_min_step
from ..core.newton import checked_chord_contraction
from ..core.scene import Scene
from .executors import SINGLE_THREADED, environment, make_executor
from .planning import Moduli, plan_tasks
from .shards import Shards, shard_dir
from .store import append_runs, read_runs, run_key
from .tasks import RadiusTask, Runner, solve_radius


@dataclass
class CampaignSummary:
    """Counts of a campaign (runs, not radii)"""
    planned: int = 0
    skipped_done: int = 0
    skipped_stalled: int = 0
    stored: int = 0
    converged: int = 0
    not_converged: int = 0
    #: softest states of stalled radii, stored beyond the plan
    #: (:data:`dclab_hyperlut.solver.core.continuation.SOFTEST_REASON`)
    softest: int = 0
    errors: list[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def complete(self) -> bool:
        """Every planned run is in the store"""
        return not self.errors and self.stored == self.planned

    def describe(self) -> str:
        text = (f"{self.stored} of {self.planned} runs stored "
                f"({self.converged} converged, {self.not_converged} not), "
                f"{self.skipped_done} already in the store, "
                f"{self.skipped_stalled} skipped below a stall, "
                + (f"{self.softest} softest states of stalled radii "
                   "stored besides, " if self.softest else "")
                + f"{self.seconds:.1f} s")
        if self.errors:
            text += (f"; {len(self.errors)} radii failed (run the campaign "
                     "again to resume them)")
        return text


def run_campaign(store_path: str | os.PathLike, scene: Scene,
                 radii: Sequence[float], emoduli: Moduli,
                 executor: Executor | str | None = None,
                 jobs: int | None = None, progress: bool = True,
                 retry_failed: bool = False, contour: bool = False,
                 runner: Runner | None = None, poll: float = 2.0,
                 min_step: float | None = None,
                 chord_contraction: float | None = None) -> CampaignSummary:
    """Simulate every (radius, modulus) pair and store each run at once

    Parameters
    ----------
    store_path
        The run store (HDF5, created if missing; see :mod:`.store`)
    scene
        The scene of every run (channel, flow rate, fluid, material,
        resolution, ...); its radius and modulus are replaced
    radii
        Radii [µm] (:func:`.sampling.sample_radii`)
    emoduli
        Young's moduli [kPa] of every radius
        (:func:`.sampling.sample_emoduli`), or radius -> its moduli
        (:func:`moduli_reached`)
    executor
        None: `jobs` local processes; a Dask scheduler address: that
        cluster; or a ``concurrent.futures.Executor`` (not shut down)
    jobs
        Local processes (default: the number of cores)
    progress
        tqdm progress bar over the runs (stderr)
    retry_failed
        Run the stored not-converged runs again (and the moduli below
        a stall)
    contour
        Store the contours (about 64 kB per run)
    runner
        Replaces :func:`dclab_hyperlut.solver.core.continuation.continuation`, with
        its signature (tests, other solvers); must be picklable for
        process executors
    poll
        Seconds between two merges of the shards into the store
    min_step
        The continuation's smallest step (None: its default): a stall
        is searched for only down to this relative step of E
        (:func:`dclab_hyperlut.solver.core.continuation.continuation`)
    chord_contraction
        Newton's chord steps in the continuations (None: their default,
        :data:`dclab_hyperlut.solver.core.newton.CHORD_CONTRACTION`; 0: none)

    Returns
    -------
    summary
        Counts of planned, skipped, stored (converged or not) runs and
        the errors of failed tasks
    """
    t0 = time.perf_counter()
    if min_step is not None:  # a bad one fails here, not in the workers
        checked_min_step(min_step)
    if chord_contraction is not None:
        checked_chord_contraction(chord_contraction)
    for radius in radii:  # a cell that does not fit fails here
        scene.with_(radius=float(radius))
    store_path = pathlib.Path(store_path)
    folder = shard_dir(store_path)
    folder.mkdir(parents=True, exist_ok=True)
    shards = Shards(folder)
    stored = set(read_runs(store_path, latest=False)["key"])
    summary = CampaignSummary()
    bar = None

    def store(records: list[dict]) -> None:
        """Append the records not stored yet in this campaign"""
        new = []
        for rec in records:
            if rec["key"] not in stored:
                stored.add(rec["key"])
                new.append(rec)
        if not new:
            return
        append_runs(store_path, new)
        extra = sum(rec.get("reason") == SOFTEST_REASON for rec in new)
        summary.softest += extra
        summary.stored += len(new) - extra
        summary.converged += sum(bool(rec["converged"]) for rec in new) \
            - extra
        summary.not_converged = summary.stored - summary.converged
        if bar is not None:
            bar.update(len(new) - extra)
            bar.set_postfix(converged=summary.converged,
                            failed=summary.not_converged)

    # shards of a killed campaign first (not counted as this one's)
    leftover = shards.read_all()
    if leftover:
        append_runs(store_path, [r for r in leftover
                                 if r["key"] not in stored])
        stored.update(r["key"] for r in leftover)
    for path in list(folder.glob("*.jsonl")):
        shards.remove(path)
    todo, summary.skipped_done, summary.skipped_stalled = plan_tasks(
        store_path, scene, radii, emoduli, retry_failed=retry_failed)
    if retry_failed:  # their keys are stored: let the new runs in
        stored -= {run_key(scene.with_(radius=r, emodulus=e))
                   for r, es in todo.items() for e in es}
    summary.planned = sum(len(v) for v in todo.values())
    if not todo:
        shards.clear()
        summary.seconds = time.perf_counter() - t0
        return summary
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=summary.planned, unit="run", dynamic_ncols=True)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo)))
    cancel = True
    with environment(SINGLE_THREADED if executor is None else {}):
        pool, close = make_executor(executor, jobs)
        try:
            pending: dict[Future, RadiusTask] = {}
            # largest cells first: they take longest
            for radius in sorted(todo, reverse=True):
                task = RadiusTask(
                    scene=scene.with_(radius=radius),
                    emoduli=tuple(todo[radius]),
                    shard=str(folder / f"r{radius:.6f}-{uuid.uuid4().hex}"
                                       ".jsonl"),
                    runner=runner, contour=contour, min_step=min_step,
                    chord_contraction=chord_contraction)
                pending[pool.submit(solve_radius, task)] = task
            while pending:
                finished, _ = wait(pending, timeout=poll,
                                   return_when=FIRST_COMPLETED)
                for task in pending.values():
                    store(shards.read(pathlib.Path(task.shard)))
                for fut in finished:
                    task = pending.pop(fut)
                    _finish(fut, task, store, summary)
                    shards.remove(pathlib.Path(task.shard))
            cancel = False
        finally:
            # what the shards hold is kept, whatever stopped us
            store(shards.read_all())
            close(cancel)
            if bar is not None:
                bar.close()
    # (after an interruption, workers may still write: shards stay for
    # the next campaign)
    shards.clear()
    summary.seconds = time.perf_counter() - t0
    return summary


def _finish(fut: Future, task: RadiusTask, store: Callable,
            summary: CampaignSummary) -> None:
    """Store a finished task's records, note its error"""
    where = f"r = {task.scene.radius:.4g} um"
    try:
        outcome = fut.result()
    except Exception as exc:  # the worker died (BrokenProcessPool), ...
        summary.errors.append(f"{where}: {type(exc).__name__}: {exc}")
        return
    store(outcome.records)
    if outcome.error:
        last = outcome.error.strip().splitlines()[-1]
        summary.errors.append(f"{where}: {last}")
    elif len(outcome.records) < len(task.emoduli):
        summary.errors.append(f"{where}: the runner returned "
                              f"{len(outcome.records)} of "
                              f"{len(task.emoduli)} results")

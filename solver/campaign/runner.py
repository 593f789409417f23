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

from concurrent.futures import (FIRST_COMPLETED, Executor, Future,
                                ProcessPoolExecutor, wait)
import contextlib
import ctypes
from dataclasses import dataclass, field
import json
import math
import multiprocessing
import os
import pathlib
import signal
import sys
import time
import traceback
from typing import Callable, Iterable, Iterator, Mapping, Sequence
import uuid

import numpy as np

from ..core.continuation import SOFTEST_REASON, checked_min_step
from ..core.scene import Scene
from ..core.newton import checked_chord_contraction
from .store import (append_runs, family_key, read_runs, run_key, run_record,
                    scene_from_dict)

#: A runner: (scene, moduli [kPa]) -> one RunResult per modulus, from
#: stiff to soft (:func:`dclab_hyperlut.solver.core.continuation.continuation`)
Runner = Callable[[Scene, Sequence[float]], Iterable]

#: Environment of the local worker processes: one thread each
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                   "MKL_NUM_THREADS": "1"}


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
    #: (:data:`.run.SOFTEST_REASON`)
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


def _worker_init() -> None:
    """Local workers: single-threaded solvers that die with the parent"""
    os.environ.update(SINGLE_THREADED)
    if sys.platform.startswith("linux"):
        # a campaign killed with kill -9 takes its workers with it
        # (prctl PR_SET_PDEATHSIG), instead of leaving them computing
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables for processes started in the block"""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in old.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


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


def shard_dir(store_path: str | os.PathLike) -> pathlib.Path:
    """Folder of the shards of a store's running tasks"""
    path = pathlib.Path(store_path)
    return path.with_name(path.name + ".shards")


class _Shards:
    """The parent's reader of the shards: new complete lines only"""

    def __init__(self, folder: pathlib.Path):
        self.folder = folder
        self.offsets: dict[pathlib.Path, int] = {}

    def read(self, path: pathlib.Path) -> list[dict]:
        offset = self.offsets.get(path, 0)
        try:
            with open(path, "rb") as fd:
                fd.seek(offset)
                data = fd.read()
        except FileNotFoundError:
            return []
        end = data.rfind(b"\n") + 1  # a partial last line waits
        self.offsets[path] = offset + end
        out = []
        for line in data[:end].splitlines():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line cut by a killed writer
        return out

    def read_all(self) -> list[dict]:
        return [rec for path in sorted(self.folder.glob("*.jsonl"))
                for rec in self.read(path)]

    def remove(self, path: pathlib.Path) -> None:
        path.unlink(missing_ok=True)
        self.offsets.pop(path, None)

    def clear(self) -> None:
        """Remove every shard and the folder"""
        for path in list(self.folder.glob("*.jsonl")):
            self.remove(path)
        with contextlib.suppress(OSError):
            self.folder.rmdir()


def _make_executor(executor, jobs: int) -> tuple[Executor, Callable]:
    """The executor and how to close it"""
    if isinstance(executor, Executor):
        return executor, lambda cancel: None
    if isinstance(executor, str):
        try:
            from distributed import Client
        except ImportError:
            raise ImportError("A Dask scheduler needs the extra "
                              "'distributed': pip install "
                              "'dclab-hyperlut[distributed]'") from None
        client = Client(executor)
        pool = client.get_executor(pure=False)

        def close(cancel: bool) -> None:
            pool.shutdown(wait=not cancel)
            client.close()
        return pool, close
    if executor is not None:
        raise TypeError("`executor` must be None, a Dask scheduler address "
                        f"or a concurrent.futures.Executor, got {executor!r}")
    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init)

    def close(cancel: bool) -> None:
        pool.shutdown(wait=not cancel, cancel_futures=cancel)
    return pool, close


#: Young's moduli [kPa] of every radius, or radius [µm] -> its moduli
Moduli = Sequence[float] | Mapping[float, Sequence[float]]


def _moduli_of(emoduli: Moduli, radius: float) -> Sequence[float]:
    """The moduli of `radius` in a sampling (:data:`Moduli`)"""
    if not isinstance(emoduli, Mapping):
        return emoduli
    for key, values in emoduli.items():
        if math.isclose(float(key), radius, rel_tol=1e-9, abs_tol=0):
            return values
    raise ValueError(f"no Young's moduli given for the radius {radius} um")


def moduli_reached(store_path: str | os.PathLike, scene: Scene
                   ) -> dict[float, list[float]]:
    """The radii and moduli of another campaign's converged runs

    To run a table again at another resolution preset on the same
    sampling and only as far as it reached (the campaign of a coarse
    preset knows where each radius stalls: a finer one then spends no
    time searching for that edge). Softest states of stalled radii
    (:data:`.run.SOFTEST_REASON`) count as converged runs.

    Parameters
    ----------
    store_path
        The other campaign's run store
    scene
        The new campaign's scene: the stored runs must have the same
        scene up to radius, modulus and resolution preset

    Returns
    -------
    moduli
        Radius [µm] -> Young's moduli [kPa], stiff to soft
    """
    frame = read_runs(store_path)
    want = family_key(scene.with_(resolution="coarse"))
    same = np.array([family_key(scene_from_dict(sc).with_(
        resolution="coarse")) == want for sc in frame["scene"]], dtype=bool)
    frame = frame[same & frame["converged"].astype(bool).to_numpy()]
    if frame.empty:
        raise ValueError(f"{store_path} holds no converged run of this "
                         "scene (up to the resolution preset)")
    out: dict[float, list[float]] = {}
    for radius, emod in zip(frame["radius"].astype(float),
                            frame["emodulus"].astype(float)):
        out.setdefault(radius, []).append(emod)
    return {r: sorted(set(e), reverse=True) for r, e in sorted(out.items())}


def plan_tasks(store_path: str | os.PathLike, scene: Scene,
               radii: Sequence[float], emoduli: Moduli,
               retry_failed: bool = False
               ) -> tuple[dict[float, list[float]], int, int]:
    """The moduli each radius still needs

    Parameters
    ----------
    store_path
        The run store
    scene
        The campaign's scene (its radius and modulus are ignored)
    radii
        Radii [µm]
    emoduli
        Young's moduli [kPa] of every radius, or radius -> its moduli
        (:func:`moduli_reached`)
    retry_failed
        Run the not-converged runs again, and the moduli below them

    Returns
    -------
    todo
        Radius -> moduli to run, stiff to soft (radii without any left
        out)
    skipped_done
        Runs already in the store
    skipped_stalled
        Runs skipped at or below a stored stall of their radius
    """
    frame = read_runs(store_path)
    frame = frame[frame["family"] == family_key(scene)]
    converged = dict(zip(frame["key"], frame["converged"].astype(bool)))
    todo, done, stalled = {}, 0, 0
    for radius in sorted({float(r) for r in radii}):
        here = frame[np.isclose(frame["radius"].astype(float), radius,
                                rtol=1e-9, atol=0)]
        failed = here["emodulus"][~here["converged"].astype(bool)]
        stall = float(failed.max()) if len(failed) else 0.0
        left = []
        for emod in sorted({float(e) for e in _moduli_of(emoduli, radius)},
                           reverse=True):
            key = run_key(scene.with_(radius=radius, emodulus=emod))
            if key in converged and (converged[key] or not retry_failed):
                done += 1
            elif emod <= stall and not retry_failed:
                stalled += 1
            else:
                left.append(emod)
        if left:
            todo[radius] = left
    return todo, done, stalled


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
        :data:`dclab_hyperlut.solver.core.steady_fsi.CHORD_CONTRACTION`; 0: none)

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
    shards = _Shards(folder)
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
    with _environment(SINGLE_THREADED if executor is None else {}):
        pool, close = _make_executor(executor, jobs)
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

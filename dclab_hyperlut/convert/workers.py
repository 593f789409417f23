"""Worker processes of a conversion

Each worker converts one file at a time and starts once per run (forked
on Linux, so that it inherits the table its parent loaded). A worker

- dies with its parent (``PR_SET_PDEATHSIG`` on Linux: a run killed with
  SIGKILL leaves no worker computing);
- ignores SIGINT and SIGHUP, which its parent handles for the whole run
  (Ctrl-C reaches the terminal's whole process group);
- stops on SIGTERM (its parent's stop request): the file it converts is
  not published, its temporary file removed.

A worker that dies (a crash inside HDF5, a kill from outside) fails its
file only: its temporary file is removed and a new worker takes the
remaining files.
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
from multiprocessing.connection import wait
import os
import pathlib
import signal
import sys
import time
from typing import Callable, Sequence

from .file import convert_file
from .interrupt import STOP
from .outputs import remove_files, temporary_path
from .results import FileResult
from .settings import ConvertSettings

#: Seconds the workers get to stop after a stop request before they are
#: killed
STOP_TIMEOUT = 5.0

#: Seconds between two looks at the stop request while waiting
POLL = 0.1

_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            libc = ctypes.CDLL("libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before prctl
        os._exit(1)


def _worker_main(conn, parent: int) -> None:
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    STOP.install((signal.SIGTERM,))
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    from .. import lookup
    lookup.NUM_THREADS = 1
    task = None
    try:
        while True:
            task = conn.recv()
            if task is None:
                return
            conn.send(convert_file(*task))
            task = None
    except KeyboardInterrupt:
        if task is not None:
            name = signal.Signals(STOP.signum or signal.SIGTERM).name
            with contextlib.suppress(OSError):
                conn.send(FileResult(str(task[0]), str(task[1]), "failed",
                                     f"stopped by {name} before its output "
                                     "was written"))
    except (EOFError, BrokenPipeError):
        return


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main,
                                   args=(child, os.getpid()), daemon=True)
        self.process.start()
        child.close()
        #: (index, path_in, path_out) of the file it converts
        self.task: tuple[int, pathlib.Path, pathlib.Path] | None = None

    def give(self, index: int, path_in: pathlib.Path, path_out: pathlib.Path,
             args: tuple) -> None:
        self.task = (index, path_in, path_out)
        self.conn.send((path_in, path_out, *args))

    def died(self) -> FileResult:
        """The failed result of the file it converted when it died; its
        temporary file removed"""
        self.process.join(1)
        code = self.process.exitcode
        how = (f"was killed by signal {-code}" if code and code < 0
               else f"exited with code {code}")
        _, path_in, path_out = self.task
        remove_files([temporary_path(path_out, self.process.pid)])
        return FileResult(str(path_in), str(path_out), "failed",
                          f"the worker process {how} while converting it; "
                          "no output was written")


def _context():
    method = "fork" if sys.platform.startswith("linux") else "spawn"
    return multiprocessing.get_context(method)


def run_workers(pairs: Sequence[tuple[pathlib.Path, pathlib.Path]],
                settings: ConvertSettings, force: bool, debug: bool,
                jobs: int, done: Callable[[int, FileResult], None],
                stop_requested: Callable[[], bool]) -> bool:
    """Convert `pairs` on `jobs` workers; `done(index, result)` for each
    file as it finishes

    Returns
    -------
    complete
        False when `stop_requested()` ended the run early (the files
        not started have no result)
    """
    ctx = _context()
    args = (settings, force, debug)
    queue = list(enumerate(pairs))[::-1]
    workers = [_Worker(ctx) for _ in range(min(jobs, len(pairs)))]
    try:
        while queue or any(w.task for w in workers):
            if stop_requested():
                _stop(workers, done)
                return False
            for w in workers:
                if w.task is None and queue:
                    index, (path_in, path_out) = queue.pop()
                    w.give(index, path_in, path_out, args)
            busy = [w for w in workers if w.task]
            ready = wait([w.conn for w in busy]
                         + [w.process.sentinel for w in busy], POLL)
            for w in busy:
                if w.conn in ready or w.process.sentinel in ready:
                    _collect(w, done)
            for i, w in enumerate(workers):
                if not w.process.is_alive() and queue:
                    workers[i] = _Worker(ctx)
        return True
    finally:
        for w in workers:
            with contextlib.suppress(OSError):
                w.conn.send(None)
        for w in workers:
            w.process.join(STOP_TIMEOUT)
            if w.process.is_alive():
                w.process.kill()
                w.process.join()


def _collect(w: _Worker, done) -> None:
    """The result of a busy worker that answered or died"""
    index = w.task[0]
    result = None
    if w.conn.poll():
        with contextlib.suppress(EOFError, OSError):
            result = w.conn.recv()
    if result is None:
        if w.process.is_alive():
            return  # a spurious wake-up
        result = w.died()
    w.task = None
    done(index, result)


def _stop(workers: list[_Worker], done) -> None:
    """Stop every worker: SIGTERM, then SIGKILL after STOP_TIMEOUT"""
    for w in workers:
        if w.task and w.process.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(w.process.pid, signal.SIGTERM)
        elif not w.task:
            with contextlib.suppress(OSError):
                w.conn.send(None)
    deadline = time.monotonic() + STOP_TIMEOUT
    for w in workers:
        w.process.join(max(0.0, deadline - time.monotonic()))
        if w.process.is_alive():
            w.process.kill()
            w.process.join()
        if w.task:
            # finished just before the stop: its result counts
            if w.conn.poll():
                with contextlib.suppress(EOFError, OSError):
                    done(w.task[0], w.conn.recv())
                    w.task = None
                    continue
            remove_files([temporary_path(w.task[2], w.process.pid)])
            w.task = None

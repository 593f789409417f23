"""Where a campaign's tasks run: local single-threaded processes, a Dask cluster, or any executor

Local processes (``ProcessPoolExecutor``, "spawn" start method) are
started with ``OMP_NUM_THREADS=OPENBLAS_NUM_THREADS=MKL_NUM_THREADS=1``
and, on Linux, die with the parent; a Dask scheduler address
(``"tcp://host:8786"``) sends the tasks to the cluster's workers through
``distributed.Client(address).get_executor()``.
"""
from __future__ import annotations

from concurrent.futures import Executor, ProcessPoolExecutor
import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
from typing import Callable, Iterator

#: Environment of the local worker processes: one thread each
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                   "MKL_NUM_THREADS": "1"}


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
def environment(values: dict[str, str]) -> Iterator[None]:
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


def make_executor(executor, jobs: int) -> tuple[Executor, Callable]:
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

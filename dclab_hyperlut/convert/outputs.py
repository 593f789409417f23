"""Output files: names, collisions, temporary files and a lock per output

An output is written to a hidden temporary file in its folder, named
``.<hash of the output's name>.<pid>.hyperlut-tmp.rtdc`` (35 characters
whatever the output's name), and renamed when complete. While one
conversion checks, writes and renames an output it holds the output's
lock (``fcntl.flock`` on a hidden lock file beside it, removed on
release), so that concurrent runs on the same outputs follow each other
instead of overwriting each other; any temporary file of an output whose
lock is free is stale (its writer is gone) and is removed.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import pathlib
import time
from typing import Iterator

try:
    import fcntl
except ImportError:  # Windows: no locks
    fcntl = None

#: Suffix of the output files (and of the files the recursive walk skips)
OUTPUT_SUFFIX = "_hyperlut.rtdc"

#: Suffix of the temporary output files (dclab's writer wants .rtdc)
TEMP_SUFFIX = ".hyperlut-tmp.rtdc"

#: Suffix of the lock files
LOCK_SUFFIX = ".hyperlut-lock"

#: Seconds between two attempts at a lock held by another run
LOCK_POLL = 0.1


def find_inputs(paths: list[str | os.PathLike], recursive: bool = False,
                output_dir: str | os.PathLike | None = None
                ) -> tuple[list[tuple[pathlib.Path, pathlib.Path]],
                           list[str]]:
    """Input files and their output files

    Parameters
    ----------
    paths
        Files and folders; a folder contributes its ``*.rtdc`` files
        (with `recursive`, also those of its subfolders), except our
        own outputs
    recursive
        Walk folders recursively
    output_dir
        Write the outputs here (mirroring the folder tree below each
        given folder) instead of next to the inputs

    Returns
    -------
    pairs
        (input, output) paths, in a stable order, without duplicates
    empty
        The given folders that hold no input
    """
    pairs = {}
    empty = []
    for item in paths:
        item = pathlib.Path(item)
        if item.is_dir():
            found = item.rglob("*.rtdc") if recursive else item.glob("*.rtdc")
            files = [(f, item) for f in sorted(found)
                     if f.is_file() and not f.name.endswith(OUTPUT_SUFFIX)
                     and not f.name.endswith(TEMP_SUFFIX)]
            if not files:
                empty.append(str(item))
        else:
            files = [(item, item.parent)]
        for path, root in files:
            name = path.name[:-5] if path.suffix == ".rtdc" else path.name
            if output_dir is None:
                out = path.with_name(name + OUTPUT_SUFFIX)
            else:
                rel = path.parent.relative_to(root)
                out = pathlib.Path(output_dir) / rel / (name + OUTPUT_SUFFIX)
            pairs.setdefault(path.absolute(), out.absolute())
    return list(pairs.items()), empty


def collisions(pairs: list[tuple[pathlib.Path, pathlib.Path]]
               ) -> dict[pathlib.Path, list[pathlib.Path]]:
    """Outputs that more than one input would write: output -> inputs"""
    by_output: dict[pathlib.Path, list[pathlib.Path]] = {}
    for path_in, path_out in pairs:
        by_output.setdefault(path_out, []).append(path_in)
    return {out: ins for out, ins in by_output.items() if len(ins) > 1}


def _tag(path_out: pathlib.Path) -> str:
    return hashlib.md5(path_out.name.encode()).hexdigest()[:8]


def temporary_path(path_out: pathlib.Path, pid: int | None = None
                   ) -> pathlib.Path:
    """Temporary file of `path_out` written by process `pid`"""
    pid = os.getpid() if pid is None else pid
    return path_out.with_name(f".{_tag(path_out)}.{pid}{TEMP_SUFFIX}")


def temporary_files(path_out: pathlib.Path) -> list[pathlib.Path]:
    """Every temporary file of `path_out`, any process"""
    pattern = f".{_tag(path_out)}.*{TEMP_SUFFIX}"
    return sorted(path_out.parent.glob(pattern))


def remove_files(paths) -> None:
    for path in paths:
        with contextlib.suppress(OSError):
            path.unlink()


class OutputLock:
    """Exclusive lock of one output file among all processes

    The lock file ``.<hash>.hyperlut-lock`` is created beside the
    output and removed on release; an acquired lock is checked to still
    be the file at that path (another process may have removed it
    between our open and our lock), else it is taken anew.

    Attributes
    ----------
    waited
        Seconds spent waiting for another process to release it
    """

    def __init__(self, path_out: pathlib.Path):
        self.path = path_out.with_name(f".{_tag(path_out)}{LOCK_SUFFIX}")
        self.waited = 0.0
        self._fd: int | None = None

    def acquire(self, stop=lambda: False) -> None:
        """Wait for the lock; `stop()` True ends the wait with
        :class:`InterruptedError`"""
        if fcntl is None:
            return
        t0 = time.perf_counter()
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                if stop():
                    raise InterruptedError("stopped while waiting for the "
                                           "output's lock") from None
                time.sleep(LOCK_POLL)
                continue
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._fd = fd
                self.waited = time.perf_counter() - t0
                return
            os.close(fd)  # released and removed meanwhile: again

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> "OutputLock":
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


@contextlib.contextmanager
def locked_output(path_out: pathlib.Path, stop=lambda: False
                  ) -> Iterator[OutputLock]:
    """Hold `path_out`'s lock; its stale temporary files are removed"""
    lock = OutputLock(path_out)
    lock.acquire(stop)
    try:
        remove_files(temporary_files(path_out))
        yield lock
    finally:
        lock.release()


def publish(tmp: pathlib.Path, path_out: pathlib.Path) -> None:
    """Flush `tmp` to disk and rename it to `path_out` (atomic)"""
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path_out)
    with contextlib.suppress(OSError):
        dir_fd = os.open(path_out.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)

"""The whole run: inputs, collisions, workers, signals, summary"""
from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from typing import Callable

from ..catalog import default_lut, load_table
from ..dataset import DEFAULT_VISC_MODEL
from .outputs import collisions, find_inputs
from .results import ConversionInterrupted, ConversionSummary, FileResult
from .settings import ConvertSettings
from .workers import run_workers

#: The signals that stop a run (their handlers are restored after it)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _Signals:
    """Remember the first stop signal; the handlers only set a flag (the
    run looks at it between two waits)"""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, object] = {}

    def _handler(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum

    def __enter__(self) -> "_Signals":
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                old = signal.getsignal(signum)
                if old is signal.SIG_IGN:
                    continue  # e.g. SIGINT under nohup or in background
                self._old[signum] = old
                signal.signal(signum, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for signum, old in self._old.items():
            signal.signal(signum, old)


def convert(paths: list[str | os.PathLike],
            output_dir: str | os.PathLike | None = None,
            recursive: bool = False,
            lut_data: str | None = None,
            medium: str | None = None,
            temperature: float | None = None,
            visc_model: str = DEFAULT_VISC_MODEL,
            viscosity: float | None = None,
            power_law: tuple[float, float] | None = None,
            px_um: float | None = None,
            channel_width: float | None = None,
            flow_rate: float | None = None,
            copy_features: bool = False,
            force: bool = False,
            jobs: int | None = None,
            progress: bool = False,
            debug: bool = False,
            on_result: Callable[[FileResult], None] | None = None
            ) -> ConversionSummary:
    """Store the Young's modulus of RT-DC measurements in new .rtdc files

    Parameters
    ----------
    paths
        .rtdc files and folders
    output_dir
        Folder for the outputs (default: next to each input), mirroring
        the folder tree with `recursive`
    recursive
        Walk folders recursively (our own outputs are skipped)
    lut_data
        Table (default :func:`dclab_hyperlut.default_lut`)
    medium
        Medium name, overriding ``[setup] medium``
    temperature
        Temperature [°C], overriding the ``temp`` feature and
        ``[setup] temperature``
    visc_model
        Viscosity model for MC-PBS media
    viscosity
        Viscosity of the medium [mPa s] (instead of a medium name)
    power_law
        Power-law medium (m [Pa s^n], n) instead of a medium name
    px_um, channel_width, flow_rate
        Override the metadata [µm, µm, µL/s]
    copy_features
        Copy the input's features (also those reached through its
        basins) into the output instead of a basin
    force
        Overwrite outputs made from another input, table or settings
    jobs
        Files converted in parallel (worker processes; default: the
        number of cores)
    progress
        Show a progress bar (tqdm) on stderr
    debug
        Add tracebacks to the failure messages
    on_result
        Called with each :class:`FileResult` as it finishes

    Returns
    -------
    summary
        One :class:`FileResult` per input, and the totals

    Raises
    ------
    ConversionInterrupted
        When SIGINT, SIGTERM or SIGHUP stopped the run (no output is
        started after the signal; the files in progress are not
        published), with the finished files' summary as its
        attribute ``summary``
    ValueError
        For contradictory or impossible settings, before any file
    """
    t0 = time.perf_counter()
    if sum(x is not None for x in (medium, viscosity, power_law)) > 1:
        raise ValueError("Give only one of `medium`, `viscosity` and "
                         "`power_law`!")
    settings = ConvertSettings(
        lut=str(lut_data or default_lut()), medium=medium,
        temperature=temperature, visc_model=visc_model, viscosity=viscosity,
        power_law=tuple(power_law) if power_law is not None else None,
        px_um=px_um, channel_width=channel_width, flow_rate=flow_rate,
        copy_features=copy_features)
    # an unknown table fails before any file; the workers inherit its grid
    table = load_table(settings.lut)
    with contextlib.suppress(Exception):
        table.grid()
    pairs, empty = find_inputs(paths, recursive=recursive,
                               output_dir=output_dir)
    summary = ConversionSummary(empty_folders=empty)
    bar = None
    if progress and pairs:
        from tqdm import tqdm
        bar = tqdm(total=len(pairs), unit="file", dynamic_ncols=True)
    results: dict[int, FileResult] = {}

    def done(index: int, res: FileResult) -> None:
        results[index] = res
        summary.results.append(res)
        if bar is not None:
            elapsed = time.perf_counter() - t0
            bar.set_postfix_str(f"{summary.events / elapsed:.3g} events/s")
            bar.update(1)
        if on_result is not None:
            on_result(res)

    # two inputs, one output: neither is converted
    todo = []
    clash = collisions(pairs)
    for index, (path_in, path_out) in enumerate(pairs):
        others = [str(p) for p in clash.get(path_out, []) if p != path_in]
        if others:
            done(index, FileResult(
                str(path_in), str(path_out), "conflict",
                f"{path_out} would also be the output of "
                f"{', '.join(others)}; give them different output "
                "folders (-o)"))
        else:
            todo.append((index, path_in, path_out))
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    complete = True
    with _Signals() as sig:
        try:
            if todo:
                complete = run_workers(
                    [(p_in, p_out) for _, p_in, p_out in todo], settings,
                    force, debug, jobs,
                    lambda i, res: done(todo[i][0], res),
                    lambda: sig.signum is not None)
        finally:
            if bar is not None:
                bar.close()
    summary.results = [results[i] for i in sorted(results)]
    summary.seconds = time.perf_counter() - t0
    if not complete:
        raise ConversionInterrupted(sig.signum, summary)
    return summary

"""Fakes of the solver for the campaign tests: runners with planted stalls, crashes and outliers"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
import math
import os
import pathlib
import time

from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver.campaign.runner import run_campaign
from dclab_hyperlut.solver.campaign.sampling import (sample_emoduli,
                                                     sample_radii)
from dclab_hyperlut.solver.campaign.store import run_key, stored_keys
from dclab_hyperlut.solver.core.continuation import SOFTEST_REASON
from dclab_hyperlut.solver.core.run_result import RunResult

NEWTONIAN = Fluid("newtonian", viscosity=6.0)
SCENE = Scene(fluid=NEWTONIAN, resolution="coarse")
TESTS = pathlib.Path(__file__).resolve().parent


def deform_of(emod, radius):
    """Analytical stand-in for D(E, r): D ~ E^-1.7 r^3, flattening"""
    return 0.05 * (radius / 7.0)**3 / (emod**1.7 + 0.4 * emod**0.5)


def fake_result(scene: Scene, emod: float, factor: float = 1.0
                ) -> RunResult:
    d = deform_of(emod, scene.radius) * factor
    r = scene.radius
    return RunResult(
        scene=scene.with_(emodulus=emod).as_dict(), converged=True,
        residual=1e-10, iterations=3, ndof=1000, seconds=0.01,
        emodulus_reached=emod, area_um=math.pi * r**2 * (1 + d),
        deform=d, volume=4 / 3 * math.pi * r**3, inert_ratio=1 + 2 * d,
        strain_along=d, strain_across=-d / 2, cell_speed=0.15,
        contour=[[r, 0.0], [0.0, r], [-r, 0.0], [0.0, -r]],
        versions={"dclab-hyperlut": "fake", "ngsolve": "none",
                  "omp": os.environ.get("OMP_NUM_THREADS"),
                  "openblas": os.environ.get("OPENBLAS_NUM_THREADS")})


@dataclass
class FakeRunner:
    """Stands in for ``continuation(scene, emoduli)``

    Parameters
    ----------
    stall_below
        Radius -> modulus [kPa]: the continuation stalls below it
    outliers
        (radius, modulus) pairs, rounded to 6 digits, whose D is off
    crash_after
        Radius -> number of results after which the runner raises
    delay
        Seconds per result
    wait_for_store
        Before each further result, wait until the store holds the
        previous one (proves results are stored during a radius)
    pid_file
        Write the process id here
    softest
        At a stall, yield the softest state first (at the stall's
        modulus), as :func:`run.continuation` does
    """
    stall_below: dict = field(default_factory=dict)
    softest: bool = False
    outliers: tuple = ()
    crash_after: dict = field(default_factory=dict)
    delay: float = 0.0
    wait_for_store: str | None = None
    pid_file: str | None = None
    calls: list = field(default_factory=list)
    options: list = field(default_factory=list)
    seen_in_store: list = field(default_factory=list)

    def __call__(self, scene, emoduli, **options):
        self.calls.append((scene.radius, tuple(emoduli)))
        self.options.append(options)
        if self.pid_file:
            pathlib.Path(self.pid_file).write_text(str(os.getpid()))
        bad = {tuple(p) for p in self.outliers}
        stall = self.stall_below.get(round(scene.radius, 6), 0.0)
        crash = self.crash_after.get(round(scene.radius, 6))
        previous_ok = True
        for i, emod in enumerate(sorted(emoduli, reverse=True)):
            if crash is not None and i == crash:
                raise RuntimeError("the solver crashed (planted)")
            if i and self.wait_for_store:
                self.seen_in_store.append(self._wait(scene, previous))
            time.sleep(self.delay)
            if emod < stall and self.softest and previous_ok:
                edge = fake_result(scene, stall)
                edge.reason = SOFTEST_REASON
                yield edge
            previous_ok = emod >= stall
            if emod < stall:
                res = RunResult(scene=scene.with_(emodulus=emod).as_dict(),
                                converged=False, residual=1.0,
                                emodulus_reached=stall,
                                reason=f"continuation stalled at E = "
                                       f"{stall} kPa (planted)")
            else:
                off = (round(scene.radius, 6), round(emod, 6)) in bad
                res = fake_result(scene, emod, 1.3 if off else 1.0)
            previous = emod
            yield res

    def _wait(self, scene, emod, timeout=20.0):
        key = run_key(scene.with_(emodulus=emod))
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            try:
                if key in stored_keys(self.wait_for_store):
                    return True
            except (KeyError, OSError):
                # the parent is creating or appending to the store (HDF5
                # has no concurrent reading without SWMR): not yet there
                pass
            time.sleep(0.02)
        return False

    def requested(self) -> int:
        return sum(len(e) for _, e in self.calls)


def rounded(values) -> set[float]:
    return {round(float(v), 9) for v in values}


def run_fake(store, runner, radii, emoduli, scene=SCENE, **kw):
    with ThreadPoolExecutor(2) as pool:
        return run_campaign(store, scene, radii, emoduli, executor=pool,
                            runner=runner, progress=False, poll=0.02, **kw)


RADII = sample_radii(4)
EMODULI = sample_emoduli(6)

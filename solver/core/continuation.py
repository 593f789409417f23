"""One simulation: continuation from a rigid cell to the scene's modulus

``simulate(scene)`` builds the steady problem, solves it for a nearly
rigid cell with a Newtonian fluid (linear), switches on the scene's
fluid, and lowers the Young's modulus step by step to the scene's value
(geometric steps with a secant predictor in 1/E, halved on failure,
remeshing when the fluid mesh degrades or a step fails on a mesh that is
not fresh).
A run that does not converge says so (``converged=False`` with the
reason and the residual) and carries no observables.
"""
from __future__ import annotations

import logging
import math
import time
from typing import Iterator

import numpy as np

from .geometry import geometry_for, measure
from .newton import NewtonReport, checked_chord_contraction, chord_steps
from .run_result import RunResult, solver_versions
from .scene import Scene
from .surface_stretch import smallest_surface_stretch

logger = logging.getLogger(__name__)

#: Young's modulus of the nearly rigid start [kPa]
RIGID_EMODULUS = 1000.0

#: Largest ratio between consecutive moduli of the continuation
MAX_STEP_RATIO = 2.0

#: Smallest continuation step: ratio of consecutive moduli minus one
MIN_STEP = 0.002

#: A continuation that stalls between two requested moduli also yields
#: its last converged state, at its own modulus, when that lies this
#: much (relative) below the last modulus reached: a steady state like
#: any other, and the softest one of the radius (the soft edge of a
#: table, where D grows fastest)
SOFTEST_MIN_GAIN = 0.005
#: The `reason` of such a result (converged)
SOFTEST_REASON = "softest state before the continuation stalled"

#: Newton steps per continuation step before the step is halved
NEWTON_MAXIT = 15

#: Newton steps of a continuation step after which a residual still above
#: 1e-3 of the initial one fails the step (it is retried shorter)
NEWTON_PATIENCE = 6

#: A continuation step whose Newton iteration failed is tried once more
#: from the last state, without the predictor, by pseudo-transient
#: continuation with this initial shift (``SteadyFSI.newton``; 0: not)
PSEUDO_TIME = 1.0

#: Iterations of that retry, and after how many it gives up while the
#: residual is still above 1e-3 of the initial one (a stall would
#: otherwise cost the full retry at every halving of the step)
PSEUDO_TIME_MAXIT = 30
PSEUDO_TIME_PATIENCE = 12

#: ... and only for steps of at most this relative change of E: a long
#: step is halved instead (the retry can settle a long step onto a
#: strongly sheared state from which no remeshing recovers: the seed
#: cell, coarse, 1.95 -> 1.1 kPa in one step, then a stall at 1.08)
PSEUDO_TIME_MAX_STEP = 0.1

#: Remesh in the current configuration when the smallest Jacobian of
#: the fluid mesh motion drops below this (see :mod:`dclab_hyperlut.solver.cylinder.remesh_whole`)
REMESH_JACOBIAN = 0.6

#: Remesh after a failed continuation step when the smallest Jacobian of
#: the fluid mesh motion is below this, or when the failed step would
#: stall the continuation (a step that falls below its smallest) on a
#: mesh not made at the current modulus: a fresh mesh passes where the
#: old one stalls (r = 8.05 um, medium: the stall at 1.182
#: kPa with a mesh Jacobian of 0.87, passed in one step of 2 % after a
#: fluid or a whole remeshing, D the same to 4e-5 from both)
REMESH_ON_FAILURE = 0.85

#: The secant predictor is dropped when it lowers the smallest Jacobian
#: of the fluid mesh motion below this fraction of the current one
PREDICTOR_JACOBIAN = 0.5

#: When the remeshing of a state fails, the state before it on the same
#: mesh (one continuation step stiffer, less deformed) is remeshed
#: instead and the continuation goes on from there with half the step
#: (r = 9.61 um, coarse, with 23.75 kPa on its path: a step
#: 2.10 -> 1.248 kPa converged on a distorted state (cell elements of
#: quality 1.63) whose whole and fluid remeshings both failed, and the
#: continuation stalled at 1.244 kPa; without 23.75 kPa the path remeshed
#: at 1.295 kPa and reached 0.951)
ROLL_BACK = True

#: Largest number of remeshings in one run
MAX_REMESH = 40

#: A state whose fluid mesh motion has a smaller Jacobian is not trusted
#: (degenerate or inverted elements): a continuation step that converges
#: to one is retried shorter, and a final one is not a result
MIN_VALID_JACOBIAN = 0.25


def simulate(scene: Scene, num_threads: int = 1,
             chord_contraction: float | None = None) -> RunResult:
    """Steady shape and speed of the cell of `scene`

    Parameters
    ----------
    scene
        The scene, geometry "cylinder" or "square" (3D, without
        remeshing yet: it stops where the fluid mesh tangles)
    num_threads
        NGSolve threads (keep 1 when running one process per core)
    chord_contraction
        Newton's chord steps (None: :data:`.newton.CHORD_CONTRACTION`;
        see :func:`continuation`)

    Returns
    -------
    result
        Observables as RT-DC computes them, the cell speed and the
        run's record (converged, residual, iterations, degrees of
        freedom, wall time, versions)
    """
    *_, last = continuation(scene, [scene.emodulus], num_threads,
                            chord_contraction=chord_contraction)
    return last


def checked_min_step(min_step: float | None) -> float:
    """The continuation's smallest step (None: :data:`MIN_STEP`)

    Raises
    ------
    ValueError
        Unless 0 < `min_step` < MAX_STEP_RATIO - 1
    """
    min_step = MIN_STEP if min_step is None else float(min_step)
    if not 0 < min_step < MAX_STEP_RATIO - 1:
        raise ValueError(f"min_step must lie in (0, {MAX_STEP_RATIO - 1:g}),"
                         f" got {min_step}")
    return min_step


def continuation(scene: Scene, emoduli, num_threads: int = 1,
                 min_step: float | None = None,
                 chord_contraction: float | None = None
                 ) -> Iterator[RunResult]:
    """Steady states of the cell of `scene` at several Young's moduli

    One continuation from the nearly rigid cell down through `emoduli`
    (the scene's own modulus is ignored); each result is yielded as soon
    as its modulus is reached, so that a campaign stores it at once.

    Parameters
    ----------
    scene
        The scene; its modulus is replaced by each of `emoduli`
    emoduli
        Young's moduli [kPa], any order (solved from stiff to soft)
    num_threads
        NGSolve threads (keep 1 when running one process per core)
    min_step
        The continuation stalls when its step, halved after each
        failure, falls below this relative change of E (default
        :data:`MIN_STEP`): the reach at a soft edge traded for time, a
        larger value ends the search sooner (every failed step of a
        medium-preset cell costs about 100 s)
    chord_contraction
        Newton's chord steps (:data:`.newton.CHORD_CONTRACTION`, the
        default when None; 0: none): set only while the continuation
        computes, and recorded in each result's ``solver_options``

    Yields
    ------
    result
        One :class:`RunResult` per modulus, from the stiffest; when the
        continuation stalls, the remaining moduli are yielded as not
        converged with the reason. ``seconds`` is the time since the
        previous result.
    """
    contraction = checked_chord_contraction(chord_contraction)
    steps = _continuation(scene, emoduli, num_threads, min_step,
                          contraction)
    while True:
        # the setting holds while this continuation computes, not while
        # it waits at a yield (other code of the process may run then)
        with chord_steps(contraction):
            result = next(steps, None)
        if result is None:
            return
        yield result


def _continuation(scene: Scene, emoduli, num_threads: int,
                  min_step: float | None, contraction: float
                  ) -> Iterator[RunResult]:
    """:func:`continuation`, with the chord steps set by the caller"""
    import ngsolve as ng
    targets = sorted({float(e) for e in emoduli}, reverse=True)
    if not targets or min(targets) <= 0:
        raise ValueError(f"Young's moduli must be positive, got {emoduli}")
    min_step = checked_min_step(min_step)
    ng.SetNumThreads(num_threads)
    return _Path(scene, targets, min_step, contraction).run()


class _Path:
    """One continuation path: its model (replaced at each remeshing), its
    recent states and step, and the results it yields"""

    def __init__(self, scene: Scene, targets: list[float], min_step: float,
                 contraction: float):
        self.scene = scene
        self.geometry = geometry_for(scene)
        self.targets = targets
        self.min_step = min_step
        self.options = {"min_step": min_step,
                        "chord_contraction": contraction,
                        **self.geometry.options(scene)}
        self.versions = solver_versions()
        self.t0 = self.started = time.perf_counter()
        self.remeshings = 0
        self.remesh_failures = 0
        self.steps = 0
        self.model = self.geometry.model(scene.with_(emodulus=targets[0]))
        #: (1/E, state) of the last two converged states on this mesh
        self.history: list[tuple[float, np.ndarray]] = []
        self.e_now = float("nan")
        self.log_step = math.log(MAX_STEP_RATIO)
        self.remeshed_at: float | None = None  # E of the last remeshing
        self.meshed_at = float("nan")  # E at which this mesh was made

    # --- results ----------------------------------------------------
    def _lap(self) -> float:
        """Seconds since the previous result"""
        now = time.perf_counter()
        seconds, self.t0 = now - self.t0, now
        return seconds

    def blank(self, emod: float) -> RunResult:
        res = RunResult(scene=self.scene.with_(emodulus=emod).as_dict(),
                        converged=False, versions=self.versions,
                        solver_options=self.options,
                        remeshings=self.remeshings,
                        remesh_failures=self.remesh_failures,
                        continuation_steps=self.steps)
        res.ndof = self.model.X.ndof
        return res

    def failed(self, emod: float, reason: str, rep, e_now: float
               ) -> Iterator[RunResult]:
        """Not-converged results for every target from `emod` on"""
        for e in [t for t in self.targets if t <= emod]:
            res = self.blank(e)
            res.reason = reason
            res.residual = rep.residual
            res.emodulus_reached = e_now
            res.seconds = self._lap()
            yield res

    def state(self, emod: float, rep) -> RunResult:
        """The current state's record as the result at `emod` (its
        solve `rep`), observables not filled in yet"""
        result = self.blank(emod)
        result.min_mesh_jacobian = self.model.min_jacobian()
        result.residual = rep.residual
        result.iterations = rep.iterations
        result.emodulus_reached = self.e_now
        return result

    def observe(self, result: RunResult) -> str | None:
        """Fill `result` with the observables of the current state; the
        reason when they cannot be computed (`result` is then not to be
        used: the continuation yields blank results in its place)"""
        try:
            model = self.model
            result.converged = True
            result.cell_speed = model.speed() * 1e-3  # mm/s -> m/s
            obs = measure(model)
            for key, value in obs.as_dict().items():
                setattr(result, key, value)
            result.contour = obs.contour.tolist()
            result.volume_rotational = self.geometry.rotational_volume(
                model, obs)
            result.min_surface_stretch = smallest_surface_stretch(model)
            stress = self.geometry.surface_stresses(model)
            if stress is not None:
                result.peak_surface_pressure = stress.peak_pressure
                result.peak_surface_shear = stress.peak_shear
        except Exception as exc:  # a point search, a singular projection
            return f"observables failed: {type(exc).__name__}: {exc}"
        return None

    # --- solves -----------------------------------------------------
    def solve(self, maxit=NEWTON_MAXIT, patience=None, pseudo_time=0.0):
        try:
            return self.model.newton(maxit=maxit, patience=patience,
                                     pseudo_time=pseudo_time)
        except Exception as exc:  # singular factorisation, NaN
            return NewtonReport(False, 0, float("nan"),
                                f"linear solve failed: {exc}")

    @staticmethod
    def valid(rep, on) -> NewtonReport:
        """`rep`, or a failure when it converged on a degenerate fluid
        mesh of the model `on` (:data:`MIN_VALID_JACOBIAN`)"""
        if not rep.converged:
            return rep
        jac = on.min_jacobian()
        if jac < MIN_VALID_JACOBIAN:
            return NewtonReport(False, rep.iterations, rep.residual,
                                f"converged on a degenerate fluid mesh "
                                f"(smallest Jacobian {jac:.2f})")
        return rep

    # --- remeshing --------------------------------------------------
    def try_remesh(self):
        """A fresh mesh of the current state and its final Newton
        report, or (None, None) when every remeshing fails"""
        for way in self.geometry.remeshings(self.model):
            try:
                new = way(self.model)
                start = new.gf.vec.FV().NumPy().copy()
                # re-solved onto a folding fresh mesh: no state to go on
                # from
                rep = self.valid(new.newton(maxit=20), new)
                if not rep.converged and PSEUDO_TIME:
                    new.gf.vec.FV().NumPy()[:] = start
                    rep = self.valid(new.newton(
                        maxit=PSEUDO_TIME_MAXIT,
                        patience=PSEUDO_TIME_PATIENCE,
                        pseudo_time=PSEUDO_TIME), new)
            except Exception as exc:
                logger.debug("%s failed: %s", way.__name__, exc)
                continue
            if rep.converged:
                logger.debug("%s", way.__name__)
                return new, rep
            logger.debug("after %s: %s", way.__name__, rep.reason)
        return None, None

    def remesh_now(self):
        """Continue on a fresh mesh; its final Newton report, or None
        when remeshing failed (the old mesh is kept)"""
        self.remeshed_at = self.e_now
        new, final = self.try_remesh()
        if new is None:
            self.remesh_failures += 1
            logger.debug("remeshing at E %.5g failed", self.e_now)
            return None
        self.model = new
        self.remeshings += 1
        self.meshed_at = self.e_now
        self.history = [(1 / self.e_now, new.gf.vec.FV().NumPy().copy())]
        logger.info("remeshed at E = %.4g kPa (remeshing %d): smallest "
                    "mesh Jacobian %.3f", self.e_now, self.remeshings,
                    new.min_jacobian())
        return final

    def remesh_before(self) -> bool:
        """After a failed remeshing: remesh the previous state of this
        mesh instead (see :data:`ROLL_BACK`); True when the continuation
        goes on from there, False when nothing changed"""
        if (not ROLL_BACK or len(self.history) < 2
                or self.remeshings >= MAX_REMESH):
            return False
        e_prev = 1 / self.history[-2][0]
        if math.isclose(e_prev, self.meshed_at, rel_tol=1e-9):
            # that state's mesh is fresh already
            return False
        model = self.model
        e_bad, bad, failed_at = self.e_now, self.history[-1][1], \
            self.remeshed_at
        model.gf.vec.FV().NumPy()[:] = self.history[-2][1]
        self.e_now = e_prev
        model.set_emodulus(self.e_now)
        if self.remesh_now() is not None:
            self.log_step = math.log(e_prev / e_bad) / 2
            logger.debug("rolled back from E %.5g to %.5g", e_bad, e_prev)
            return True
        model.gf.vec.FV().NumPy()[:] = bad
        self.e_now, self.remeshed_at = e_bad, failed_at
        model.set_emodulus(self.e_now)
        return False

    # --- the path ---------------------------------------------------
    def run(self) -> Iterator[RunResult]:
        targets = self.targets
        # 1. nearly rigid cell, Newtonian (Stokes: linear), then the fluid
        e_start = max(RIGID_EMODULUS, targets[0])
        try:
            rep = self.model.stiff_start(e_start)
        except Exception as exc:  # singular factorisation, NaN
            rep = NewtonReport(False, 0, float("nan"),
                               f"linear solve failed: {exc}")
        if not rep.converged:
            yield from self.failed(targets[0], f"rigid start: {rep.reason}",
                                   rep, float("nan"))
            return
        logger.info("rigid start at E = %.4g kPa: %d unknowns, %.0f s",
                    e_start, self.model.X.ndof,
                    time.perf_counter() - self.started)
        # 2. continuation in E (secant predictor in 1/E), results on the
        # way
        self.history = [(1 / e_start, self.model.gf.vec.FV().NumPy().copy())]
        self.e_now = self.meshed_at = e_start
        self.last_ok, self.last_target = rep, e_start
        for target in targets:
            stalled = yield from self.descend(target)
            if stalled:
                return
            rep = self.last_ok
            # a state on a degenerate fluid mesh is re-solved on a fresh
            # one
            if (self.model.min_jacobian() < REMESH_JACOBIAN
                    and self.remeshings < MAX_REMESH):
                rep = self.remesh_now() or rep
            result = self.state(target, rep)
            if result.min_mesh_jacobian < MIN_VALID_JACOBIAN:
                reason = (f"the fluid mesh degenerated (smallest Jacobian "
                          f"{result.min_mesh_jacobian:.2f}) and remeshing "
                          "failed")
                yield from self.failed(target, reason, rep, self.e_now)
                return
            error = self.observe(result)
            if error is not None:
                yield from self.failed(target, error, rep, self.e_now)
                return
            result.seconds = self._lap()
            self.last_target = target
            yield result

    def descend(self, target: float):
        """Steps from the current modulus down to `target`; True (after
        yielding the stall's results) when the continuation stalled"""
        while self.e_now > target * (1 + 1e-12):
            rep, e_next = self.step(target)
            if rep.converged and np.all(np.isfinite(
                    self.model.gf.vec.FV().NumPy())):
                self.accept(rep, e_next)
                continue
            model = self.model
            model.gf.vec.FV().NumPy()[:] = self.history[-1][1]
            model.set_emodulus(self.e_now)
            self.log_step = min(self.log_step,
                                math.log(self.e_now / e_next)) / 2
            stalling = self.log_step < math.log(1 + self.min_step)
            # a failed step on a distorted fluid mesh, or one that would
            # end the continuation on a mesh that is not fresh: remesh,
            # same step
            if (self.remeshed_at != self.e_now
                    and (stalling
                         or model.min_jacobian() < REMESH_ON_FAILURE)
                    and self.remeshings < MAX_REMESH
                    and self.remesh_now() is not None):
                self.log_step *= 2
                continue
            if stalling:
                yield from self.stall(target, rep)
                return True
        return False

    def step(self, target: float):
        """One continuation step towards `target`: its Newton report and
        modulus"""
        model, vec = self.model, self.model.gf.vec
        e_next = max(target, self.e_now * math.exp(-self.log_step))
        if len(self.history) >= 2:
            j_now = model.min_jacobian()
            (s1, x1), (s2, x2) = self.history[-2:]
            s = 1 / e_next
            vec.FV().NumPy()[:] = x2 + (x2 - x1) * (s - s2) / (s2 - s1)
            if model.min_jacobian() < PREDICTOR_JACOBIAN * j_now:
                # the extrapolated mesh motion folds: no predictor
                vec.FV().NumPy()[:] = x2
        model.set_emodulus(e_next)
        rep = self.solve(patience=NEWTON_PATIENCE)
        if (not rep.converged and PSEUDO_TIME
                and self.e_now / e_next - 1 <= PSEUDO_TIME_MAX_STEP):
            logger.debug("E %.5g -> %.5g: %s; pseudo-transient retry",
                         self.e_now, e_next, rep.reason)
            vec.FV().NumPy()[:] = self.history[-1][1]
            rep = self.solve(maxit=PSEUDO_TIME_MAXIT,
                             patience=PSEUDO_TIME_PATIENCE,
                             pseudo_time=PSEUDO_TIME)
        self.steps += 1
        # a step too long for the fluid mesh (the retry above can settle
        # there): not a state to continue or remesh from
        rep = self.valid(rep, model)
        if logger.isEnabledFor(logging.DEBUG):
            logger.debug("E %.5g -> %.5g: %s in %d Newton steps (%s), "
                         "mesh quality %s", self.e_now, e_next,
                         "converged" if rep.converged else "failed",
                         rep.iterations, rep.reason, model.mesh_quality())
        return rep, e_next

    def accept(self, rep, e_next: float) -> None:
        """Go on from the converged state at `e_next`"""
        logger.info("step %d: E = %.4g kPa (target %.4g), %d Newton steps, "
                    "%d remeshings, %.0f s", self.steps, e_next,
                    self.targets[-1], rep.iterations, self.remeshings,
                    time.perf_counter() - self.started)
        self.e_now = e_next
        self.last_ok = rep
        self.history = self.history[-1:] + [
            (1 / e_next, self.model.gf.vec.FV().NumPy().copy())]
        self.log_step = min(self.log_step * 1.5, math.log(MAX_STEP_RATIO))
        if (self.e_now > self.targets[-1] * (1 + 1e-12)
                and self.model.min_jacobian() < REMESH_JACOBIAN
                and self.remeshings < MAX_REMESH):
            # on failure the state before is remeshed, or the old mesh
            # kept: the continuation goes on with it (and stops where it
            # tangles)
            if self.remesh_now() is None:
                self.remesh_before()

    def stall(self, target: float, rep) -> Iterator[RunResult]:
        """The results of a continuation that stalled before `target`"""
        model = self.model
        reason = (f"continuation stalled at E = {self.e_now:.4g} kPa "
                  f"(target {target:.4g}, smallest step "
                  f"{self.min_step:.3g}): {rep.reason}; smallest "
                  f"mesh Jacobian {model.min_jacobian():.2f}")
        if (self.e_now < self.last_target * (1 - SOFTEST_MIN_GAIN)
                and model.min_jacobian() >= MIN_VALID_JACOBIAN):
            # the last converged state is a steady state too, at its own
            # modulus: beyond the last target reached
            edge = self.state(self.e_now, self.last_ok)
            edge.reason = SOFTEST_REASON
            if self.observe(edge) is None:
                edge.seconds = self._lap()
                yield edge
        yield from self.failed(target, reason, rep, self.e_now)

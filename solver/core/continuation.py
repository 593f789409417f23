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

from dataclasses import asdict, dataclass, field
import logging
import math
import time
from typing import Iterator

import numpy as np

from .observables import CONTOUR_POINTS, shape_observables
from .scene import Scene
from ..cylinder.surface_stress import surface_stresses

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
#: table, where D grows fastest; session 8)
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
#: the fluid mesh motion drops below this (see :mod:`.remesh`)
REMESH_JACOBIAN = 0.6

#: Remesh after a failed continuation step when the smallest Jacobian of
#: the fluid mesh motion is below this, or when the failed step would
#: stall the continuation (a step that falls below its smallest) on a
#: mesh not made at the current modulus: a fresh mesh passes where the
#: old one stalls (session 11, r = 8.05 um, medium: the stall at 1.182
#: kPa with a mesh Jacobian of 0.87, passed in one step of 2 % after a
#: fluid or a whole remeshing, D the same to 4e-5 from both)
REMESH_ON_FAILURE = 0.85

#: The secant predictor is dropped when it lowers the smallest Jacobian
#: of the fluid mesh motion below this fraction of the current one
PREDICTOR_JACOBIAN = 0.5

#: A remeshing keeps the cell's elements (:mod:`.fluid_remesh`, exact)
#: unless the interface turns by more than this multiple of the mesh's
#: largest turn per edge (``MeshSpec.max_turn``) along one of its edges;
#: then the cell is remeshed too, with shorter edges there
#: (:mod:`.remesh`)
FULL_REMESH_TURN = 1.5

#: When the remeshing of a state fails, the state before it on the same
#: mesh (one continuation step stiffer, less deformed) is remeshed
#: instead and the continuation goes on from there with half the step
#: (session 13: r = 9.61 um, coarse, with 23.75 kPa on its path: a step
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


@dataclass
class RunResult:
    """Outcome of :func:`simulate`; observables are None unless converged
    """
    scene: dict
    converged: bool
    reason: str = ""
    residual: float = float("nan")
    iterations: int = 0
    ndof: int = 0
    seconds: float = 0.0
    emodulus_reached: float = float("nan")
    continuation_steps: int = 0
    remeshings: int = 0
    remesh_failures: int = 0
    min_mesh_jacobian: float = float("nan")
    cell_speed: float | None = None  # [m/s], lab frame
    area_um: float | None = None
    deform: float | None = None
    volume: float | None = None
    #: volume from revolving the projected contour, as RT-DC computes it
    #: (equal to the volume in the cylinder) [µm³]
    volume_rotational: float | None = None
    inert_ratio: float | None = None
    strain_along: float | None = None
    strain_across: float | None = None
    #: peak fluid surface pressure minus its surface mean, and peak
    #: magnitude of the fluid shear stress on the surface [Pa]
    peak_surface_pressure: float | None = None
    peak_surface_shear: float | None = None
    contour: list | None = field(default=None, repr=False)
    versions: dict = field(default_factory=dict)
    #: the continuation's settings: ``min_step``, ``chord_contraction``
    solver_options: dict = field(default_factory=dict)

    def as_dict(self, contour: bool = False) -> dict:
        out = asdict(self)
        if not contour:
            out.pop("contour")
        return out


def _versions() -> dict:
    import ngsolve
    from ..._version import __version__
    return {"dclab-hyperlut": __version__, "ngsolve": ngsolve.__version__}


def model_for(scene: Scene):
    """The steady model of `scene`'s geometry on its preset's mesh: an
    :class:`.axisym.AxisymmetricFSI` for "cylinder", a
    :class:`.square.SquareFSI` (eighth domain) for "square"
    """
    if scene.geometry == "cylinder":
        from ..cylinder.model import AxisymmetricFSI
        return AxisymmetricFSI(scene)
    from ..square.model import SquareFSI
    return SquareFSI(scene)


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
        Newton's chord steps (None: :data:`.steady.CHORD_CONTRACTION`;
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
        Newton's chord steps (:data:`.steady.CHORD_CONTRACTION`, the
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
    from .newton import checked_chord_contraction, chord_steps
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
    from .newton import NewtonReport
    from ..cylinder.remesh_fluid import edge_turns, remesh_fluid
    from ..cylinder.remesh_whole import remesh
    targets = sorted({float(e) for e in emoduli}, reverse=True)
    if not targets or min(targets) <= 0:
        raise ValueError(f"Young's moduli must be positive, got {emoduli}")
    min_step = checked_min_step(min_step)
    options = {"min_step": min_step, "chord_contraction": contraction}
    if scene.geometry == "square":
        from ..square.remesh.remesh_fluid import CENTRE_MIDPOINTS
        from ..square.model import WALL_SLIP
        options["wall_slip"] = WALL_SLIP
        options["centre_midpoints"] = CENTRE_MIDPOINTS
    ng.SetNumThreads(num_threads)
    t0 = time.perf_counter()
    versions = _versions()
    stats = {"remeshings": 0, "remesh_failures": 0, "steps": 0}

    def blank(emod: float) -> RunResult:
        res = RunResult(scene=scene.with_(emodulus=emod).as_dict(),
                        converged=False, versions=versions,
                        solver_options=options,
                        remeshings=stats["remeshings"],
                        remesh_failures=stats["remesh_failures"],
                        continuation_steps=stats["steps"])
        res.ndof = model.X.ndof
        return res

    def failed(emod: float, reason: str, rep, e_now: float):
        nonlocal t0
        for e in [t for t in targets if t <= emod]:
            res = blank(e)
            res.reason = reason
            res.residual = rep.residual
            res.emodulus_reached = e_now
            res.seconds = time.perf_counter() - t0
            t0 = time.perf_counter()
            yield res

    model = model_for(scene.with_(emodulus=targets[0]))

    def solve(maxit=NEWTON_MAXIT, patience=None, pseudo_time=0.0):
        try:
            return model.newton(maxit=maxit, patience=patience,
                                pseudo_time=pseudo_time)
        except Exception as exc:  # singular factorisation, NaN
            return NewtonReport(False, 0, float("nan"),
                                f"linear solve failed: {exc}")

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

    def try_remesh():
        """A fresh mesh of the current state, or None when that fails"""
        if scene.geometry == "square":
            # the fluid alone, eighth domain only (the quarter raises)
            from ..square.remesh.remesh_fluid import remesh_fluid as remesh_fluid_3d
            ways, turn = [remesh_fluid_3d], float("nan")
        else:
            turn = float(np.max(edge_turns(model))) / model.spec.max_turn
            ways = ([remesh_fluid, remesh] if turn <= FULL_REMESH_TURN
                    else [remesh, remesh_fluid])
        for way in ways:
            try:
                new = way(model)
                start = new.gf.vec.FV().NumPy().copy()
                # re-solved onto a folding fresh mesh: no state to go on
                # from (the coarse seed cell at 1.5 kPa: 0.03)
                rep = valid(new.newton(maxit=20), new)
                if not rep.converged and PSEUDO_TIME:
                    new.gf.vec.FV().NumPy()[:] = start
                    rep = valid(new.newton(maxit=PSEUDO_TIME_MAXIT,
                                           patience=PSEUDO_TIME_PATIENCE,
                                           pseudo_time=PSEUDO_TIME), new)
            except Exception as exc:
                logger.debug("%s failed: %s", way.__name__, exc)
                continue
            if rep.converged:
                logger.debug("%s (largest turn per edge %.2f of the "
                             "limit)", way.__name__, turn)
                return new, rep
            logger.debug("after %s: %s", way.__name__, rep.reason)
        return None, None

    def state(emod: float, rep) -> RunResult:
        """The current state's record as the result at `emod` (its
        solve `rep`), observables not filled in yet"""
        result = blank(emod)
        result.min_mesh_jacobian = model.min_jacobian()
        result.residual = rep.residual
        result.iterations = rep.iterations
        result.emodulus_reached = e_now
        return result

    def observe(result: RunResult) -> str | None:
        """Fill `result` with the observables of the current state; the
        reason when they cannot be computed (`result` is then not to be
        used: the continuation yields blank results in its place)"""
        try:
            _observe(result)
        except Exception as exc:  # a point search, a singular projection
            return f"observables failed: {type(exc).__name__}: {exc}"
        return None

    def _observe(result: RunResult) -> None:
        result.converged = True
        result.cell_speed = model.speed() * 1e-3  # um/ms = mm/s -> m/s
        obs = measure(model)
        for key, value in obs.as_dict().items():
            setattr(result, key, value)
        result.contour = obs.contour.tolist()
        if scene.geometry == "cylinder":
            result.volume_rotational = result.volume
            stress = surface_stresses(model)
            result.peak_surface_pressure = stress.peak_pressure
            result.peak_surface_shear = stress.peak_shear
        else:
            from ..square.surface_stress import (
                surface_stresses as square_stresses)
            result.volume_rotational = model.last_shape.volume_rotational
            if model.reference_map is None:
                stress = square_stresses(model)
                result.peak_surface_pressure = stress.peak_pressure
                result.peak_surface_shear = stress.peak_shear
            # after a remeshing the sphere's points are no longer the
            # interface of the mesh: the stresses are not measured (None)

    # 1. nearly rigid cell, Newtonian (Stokes: linear), then the fluid
    e_start = max(RIGID_EMODULUS, targets[0])
    try:
        rep = model.stiff_start(e_start)
    except Exception as exc:  # singular factorisation, NaN
        rep = NewtonReport(False, 0, float("nan"),
                           f"linear solve failed: {exc}")
    if not rep.converged:
        yield from failed(targets[0], f"rigid start: {rep.reason}", rep,
                          float("nan"))
        return
    # 2. continuation in E (secant predictor in 1/E), results on the way
    history = [(1 / e_start, model.gf.vec.FV().NumPy().copy())]
    e_now = e_start
    log_step = math.log(MAX_STEP_RATIO)
    remeshed_at = None  # modulus of the last remeshing

    meshed_at = e_start  # modulus at which the current mesh was made

    def remesh_now():
        """Continue on a fresh mesh; its final Newton report, or None
        when remeshing failed (the old mesh is kept)"""
        nonlocal model, history, remeshed_at, meshed_at
        remeshed_at = e_now
        new, final = try_remesh()
        if new is None:
            stats["remesh_failures"] += 1
            logger.debug("remeshing at E %.5g failed", e_now)
            return None
        model = new
        stats["remeshings"] += 1
        meshed_at = e_now
        history = [(1 / e_now, model.gf.vec.FV().NumPy().copy())]
        logger.debug("remeshed at E %.5g: min J %.3f", e_now,
                     model.min_jacobian())
        return final

    def remesh_before():
        """After a failed remeshing: remesh the previous state of this
        mesh instead (see :data:`ROLL_BACK`); True when the continuation
        goes on from there, False when nothing changed"""
        nonlocal e_now, remeshed_at, log_step
        if (not ROLL_BACK or len(history) < 2
                or stats["remeshings"] >= MAX_REMESH):
            return False
        e_prev = 1 / history[-2][0]
        if math.isclose(e_prev, meshed_at, rel_tol=1e-9):
            # that state's mesh is fresh already
            return False
        e_bad, bad, failed_at = e_now, history[-1][1], remeshed_at
        model.gf.vec.FV().NumPy()[:] = history[-2][1]
        e_now = e_prev
        model.set_emodulus(e_now)
        if remesh_now() is not None:
            log_step = math.log(e_prev / e_bad) / 2
            logger.debug("rolled back from E %.5g to %.5g", e_bad, e_prev)
            return True
        model.gf.vec.FV().NumPy()[:] = bad
        e_now, remeshed_at = e_bad, failed_at
        model.set_emodulus(e_now)
        return False

    last_ok, last_target = rep, e_start
    for target in targets:
        while e_now > target * (1 + 1e-12):
            vec = model.gf.vec
            e_next = max(target, e_now * math.exp(-log_step))
            if len(history) >= 2:
                j_now = model.min_jacobian()
                (s1, x1), (s2, x2) = history[-2:]
                s = 1 / e_next
                vec.FV().NumPy()[:] = x2 + (x2 - x1) * (s - s2) / (s2 - s1)
                if model.min_jacobian() < PREDICTOR_JACOBIAN * j_now:
                    # the extrapolated mesh motion folds: no predictor
                    vec.FV().NumPy()[:] = x2
            model.set_emodulus(e_next)
            rep = solve(patience=NEWTON_PATIENCE)
            if (not rep.converged and PSEUDO_TIME
                    and e_now / e_next - 1 <= PSEUDO_TIME_MAX_STEP):
                logger.debug("E %.5g -> %.5g: %s; pseudo-transient retry",
                             e_now, e_next, rep.reason)
                vec.FV().NumPy()[:] = history[-1][1]
                rep = solve(maxit=PSEUDO_TIME_MAXIT,
                            patience=PSEUDO_TIME_PATIENCE,
                            pseudo_time=PSEUDO_TIME)
            stats["steps"] += 1
            # a step too long for the fluid mesh (the retry above can
            # settle there): not a state to continue or remesh from
            rep = valid(rep, model)
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("E %.5g -> %.5g: %s in %d Newton steps (%s), "
                             "mesh quality %s", e_now, e_next,
                             "converged" if rep.converged else "failed",
                             rep.iterations, rep.reason,
                             model.mesh_quality())
            if rep.converged and np.all(np.isfinite(vec.FV().NumPy())):
                e_now = e_next
                last_ok = rep
                history = history[-1:] + [(1 / e_now,
                                           vec.FV().NumPy().copy())]
                log_step = min(log_step * 1.5, math.log(MAX_STEP_RATIO))
                if (e_now > targets[-1] * (1 + 1e-12)
                        and model.min_jacobian() < REMESH_JACOBIAN
                        and stats["remeshings"] < MAX_REMESH):
                    # on failure the state before is remeshed, or the old
                    # mesh kept: the continuation goes on with it (and
                    # stops where it tangles)
                    if remesh_now() is None:
                        remesh_before()
                continue
            vec.FV().NumPy()[:] = history[-1][1]
            model.set_emodulus(e_now)
            log_step = min(log_step, math.log(e_now / e_next)) / 2
            stalling = log_step < math.log(1 + min_step)
            # a failed step on a distorted fluid mesh, or one that would
            # end the continuation on a mesh that is not fresh: remesh,
            # same step
            if (remeshed_at != e_now
                    and (stalling
                         or model.min_jacobian() < REMESH_ON_FAILURE)
                    and stats["remeshings"] < MAX_REMESH
                    and remesh_now() is not None):
                log_step *= 2
                continue
            if stalling:
                reason = (f"continuation stalled at E = {e_now:.4g} kPa "
                          f"(target {target:.4g}, smallest step "
                          f"{min_step:.3g}): {rep.reason}; smallest "
                          f"mesh Jacobian {model.min_jacobian():.2f}")
                if (e_now < last_target * (1 - SOFTEST_MIN_GAIN)
                        and model.min_jacobian() >= MIN_VALID_JACOBIAN):
                    # the last converged state is a steady state too, at
                    # its own modulus: beyond the last target reached
                    edge = state(e_now, last_ok)
                    edge.reason = SOFTEST_REASON
                    if observe(edge) is None:
                        edge.seconds = time.perf_counter() - t0
                        t0 = time.perf_counter()
                        yield edge
                yield from failed(target, reason, rep, e_now)
                return
        # a state on a degenerate fluid mesh is re-solved on a fresh one
        if (model.min_jacobian() < REMESH_JACOBIAN
                and stats["remeshings"] < MAX_REMESH):
            rep = remesh_now() or rep
        result = state(target, rep)
        if result.min_mesh_jacobian < MIN_VALID_JACOBIAN:
            reason = (f"the fluid mesh degenerated (smallest Jacobian "
                      f"{result.min_mesh_jacobian:.2f}) and remeshing "
                      "failed")
            yield from failed(target, reason, rep, e_now)
            return
        error = observe(result)
        if error is not None:
            yield from failed(target, error, rep, e_now)
            return
        result.seconds = time.perf_counter() - t0
        t0 = time.perf_counter()
        last_target = target
        yield result


def measure(model):
    """Shape observables of the current state of a model

    For a :class:`~.square.SquareFSI` the whole shape (with the diagonal
    contour and the rotational volume) is kept as ``model.last_shape``.
    """
    import ngsolve as ng
    from ..cylinder.remesh_whole import deformed_contour
    if model.scene.geometry == "square":
        from ..square.shape import measure as measure_square
        model.last_shape = measure_square(model)
        return model.last_shape.shape
    mesh = model.mesh
    d = model.gf.components[2]
    half = deformed_contour(model, np.linspace(0, 1, CONTOUR_POINTS))
    mesh.SetDeformation(d)
    try:
        cell = mesh.Materials("cell")
        area = 2 * ng.Integrate(ng.CF(1), mesh, definedon=cell, order=8)
        perim = 2 * ng.Integrate(ng.CF(1), mesh, ng.BND, order=8,
                                 definedon=mesh.Boundaries("interface"))
        volume = 2 * np.pi * ng.Integrate(ng.y, mesh, definedon=cell,
                                          order=8)
    finally:
        mesh.UnsetDeformation()
    return shape_observables(half, model.scene.radius, area_exact=area,
                             perimeter_exact=perim, volume=volume)

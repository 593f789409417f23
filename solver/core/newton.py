"""Newton's method's report, its failure, and its chord steps (a Jacobian kept for cheap steps)
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
import logging
import math
from typing import Iterator

logger = logging.getLogger(__name__)



#: Newton's method keeps its last Jacobian for a step (a chord step: a
#: back substitution and a residual, about a tenth of a Newton step at
#: the medium preset, whose Jacobian's assembly takes 0.8-1.2 s of a
#: 1.1-1.5 s step) when that step reduces the residual by at least this
#: factor; otherwise the step is undone and a new Jacobian assembled.
#: 0 (the default): Newton's method throughout. 0.25 halves a
#: continuation's time (benchmarks/newton_chord.py: 0.47 coarse, 0.55
#: medium, D the same to 5e-11), but in a medium campaign 2 of the 4
#: radii finished stalled 16-25 % stiffer in E than without
#: (docs/solver-cost.md): off until the soft edge's reach with
#: it is measured on a whole campaign
CHORD_CONTRACTION = 0.0


def checked_chord_contraction(value: float | None) -> float:
    """The chord steps' contraction factor (None: :data:`CHORD_CONTRACTION`)

    Raises
    ------
    ValueError
        Unless 0 <= `value` < 1 (0: no chord steps)
    """
    value = CHORD_CONTRACTION if value is None else float(value)
    if not 0 <= value < 1:
        raise ValueError("chord_contraction must lie in [0, 1) (0: Newton's "
                         f"method throughout), got {value}")
    return value


@contextlib.contextmanager
def chord_steps(contraction: float | None) -> Iterator[float]:
    """Set :data:`CHORD_CONTRACTION` in the block (None: leave it)

    Yields
    ------
    contraction
        The factor in force in the block
    """
    global CHORD_CONTRACTION
    before = CHORD_CONTRACTION
    CHORD_CONTRACTION = checked_chord_contraction(contraction)
    try:
        yield CHORD_CONTRACTION
    finally:
        CHORD_CONTRACTION = before


class SolverError(RuntimeError):
    """The steady state was not found (see the message for why)"""


@dataclass
class NewtonReport:
    converged: bool
    iterations: int
    residual: float
    reason: str = ""
    #: steps with an earlier Jacobian (see :data:`CHORD_CONTRACTION`)
    chord_steps: int = 0


def newton(model, tol: float = 1e-9, maxit: int = 25,
           rtol: float = 1e-11, freedofs=None,
           shift=None, patience: int | None = None,
           pseudo_time: float = 0.0) -> NewtonReport:
    """Newton's method on the problem of `model` (a
    :class:`.steady_fsi.SteadyFSI`) from its current state; converged
    when the update is below `tol` relative to the solution, or the
    residual (free degrees of freedom) dropped below `rtol` times its
    initial value or below the model's ``residual_floor`` times its
    ``residual_scale``; it gives up after its ``stagnation_limit`` steps
    in a row damped to 1/64

    Parameters
    ----------
    shift
        A vector subtracted from the residual (homotopy)
    patience
        Give up when the residual is still above 1e-3 of its initial
        value after that many steps (a step from within the basin of
        the solution converges quadratically)
    pseudo_time
        Initial shift tau of pseudo-transient continuation (Kelley
        and Keyes 1998): the Jacobian gets ``tau mu / r^2`` times the
        cell's mass matrix (:meth:`pseudo_time_term`), and tau falls
        with the residual (switched evolution relaxation: tau times
        the ratio of the new residual to the old), so that the
        iteration turns into Newton's method near the solution; 0:
        Newton's method throughout
    """
    ng = model.ng
    vec = model.gf.vec
    res = vec.CreateVector()
    du = vec.CreateVector()
    free = model.free_dofs() if freedofs is None else freedofs
    proj = ng.Projector(free, True)
    r0 = None

    def residual() -> float:
        model.a.Apply(vec, res)
        if shift is not None:
            res.data -= shift
        res.data = proj * res  # Dirichlet rows are not equations
        return ng.Norm(res)

    floor = model.residual_floor * (model.residual_scale or 0.0)
    tau, r_prev = float(pseudo_time), None
    chord = None  # solve with the last factorised Jacobian
    saved, saved_res = vec.CreateVector(), vec.CreateVector()
    chords = 0
    exhausted = 0  # steps in a row whose line search found no descent
    rnorm = None
    it = 0  # Jacobians assembled (Newton steps)
    while True:
        if rnorm is None:
            rnorm = residual()
        if tau and r_prev is not None:
            tau *= rnorm / r_prev
        r_prev = rnorm
        if r0 is None:
            r0 = max(rnorm, 1e-300)
            if model.residual_scale is None:
                model.residual_scale = r0
        elif rnorm < rtol * r0 or rnorm < floor:
            return NewtonReport(True, it, rnorm / r0, chord_steps=chords)
        elif (patience is not None and it >= patience
              and rnorm > 1e-3 * r0):
            return NewtonReport(False, it, rnorm / r0,
                                f"Newton too slow (residual "
                                f"{rnorm / r0:.1e} after {it} steps)",
                                chord_steps=chords)
        if chord is not None and not tau and CHORD_CONTRACTION > 0:
            trial = _chord_step(model, chord, residual, res, rnorm, du,
                                saved, saved_res)
            if trial is not None:
                chords += 1
                rnorm = trial
                step = ng.Norm(du) / max(ng.Norm(vec), 1e-300)
                if step < tol:
                    return NewtonReport(True, it, rnorm / r0,
                                        chord_steps=chords)
                continue
            chord = None
        if it >= maxit:
            break
        it += 1
        model._pseudo_time.Set(tau)
        try:
            model.a.AssembleLinearization(vec)
        finally:
            model._pseudo_time.Set(0.0)
        chord = model._factorised(free)
        chord(res, du)
        lam = _line_search(model, residual, rnorm, du)
        step = ng.Norm(du) / max(ng.Norm(vec), 1e-300)
        if logger.isEnabledFor(logging.DEBUG):
            logger.debug("  Newton %d: residual %.3e (of %.3e), step "
                         "%.3e, damping %g, pseudo time %.2e, min J "
                         "%.3f, chord steps %d", it, rnorm / r0, r0,
                         step, lam, tau, model.min_jacobian(), chords)
        if not math.isfinite(step):
            return NewtonReport(False, it, float("nan"), "NaN in Newton",
                                chord_steps=chords)
        exhausted = exhausted + 1 if lam <= 1 / 64 else 0
        if model.stagnation_limit and exhausted >= model.stagnation_limit:
            return NewtonReport(False, it, rnorm / r0,
                                f"Newton stagnates (the line search "
                                f"exhausted in {exhausted} steps in a "
                                f"row)", chord_steps=chords)
        if it > 3 and rnorm > 1e3 * r0:
            return NewtonReport(False, it, rnorm / r0, "Newton diverges",
                                chord_steps=chords)
        if step < tol:
            return NewtonReport(True, it, residual() / r0,
                                chord_steps=chords)
        rnorm = None  # the residual at the accepted point, anew
    last = residual() / r0
    if last < rtol:
        return NewtonReport(True, maxit, last, chord_steps=chords)
    return NewtonReport(False, maxit, last,
                        f"no convergence in {maxit} Newton steps",
                        chord_steps=chords)


def _chord_step(model, chord, residual, res, rnorm: float, du, saved,
                saved_res) -> float | None:
    """A step with the last Jacobian (`chord`), kept if it contracts the
    residual by :data:`CHORD_CONTRACTION` (it costs a back substitution
    and a residual, a tenth of a Newton step)

    Returns
    -------
    residual
        The new residual norm, or None when the step was undone (the
        state and its residual exactly as before)
    """
    vec = model.gf.vec
    saved.data = vec
    saved_res.data = res
    chord(res, du)
    vec.data -= du
    trial = residual()
    if (math.isfinite(trial) and trial < CHORD_CONTRACTION * rnorm
            and model.min_jacobian() > 0):
        return trial
    vec.data = saved  # exactly the state before
    res.data = saved_res
    return None


def _line_search(model, residual, rnorm: float, du) -> float:
    """Take the Newton step `du` (already solved for), halved while the
    residual explodes or the fluid mesh inverts (the barrier is infinite
    only at the points where it is integrated)

    Returns
    -------
    damping
        The step's factor, down to 1/64; `du` is scaled by it
    """
    vec = model.gf.vec
    vec.data -= du
    lam = 1.0
    while lam > 1 / 64:
        trial = residual()
        if (math.isfinite(trial) and trial < 10 * rnorm
                and model.min_jacobian() > 0):
            break
        lam /= 2
        vec.data += lam * du
    du.data *= lam
    return lam

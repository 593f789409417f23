"""One simulation: continuation from a rigid cell to the scene's modulus

``simulate(scene)`` builds the steady problem, solves it for a nearly
rigid cell with a Newtonian fluid (linear), switches on the scene's
fluid, and lowers the Young's modulus step by step to the scene's value
(geometric steps with a secant predictor in 1/E, halved on failure).
A run that does not converge says so (``converged=False`` with the
reason and the residual) and carries no observables.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
import math
import time

import numpy as np

from .observables import CONTOUR_POINTS, shape_observables
from .scene import Scene

#: Young's modulus of the nearly rigid start [kPa]
RIGID_EMODULUS = 1000.0

#: Largest ratio between consecutive moduli of the continuation
MAX_STEP_RATIO = 2.0

#: Smallest continuation step: ratio of consecutive moduli minus one
MIN_STEP = 0.01

#: Newton steps per continuation step before the step is halved
NEWTON_MAXIT = 12

#: Remesh in the current configuration when the smallest Jacobian of
#: the fluid mesh motion drops below this (see :mod:`.remesh`)
REMESH_JACOBIAN = 0.6

#: Largest number of remeshings in one run
MAX_REMESH = 40

#: A final state whose fluid mesh motion has a smaller Jacobian is not
#: trusted (degenerate or inverted elements)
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
    inert_ratio: float | None = None
    strain_along: float | None = None
    strain_across: float | None = None
    contour: list | None = field(default=None, repr=False)
    versions: dict = field(default_factory=dict)

    def as_dict(self, contour: bool = False) -> dict:
        out = asdict(self)
        if not contour:
            out.pop("contour")
        return out


def _versions() -> dict:
    import ngsolve
    from .._version import __version__
    return {"dclab-hyperlut": __version__, "ngsolve": ngsolve.__version__}


def simulate(scene: Scene, num_threads: int = 1) -> RunResult:
    """Steady shape and speed of the cell of `scene`

    Parameters
    ----------
    scene
        The scene (geometry "cylinder"; "square" comes with its own
        solver)
    num_threads
        NGSolve threads (keep 1 when running one process per core)

    Returns
    -------
    result
        Observables as RT-DC computes them, the cell speed and the
        run's record (converged, residual, iterations, degrees of
        freedom, wall time, versions)
    """
    import ngsolve as ng
    from .axisym import AxisymmetricFSI
    from .remesh import remesh
    if scene.geometry != "cylinder":
        raise NotImplementedError(
            "The square channel is not implemented yet (issue #5); use "
            "geometry 'cylinder'.")
    ng.SetNumThreads(num_threads)
    t0 = time.perf_counter()
    result = RunResult(scene=scene.as_dict(), converged=False,
                       versions=_versions())
    model = AxisymmetricFSI(scene)
    result.ndof = model.X.ndof
    vec = model.gf.vec

    def solve(maxit=NEWTON_MAXIT):
        try:
            return model.newton(maxit=maxit)
        except Exception as exc:  # singular factorisation, NaN
            from .axisym import NewtonReport
            return NewtonReport(False, 0, float("nan"),
                                f"linear solve failed: {exc}")

    # 1. nearly rigid cell, Newtonian (Stokes: linear), then the fluid
    e_start = max(RIGID_EMODULUS, scene.emodulus)
    model.set_emodulus(e_start)
    model._power.Set(0.0)
    model.set_inflow()
    rep = solve()
    if rep.converged and scene.fluid.model == "power-law":
        model._power.Set(1.0)
        model.set_inflow()
        rep = solve(maxit=40)  # from the Newtonian flow: many steps
    if not rep.converged:
        result.reason = f"rigid start: {rep.reason}"
        result.residual = rep.residual
        result.seconds = time.perf_counter() - t0
        return result
    # 2. continuation in E (secant predictor in 1/E)
    history = [(1 / e_start, vec.FV().NumPy().copy())]
    e_now, steps = e_start, 0
    log_step = math.log(MAX_STEP_RATIO)
    while e_now > scene.emodulus * (1 + 1e-12):
        e_next = max(scene.emodulus, e_now * math.exp(-log_step))
        if len(history) >= 2:
            (s1, x1), (s2, x2) = history[-2:]
            s = 1 / e_next
            vec.FV().NumPy()[:] = x2 + (x2 - x1) * (s - s2) / (s2 - s1)
        model.set_emodulus(e_next)
        rep = solve()
        steps += 1
        if rep.converged and np.all(np.isfinite(vec.FV().NumPy())):
            e_now = e_next
            history = history[-1:] + [(1 / e_now,
                                       vec.FV().NumPy().copy())]
            log_step = min(log_step * 1.5, math.log(MAX_STEP_RATIO))
            if (e_now > scene.emodulus * (1 + 1e-12)
                    and model.min_jacobian() < REMESH_JACOBIAN
                    and result.remeshings < MAX_REMESH):
                try:
                    new = remesh(model)
                    rep = new.newton(maxit=20)
                except Exception as exc:
                    from .axisym import NewtonReport
                    rep = NewtonReport(False, 0, float("nan"), str(exc))
                if not rep.converged:
                    # keep the old mesh; the continuation goes on with it
                    # (and stops where it tangles)
                    result.remesh_failures += 1
                    continue
                model = new
                vec = model.gf.vec
                result.remeshings += 1
                result.ndof = model.X.ndof
                history = [(1 / e_now, vec.FV().NumPy().copy())]
            continue
        vec.FV().NumPy()[:] = history[-1][1]
        log_step /= 2
        if log_step < math.log(1 + MIN_STEP):
            result.reason = (f"continuation stalled at E = {e_now:.4g} kPa "
                             f"(target {scene.emodulus:.4g}): {rep.reason}; "
                             f"smallest mesh Jacobian "
                             f"{model.min_jacobian():.2f}")
            result.residual = rep.residual
            result.emodulus_reached = e_now
            result.continuation_steps = steps
            result.seconds = time.perf_counter() - t0
            return result
    # a final state on a degenerate fluid mesh is re-solved on a fresh one
    if (model.min_jacobian() < REMESH_JACOBIAN
            and result.remeshings < MAX_REMESH):
        try:
            new = remesh(model)
            final = new.newton(maxit=20)
        except Exception:  # keep the converged state on the old mesh
            final = None
        if final is not None and final.converged:
            model, rep = new, final
            result.remeshings += 1
            result.ndof = model.X.ndof
        else:
            result.remesh_failures += 1
    result.min_mesh_jacobian = model.min_jacobian()
    if result.min_mesh_jacobian < MIN_VALID_JACOBIAN:
        result.reason = (f"the fluid mesh degenerated (smallest Jacobian "
                         f"{result.min_mesh_jacobian:.2f}) and remeshing "
                         "failed")
        result.residual = rep.residual
        result.emodulus_reached = e_now
        result.continuation_steps = steps
        result.seconds = time.perf_counter() - t0
        return result
    result.converged = True
    result.residual = rep.residual
    result.iterations = rep.iterations
    result.emodulus_reached = e_now
    result.continuation_steps = steps
    result.min_mesh_jacobian = model.min_jacobian()
    result.cell_speed = model.speed() * 1e-3  # um/ms = mm/s -> m/s
    obs = measure(model)
    for key, value in obs.as_dict().items():
        setattr(result, key, value)
    result.contour = obs.contour.tolist()
    result.seconds = time.perf_counter() - t0
    return result


def measure(model):
    """Shape observables of the current state of an AxisymmetricFSI"""
    import ngsolve as ng
    from .remesh import deformed_contour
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

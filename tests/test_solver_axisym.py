"""Axisymmetric steady FSI solver on coarse meshes (needs the solver extra)

Independent references: Haberman & Sayre's rigid-sphere speed, the
exact geometry of the undeformed sphere, volume conservation of an
incompressible cell, the Newtonian limit of the power law, and the
dimensional analysis behind Mietke's scaling.
"""
import json

import numpy as np
import pytest

ng = pytest.importorskip("ngsolve")

from dclab_hyperlut import cli  # noqa: E402
from dclab_hyperlut.solver import Fluid, Scene, simulate  # noqa: E402
from dclab_hyperlut.solver.core import continuation as solver_run  # noqa: E402
from dclab_hyperlut.solver.core import geometry
from dclab_hyperlut.solver.core import newton  # noqa: E402
from dclab_hyperlut.solver.cylinder.model import AxisymmetricFSI  # noqa: E402

NEWTONIAN = Fluid("newtonian", viscosity=6.0)


def haberman_sayre(lam):
    """Rigid sphere on the axis of Poiseuille flow: U / u_max"""
    return (1 - 2 / 3 * lam**2 - 0.20217 * lam**5) / (1 - 0.75857 * lam**5)


@pytest.mark.parametrize("lam", [0.2, 0.3, 0.4])
def test_rigid_sphere_speed(lam):
    rc = Scene().channel_radius
    scene = Scene(radius=lam * rc, emodulus=1e6, fluid=NEWTONIAN,
                  resolution="coarse")
    res = simulate(scene)
    assert res.converged
    u_max = 2 * 0.04e-9 / (np.pi * (rc * 1e-6)**2)  # [m/s]
    # Haberman-Sayre (lag coefficient without its lambda^10 term) is
    # accurate to about 1 % at lambda = 0.6, better below
    assert res.cell_speed / u_max == pytest.approx(haberman_sayre(lam),
                                                   rel=5e-3)


def test_undeformed_geometry_is_a_sphere():
    scene = Scene(radius=5.0, resolution="coarse")
    model = AxisymmetricFSI(scene)
    obs = geometry.measure(model)
    assert obs.deform < 1e-8
    assert obs.volume == pytest.approx(4 / 3 * np.pi * 5.0**3, rel=1e-6)
    assert obs.area_um == pytest.approx(np.pi * 25, rel=1e-6)
    assert obs.inert_ratio == pytest.approx(1, abs=1e-6)


def test_volume_conserved_and_deformed():
    res = simulate(Scene(radius=6.0, emodulus=2.0, resolution="coarse"))
    assert res.converged, res.reason
    assert res.volume == pytest.approx(4 / 3 * np.pi * 6.0**3, rel=1e-4)
    assert 0.005 < res.deform < 0.05
    assert res.inert_ratio > 1  # elongated along the flow
    assert res.strain_along > 0


def test_power_law_n1_equals_newtonian():
    kw = dict(radius=5.0, emodulus=3.0, resolution="coarse")
    newt = simulate(Scene(fluid=NEWTONIAN, **kw))
    pl = simulate(Scene(fluid=Fluid("power-law", m=0.006, n=1.0), **kw))
    assert newt.converged and pl.converged
    assert pl.deform == pytest.approx(newt.deform, rel=1e-8)
    assert pl.cell_speed == pytest.approx(newt.cell_speed, rel=1e-10)


def test_dimensional_analysis_scaling():
    """Same E W^3/(eta Q) and r/W: same D and A/W^2 (Newtonian)"""
    a = simulate(Scene(channel_width=20, flow_rate=0.04, radius=5.0,
                       emodulus=2.0, fluid=NEWTONIAN, resolution="coarse"))
    b = simulate(Scene(channel_width=30, flow_rate=0.09, radius=7.5,
                       emodulus=2.0 * (0.09 / 30**3) / (0.04 / 20**3),
                       fluid=NEWTONIAN, resolution="coarse"))
    assert a.converged and b.converged
    # the far-field element size is fixed in um, so the meshes are only
    # nearly similar: agreement within the discretisation error
    assert b.deform == pytest.approx(a.deform, rel=2e-3)
    assert b.area_um / 30**2 == pytest.approx(a.area_um / 20**2, rel=1e-4)


def continued_model(scene, emoduli):
    """AxisymmetricFSI solved along `emoduli` from a rigid start"""
    model = AxisymmetricFSI(scene.with_(emodulus=1000.0))
    assert model.stiff_start().converged
    for emod in emoduli:
        model.set_emodulus(emod)
        assert model.newton(maxit=15).converged
    return model


def test_pseudo_transient_newton_keeps_the_steady_state():
    """The pseudo-time shift changes the path, not the solution: the same
    state as Newton's from the same start (r = 6 um, 5 -> 2.5 kPa)"""
    model = continued_model(Scene(radius=6.0, resolution="coarse"),
                            [200, 20, 5])
    start = model.gf.vec.FV().NumPy().copy()
    d_start = geometry.measure(model).deform
    model.set_emodulus(2.5)
    plain = model.newton(maxit=15)
    d_plain = geometry.measure(model).deform
    model.gf.vec.FV().NumPy()[:] = start
    damped = model.newton(maxit=40, pseudo_time=10.0)
    d_damped = geometry.measure(model).deform
    assert plain.converged and damped.converged
    assert damped.iterations > plain.iterations  # measured: 5 and 4
    assert d_damped == pytest.approx(d_plain, rel=1e-8)
    assert d_plain > 2 * d_start  # a step that deforms the cell
    # the shift is off after the solve: the residual is the steady one
    assert model._pseudo_time.Get() == 0.0


def test_chord_steps_keep_the_steady_state():
    """Steps with an earlier Jacobian (newton.chord_steps) reach
    Newton's state from the same start with fewer Jacobians (r = 6 um,
    from 5 kPa to 3.5 and to 2.5 kPa)"""
    model = continued_model(Scene(radius=6.0, resolution="coarse"),
                            [200, 20, 5])
    start = model.gf.vec.FV().NumPy().copy()
    for emod in (3.5, 2.5):
        model.gf.vec.FV().NumPy()[:] = start
        model.set_emodulus(emod)
        with newton.chord_steps(0.0):
            plain = model.newton(maxit=15)
        d_plain = geometry.measure(model).deform
        model.gf.vec.FV().NumPy()[:] = start
        with newton.chord_steps(0.25):
            chord = model.newton(maxit=15)
        d_chord = geometry.measure(model).deform
        assert plain.converged and chord.converged
        assert plain.chord_steps == 0 and chord.chord_steps > 0
        # measured at 2.5 kPa: 4 Jacobians; 1 and 7 chord steps
        assert chord.iterations < plain.iterations
        assert d_chord == pytest.approx(d_plain, rel=1e-8)


def test_jacobian_is_the_residuals_derivative():
    """The assembled Jacobian against central differences of the
    residual, on the first mesh and a remeshed one (the reference map's
    terms), the power-law fluid, the solid condensed: the difference
    falls as eps^2, the truncation error (measured at 1e-6: 8e-9 in the
    velocity, where the power law's curvature is, 2e-12 overall)"""
    from dclab_hyperlut.solver.cylinder.remesh_whole import remesh
    model = continued_model(Scene(radius=7.82, resolution="coarse"),
                            [200, 20, 5])
    for m in (model, remesh(model)):
        errors = m.linearization_error(eps=1e-6)
        print(errors)
        assert max(errors.values()) < 1e-7
    coarse = model.linearization_error(eps=1e-4)["field 0"]
    fine = model.linearization_error(eps=1e-5)["field 0"]
    assert 50 < coarse / fine < 200


def test_one_remeshing_keeps_the_solution():
    """The same state on a fresh mesh of the current configuration"""
    from dclab_hyperlut.solver.cylinder.remesh_whole import remesh
    model = continued_model(Scene(radius=7.82, resolution="coarse"),
                            [200, 50, 20, 10, 5, 3])
    before = geometry.measure(model)
    new = remesh(model)
    rep = new.newton(maxit=20)
    assert rep.converged
    after = geometry.measure(new)
    assert new.min_jacobian() > 0.95  # the fresh mesh
    # measured: D -0.25 %, area -1e-4, volume +1e-5, speed +1.1e-4 (the
    # transfer error of the reference map, docs/solver-continuation.md)
    assert after.deform == pytest.approx(before.deform, rel=5e-3)
    assert after.area_um == pytest.approx(before.area_um, rel=3e-4)
    assert after.volume == pytest.approx(before.volume, rel=3e-4)
    assert new.speed() == pytest.approx(model.speed(), rel=2e-4)


def test_fluid_remeshing_carries_the_cell_exactly():
    """A fresh fluid mesh, the cell's elements kept: the same state to
    the fluid's discretisation error (two remeshings: from the curved
    sphere mesh, then from a straight-sided one)"""
    from dclab_hyperlut.solver.cylinder.remesh_fluid import remesh_fluid
    model = continued_model(Scene(radius=7.82, resolution="coarse"),
                            [200, 50, 20, 10, 5, 3, 2])
    before = geometry.measure(model)
    for _ in range(2):
        new = remesh_fluid(model)
        rep = new.newton(maxit=20)
        # measured on 8 fluid meshes: netgen's mesh changes
        # with the state at the 1e-10 level (Newton with and without
        # chord steps), and with it the fluid's discretisation: D -1.5e-5
        # to -2.3e-4 (the scattered reference map of the full remeshing:
        # -2.5e-3), area +3.9e-6 to +3.0e-5, volume -1.7e-6, speed
        # -7e-6 to +2.6e-5; 4 Newton steps (1 and 5 chord steps)
        assert rep.converged and rep.iterations <= 6
        assert new.min_jacobian() > 0.9  # the fresh fluid mesh
        after = geometry.measure(new)
        assert after.deform == pytest.approx(before.deform, rel=5e-4)
        assert after.area_um == pytest.approx(before.area_um, rel=6e-5)
        assert after.volume == pytest.approx(before.volume, rel=2e-5)
        assert new.speed() == pytest.approx(model.speed(), rel=6e-5)
        model = new


def test_flow_solve_from_stokes_reaches_the_same_flow_in_fewer_steps(
        monkeypatch):
    """After a remeshing the flow around the fixed shape is solved from
    Stokes flow (SteadyFSI.solve_flow): the same flow as Newton's method
    from the carried-over flow, in fewer power-law Newton steps"""
    from dclab_hyperlut.solver.core import steady_fsi as steady
    from dclab_hyperlut.solver.cylinder.remesh_fluid import remesh_fluid
    model = continued_model(Scene(radius=7.82, resolution="coarse"),
                            [200, 50, 20, 10, 5, 3])
    captured = []
    monkeypatch.setattr(steady.SteadyFSI, "solve_flow",
                        lambda self, *a, **k: captured.append(self))
    new = remesh_fluid(model)  # the flow carried over, not solved
    monkeypatch.undo()
    assert captured == [new]
    start = new.gf.vec.FV().NumPy().copy()
    nu = new.X.components[0].ndof
    carried = new.newton(maxit=30, freedofs=new.flow_dofs())
    u_carried = new.gf.vec.FV().NumPy()[:nu].copy()
    new.gf.vec.FV().NumPy()[:] = start
    stokes = new.solve_flow()
    u_stokes = new.gf.vec.FV().NumPy()[:nu]
    assert carried.converged and stokes.converged
    # measured: 10 and 5 steps
    assert stokes.iterations < carried.iterations
    scale = np.max(np.abs(u_carried))
    assert np.max(np.abs(u_stokes - u_carried)) < 1e-8 * scale
    # the cell's unknowns and the speed are untouched by the flow solve
    cut = nu + new.X.components[1].ndof
    assert np.array_equal(new.gf.vec.FV().NumPy()[cut:], start[cut:])


def test_edge_shape_function_at_the_midpoint():
    """The constant fluid_remesh relies on: NGSolve's quadratic edge
    function at the edge's midpoint"""
    from netgen.geom2d import unit_square

    from dclab_hyperlut.solver.cylinder.remesh_fluid import (
        EDGE_SHAPE_AT_MIDPOINT)
    mesh = ng.Mesh(unit_square.GenerateMesh(maxh=0.5))
    space = ng.H1(mesh, order=2)
    for edge in list(mesh.edges)[:5]:
        gf = ng.GridFunction(space)
        gf.vec[:] = 0
        gf.vec[space.GetDofNrs(edge)[0]] = 1
        a, b = (np.array(mesh.vertices[v.nr].point) for v in edge.vertices)
        mid = 0.5 * (a + b)
        assert gf(mesh(*mid)) == pytest.approx(EDGE_SHAPE_AT_MIDPOINT,
                                               abs=1e-12)


def test_edge_turns_of_the_sphere():
    """Each edge of the undeformed sphere turns by its length / r"""
    from dclab_hyperlut.solver.cylinder.remesh_fluid import (CellTopology,
                                                             edge_turns)
    model = AxisymmetricFSI(Scene(radius=5.0, resolution="coarse"))
    turns = edge_turns(model)
    topo = CellTopology(model.mesh)
    pts = np.array([model.mesh.vertices[int(v)].point for v in topo.chain])
    angles = np.arccos(np.clip(-pts[:, 0] / 5.0, -1, 1))
    assert len(turns) == len(topo.chain) - 1
    np.testing.assert_allclose(turns, np.diff(angles), rtol=0.02)


def test_reference_map_of_an_undeformed_cell_is_the_identity():
    """Remeshing the stress-free sphere carries X(x) = x (det grad X = 1)
    """
    from dclab_hyperlut.solver.cylinder.remesh_whole import remesh
    model = continued_model(Scene(radius=5.0, resolution="coarse"), [])
    model.gf.components[2].Set(ng.CF((0, 0)))  # undeformed, at rest
    new = remesh(model)
    mesh = new.mesh
    X = new.reference_map
    pts = mesh.MapToAllElements(ng.IntegrationRule(ng.TRIG, 6), ng.VOL)
    cell = np.asarray(ng.CF([1.0 if m == "cell" else 0.0
                             for m in mesh.GetMaterials()])(pts)).ravel()
    err = np.asarray((X - ng.CF((ng.x, ng.y)))(pts)).reshape(-1, 2)
    det = np.asarray(ng.Det(ng.Grad(X))(pts)).ravel()
    inside = cell > 0.5
    # linear interpolation of the identity is exact, P2 on the curved
    # (order 3) boundary elements is not: measured 1.0e-4 um and 1.1e-3
    # (a voxel field of the inverse mesh motion gave 0.26 in a deformed
    # state, the defect this guards against)
    assert np.max(np.abs(err[inside])) < 3e-4
    assert np.max(np.abs(det[inside] - 1)) < 3e-3


def test_extrapolate_outward_is_exact_for_linear_fields():
    from dclab_hyperlut.solver.cylinder.remesh_whole import extrapolate_outward
    yy, xx = np.mgrid[0:20, 0:30].astype(float)
    field = np.stack([2 * xx - yy + 1, 0.5 * yy], axis=-1)
    inside = (xx - 15)**2 + (yy - 10)**2 < 36
    out = extrapolate_outward(np.where(inside[..., None], field, np.nan),
                              inside, layers=3)
    near = np.isfinite(out[..., 0])
    assert near.sum() > inside.sum() + 50  # three layers filled
    assert np.allclose(out[near], field[near], atol=1e-12)


def test_pressure_at_the_cell_is_gauged_to_about_zero():
    """The outlet pressure removes the channel's pressure drop (4 kPa)
    """
    model = continued_model(Scene(radius=5.0, resolution="coarse"), [20])
    mesh = model.mesh
    cell = mesh.Materials("cell")
    vol = ng.Integrate(ng.CF(1), mesh, definedon=cell)
    mean_ps = ng.Integrate(model.gf.components[3], mesh, definedon=cell) / vol
    wall = model.units["K"] * ((3 * 0.6039 + 1) / 0.6039
                               * model.units["mean_speed"]
                               / model.units["rc"])**0.6039
    drop = 2 * wall * model.spec.half_length / model.units["rc"]
    assert drop > 4e3  # what the cell carried before
    assert abs(mean_ps) < 0.01 * drop  # measured 1e-3


@pytest.mark.slow
def test_many_remeshings_keep_the_solution(monkeypatch):
    """Remeshing at every continuation step: the same D to 0.5 %"""
    scene = Scene(radius=6.0, emodulus=2.0, resolution="coarse")
    plain = simulate(scene)
    assert plain.remeshings == 0
    monkeypatch.setattr(solver_run, "REMESH_JACOBIAN", 0.999)
    remeshed = simulate(scene)
    assert remeshed.converged and remeshed.remeshings >= 3
    assert remeshed.deform == pytest.approx(plain.deform, rel=5e-3)


def test_not_converged_is_reported(monkeypatch):
    monkeypatch.setattr(solver_run, "MIN_STEP", 0.3)
    monkeypatch.setattr(solver_run, "MAX_REMESH", 0)
    res = simulate(Scene(radius=7.82, emodulus=0.7, resolution="coarse"))
    assert not res.converged
    assert "continuation stalled" in res.reason
    assert res.deform is None and res.area_um is None


def test_failed_observables_are_reported_not_raised(monkeypatch):
    """A converged state whose observables cannot be computed (here: the
    contour's point search raises) ends the continuation with a reason,
    as a campaign stores it, instead of an exception that loses the
    radius's remaining moduli"""
    def broken(model):
        raise RuntimeError("3 contour points are not found in the mesh")
    monkeypatch.setattr(solver_run, "measure", broken)
    res = list(solver_run.continuation(Scene(radius=3.09,
                                             resolution="coarse"),
                                       [30.0, 20.0]))
    assert [r.scene["emodulus"] for r in res] == [30.0, 20.0]
    for r in res:
        assert not r.converged
        assert r.reason.startswith("observables failed: RuntimeError: 3 "
                                   "contour points")
        assert r.deform is None and r.area_um is None


def test_no_step_is_taken_onto_a_degenerate_mesh(monkeypatch):
    """A continuation step that converges on a fluid mesh below the
    trusted Jacobian is retried shorter, never continued from: with the
    trust raised above the final mesh's (0.83 at r = 6 um, E = 2 kPa)
    and no remeshing, the run stalls above the target instead of ending
    on that mesh"""
    monkeypatch.setattr(solver_run, "MIN_VALID_JACOBIAN", 0.9)
    monkeypatch.setattr(solver_run, "MAX_REMESH", 0)
    monkeypatch.setattr(solver_run, "MIN_STEP", 0.05)
    res = simulate(Scene(radius=6.0, emodulus=2.0, resolution="coarse"))
    assert not res.converged
    assert "continuation stalled" in res.reason
    assert "degenerate fluid mesh" in res.reason
    assert res.emodulus_reached > 2.0


def test_stalled_continuation_yields_its_softest_state(monkeypatch):
    """The last converged state before a stall is a result at its own
    modulus (the soft edge of a radius), the same state a direct run at
    that modulus finds. The stall is forced as above (r = 6 um, trusted
    Jacobian 0.9, no remeshing)"""
    with monkeypatch.context() as m:
        m.setattr(solver_run, "MIN_VALID_JACOBIAN", 0.9)
        m.setattr(solver_run, "MAX_REMESH", 0)
        res = list(solver_run.continuation(
            Scene(radius=6.0, resolution="coarse"), [4.0, 2.0],
            min_step=0.05))
    assert [r.converged for r in res] == [True, True, False]
    stiff, edge, failed = res
    assert "smallest step 0.05)" in failed.reason
    assert edge.reason == solver_run.SOFTEST_REASON
    e_edge = edge.scene["emodulus"]
    assert e_edge == edge.emodulus_reached == failed.emodulus_reached
    assert 2.0 < e_edge < 4.0 * (1 - solver_run.SOFTEST_MIN_GAIN)
    assert edge.min_mesh_jacobian >= 0.9 and edge.deform > stiff.deform
    direct = simulate(Scene(radius=6.0, emodulus=e_edge,
                            resolution="coarse"))
    assert direct.converged and direct.remeshings == 0
    assert edge.deform == pytest.approx(direct.deform, rel=1e-3)
    assert edge.area_um == pytest.approx(direct.area_um, rel=1e-5)


def test_a_stall_on_an_old_mesh_is_retried_on_a_fresh_one(monkeypatch):
    """A step that would stall the continuation is retried after a
    remeshing when the mesh was not made at the current modulus, even
    when its Jacobian is good. The stall is forced as above (trusted
    Jacobian 0.9), remeshing is off otherwise"""
    with monkeypatch.context() as m:
        m.setattr(solver_run, "MIN_VALID_JACOBIAN", 0.9)
        m.setattr(solver_run, "REMESH_ON_FAILURE", 0.0)
        m.setattr(solver_run, "REMESH_JACOBIAN", 0.0)
        res = list(solver_run.continuation(
            Scene(radius=6.0, resolution="coarse"), [4.0, 2.0],
            min_step=0.05))
    assert [r.converged for r in res] == [True, True]
    assert res[-1].remeshings >= 1
    assert res[-1].min_mesh_jacobian >= 0.9


def test_a_failed_remeshing_remeshes_the_state_before(monkeypatch,
                                                      caplog):
    """When both remeshings of a state fail, the continuation remeshes
    the state one step before it on the same mesh and goes on from there
    (`run.ROLL_BACK`). Forced: remeshing below a mesh Jacobian of 0.95,
    and every remeshing at the first modulus where one is tried fails;
    the result is that of the plain continuation (D to 0.5 %, as for
    remeshing at every step)"""
    from dclab_hyperlut.solver.cylinder import remesh_fluid as fluid_remesh
    from dclab_hyperlut.solver.cylinder import remesh_whole as remesh
    scene = Scene(radius=6.0, emodulus=2.0, resolution="coarse")
    plain = simulate(scene)
    failing = []

    def fails_first(way):
        def wrapped(model):
            emod = round(model._mu.Get() * 3e-3, 9)
            failing[:] = failing or [emod]
            if emod == failing[0]:
                raise RuntimeError("forced")
            return way(model)
        wrapped.__name__ = way.__name__
        return wrapped

    monkeypatch.setattr(solver_run, "REMESH_JACOBIAN", 0.95)
    monkeypatch.setattr(fluid_remesh, "remesh_fluid",
                        fails_first(fluid_remesh.remesh_fluid))
    monkeypatch.setattr(remesh, "remesh", fails_first(remesh.remesh))
    with caplog.at_level("DEBUG", logger="dclab_hyperlut.solver"):
        res = simulate(scene)
    assert res.converged, res.reason
    assert res.remeshings >= 1 and res.remesh_failures == 1
    assert f"rolled back from E {failing[0]:.5g}" in caplog.text
    assert res.deform == pytest.approx(plain.deform, rel=5e-3)
    assert res.volume == pytest.approx(4 / 3 * np.pi * 6.0**3, rel=1e-3)


@pytest.mark.parametrize("min_step", [0.0, -0.1, 1.0, float("nan")])
def test_continuation_refuses_a_bad_smallest_step(min_step):
    with pytest.raises(ValueError, match="min_step must lie in"):
        next(solver_run.continuation(Scene(resolution="coarse"), [2.0],
                                     min_step=min_step))


@pytest.mark.parametrize("contraction", [-0.1, 1.0, float("nan")])
def test_continuation_refuses_a_bad_chord_contraction(contraction):
    with pytest.raises(ValueError, match="chord_contraction must lie in"):
        next(solver_run.continuation(Scene(resolution="coarse"), [2.0],
                                     chord_contraction=contraction))


def test_chord_contraction_holds_only_while_the_continuation_computes():
    """The setting is the continuation's (recorded in its results), not
    the process's: restored while it waits at a yield and after it"""
    before = newton.CHORD_CONTRACTION
    runs = solver_run.continuation(Scene(radius=4.0, resolution="coarse"),
                                   [20.0, 10.0], chord_contraction=0.25)
    first = next(runs)
    assert newton.CHORD_CONTRACTION == before
    second = next(runs)
    assert next(runs, None) is None
    assert newton.CHORD_CONTRACTION == before
    for res in (first, second):
        assert res.converged
        assert res.solver_options == {"min_step": solver_run.MIN_STEP,
                                      "chord_contraction": 0.25}


def test_simulate_cli_json(capsys):
    code = cli.main(["simulate", "--radius", "4", "--emodulus", "5",
                     "--resolution", "coarse", "--json"])
    out = capsys.readouterr().out.strip().splitlines()
    assert code == 0 and len(out) == 1
    rec = json.loads(out[0])
    for key in ("deform", "area_um", "volume", "inert_ratio", "cell_speed",
                "converged", "seconds"):
        assert key in rec
    assert rec["converged"] is True
    assert 0.1 < rec["cell_speed"] < 0.25  # m/s
    # a cell that does not fit the channel: a clear error, exit code 1
    assert cli.main(["simulate", "--geometry", "square", "--radius",
                     "11"]) == 1


@pytest.mark.parametrize("radius, emodulus", [(3.4, 1.9896), (8.3966, 8.0)])
def test_linear_elastic_against_le_2d_fem_19(radius, emodulus):
    """The linear-elastic law (Hooke's in the Euler-Almansi strain) in
    LE-2D-FEM-19's scene (Newtonian 15 mPa s): dclab's E at the run's
    (area, D) within 1.5 % (measured +0.3 % and +0.4 %, coarse; Saint
    Venant-Kirchhoff is +5.8 % and -4 % off at these cells, D = 0.012)"""
    from dclab.features.emodulus import get_emodulus
    scene = Scene(radius=radius, emodulus=emodulus, resolution="coarse",
                  material="linear-elastic",
                  fluid=Fluid(model="newtonian", viscosity=15.0, m=None,
                              n=None))
    res = simulate(scene)
    assert res.converged and 0.01 < res.deform < 0.015
    e_ref = get_emodulus(deform=res.deform, area_um=res.area_um,
                         medium=15.0, channel_width=20.0, flow_rate=0.04,
                         px_um=0, temperature=None, visc_model=None,
                         lut_data="LE-2D-FEM-19")
    assert emodulus / float(e_ref) == pytest.approx(1, abs=0.015)


@pytest.mark.slow
def test_seed_point_against_the_reference_run():
    """The seed paper's cell (r = 7.82 um, E = 1 kPa, default scene),
    solved directly through 1.1 kPa (remeshing on the way), against the
    reference's own COMSOL run of that cell: HE-2D-FEM-22's records of
    its radius 124 (7.818 um) at 1.007 and 0.977 kPa, interpolated in
    log-log (validation/reference_runs.py finds them; D = 0.0696).
    Measured: coarse 0.0692 (-0.6 %), fine 0.0690; the paper's 0.071
    is 1.9 % above the reference's run (docs/validation-cylinder.md)"""
    from dclab.features.emodulus import load_lut
    lut, _ = load_lut("HE-2D-FEM-22")
    ends = []
    for emod, area in ((1.007, 199.545), (0.977, 199.995)):
        near = np.isclose(lut[:, 2], emod) & (abs(lut[:, 0] - area) < 0.01)
        assert near.sum() == 1
        ends.append((emod, lut[near, 1][0]))
    (e1, d1), (e2, d2) = ends
    d_ref = np.exp(np.log(d1) + np.log(1 / e1) / np.log(e2 / e1)
                   * np.log(d2 / d1))
    assert d_ref == pytest.approx(0.0696, abs=1e-4)
    res = list(solver_run.continuation(Scene(radius=7.82,
                                             resolution="coarse"),
                                       [1.1, 1.0]))
    assert all(r.converged for r in res)
    assert res[-1].deform == pytest.approx(d_ref, rel=0.015)
    assert res[-1].volume == pytest.approx(4 / 3 * np.pi * 7.82**3,
                                           rel=1e-3)


@pytest.mark.slow
def test_smallest_softest_corner():
    """The softest corner of HE-2D-FEM-22: r = 3.09 um, E = 0.377 kPa
    (coarse), against the table's own records on its two softest
    isoelastics (dclab's interpolant is 9 % off there, at the edge of its
    triangulation)

    Measured: D = 0.0737 at A = 28.24 um^2; the records
    give E = 0.3796 kPa at that D (-0.7 %).
    """
    from dclab.features.emodulus.load import load_lut

    from dclab_hyperlut.solver import continuation
    scene = Scene(radius=3.09, resolution="coarse")
    # two continuations, as validation/corners.py: straight to 0.377 kPa
    # in 65 s, through 30 kPa in 260 s (the path sets the remeshings)
    stiff, = continuation(scene, [30.0])
    soft, = continuation(scene, [0.377])
    volume = 4 / 3 * np.pi * 3.09**3
    for res in (stiff, soft):
        assert res.converged, res.reason
        assert res.volume == pytest.approx(volume, rel=1e-3)
    lut, _ = load_lut("HE-2D-FEM-22")
    moduli = np.unique(lut[:, 2])[:2]  # 0.377 and 0.381 kPa
    d_of = []
    for e in moduli:
        rec = lut[lut[:, 2] == e]
        d_of.append(rec[np.argmin(rec[:, 0]), 1])  # at the smallest area
        assert rec[:, 0].min() == pytest.approx(soft.area_um, abs=0.3)
    e_ref = np.interp(soft.deform, d_of[::-1], moduli[::-1])
    assert 0.377 / e_ref == pytest.approx(1, abs=0.02)


@pytest.mark.slow
def test_largest_corners():
    """The largest cell of the sampling (r = 9.61 um, HE-2D-FEM-22's
    largest radius) from its stiffest modulus to the reference's softest
    one above 290 um^2 (0.949 kPa; here the 40-modulus sampling's 0.951
    kPa), coarse, through the sampling's 1.129, 1.035 and 0.992 kPa

    Independent references: dclab's HE-2D-FEM-22 (COMSOL, same scene) at
    the simulated (area, D) where it covers them (measured 1.129 and
    1.035 kPa: E / E_ref 0.9938 and 0.9933), the reference's own run of
    this radius at 0.992 kPa, its softest (record at 335.20 um^2, D
    0.1076; measured: D -0.4 %, area +0.02 %), and the sphere's volume.
    0.951 kPa, beyond the reference's runs of this radius, is
    :func:`test_largest_corner_beyond_the_reference`.
    """
    from dclab.features.emodulus import load_lut

    from dclab_hyperlut import get_emodulus
    scene = Scene(radius=9.61, resolution="coarse")
    # two continuations: the soft corner's reach depends on the path (with
    # 23.75 kPa on the same path it stalled at 1.244 kPa,
    # docs/validation-cylinder.md)
    stiff, = solver_run.continuation(scene, [23.75])
    moduli = [1.129, 1.035, 0.992]
    res = list(solver_run.continuation(scene, moduli))
    volume = 4 / 3 * np.pi * 9.61**3
    assert [r.scene["emodulus"] for r in res] == moduli
    for r in [stiff] + res:
        assert r.converged, r.reason
        assert r.volume == pytest.approx(volume, rel=1e-3)
    e1, e2, last_ref = res
    assert 0 < stiff.deform < 1e-3
    for r in (e1, e2):
        e_ref = get_emodulus(deform=r.deform, area_um=r.area_um,
                             medium=6.0, channel_width=20, flow_rate=0.04,
                             px_um=0, temperature=None, visc_model=None,
                             lut_data="HE-2D-FEM-22", method="exact")
        assert r.scene["emodulus"] / e_ref == pytest.approx(1, abs=0.015)
    lut, _ = load_lut("HE-2D-FEM-22")
    iso = lut[lut[:, 2] == 0.992]
    rec = iso[np.argmax(iso[:, 0])]  # the largest cell on it: this radius
    assert rec[0] == pytest.approx(last_ref.area_um, abs=0.3)


@pytest.mark.slow
@pytest.mark.xfail(reason="not reproducible: on a fresh install the "
                   "continuation of r = 9.61 um (coarse) stalls at 0.961 "
                   "kPa, where other installs reached 0.951 kPa "
                   "(D 0.1128 at 337.8 um^2)", strict=False)
def test_largest_corner_beyond_the_reference():
    """The largest cell at the sampling's 0.951 kPa, beyond the
    reference's runs of this radius: converged, its volume the sphere's"""
    scene = Scene(radius=9.61, resolution="coarse")
    *_, last = solver_run.continuation(scene, [1.129, 1.035, 0.992, 0.951])
    assert last.converged, last.reason
    assert last.volume == pytest.approx(4 / 3 * np.pi * 9.61**3, rel=1e-3)
    # softer than the reference's softest run of this radius (0.992 kPa,
    # D 0.1076 at 335.20 um^2): a larger deformation
    assert last.deform > 0.1076


@pytest.mark.slow
def test_surface_stresses_after_a_remeshing():
    """Every point of the surface is found in the fluid after a fluid
    remeshing (r = 3.09 um at 0.451 kPa, coarse: netgen's point search
    missed two points by the equator up to an offset of 1e-3)"""
    res = simulate(Scene(radius=3.0901936161855166, emodulus=0.451228,
                         resolution="coarse"))
    assert res.converged and res.remeshings >= 1
    assert np.isfinite(res.peak_surface_pressure)
    assert np.isfinite(res.peak_surface_shear)


def test_surface_stresses_of_a_rigid_sphere():
    """Force-free rigid sphere in Poiseuille flow: the integrated surface
    traction vanishes (the solver imposes it variationally, the stresses
    are evaluated pointwise), the pressure falls along the flow and the
    slower fluid near the wall drags the sphere's equator backwards"""
    from dclab_hyperlut.solver.cylinder.surface_stress import surface_stresses
    model = AxisymmetricFSI(Scene(radius=4.0, emodulus=1e6, fluid=NEWTONIAN,
                                  resolution="coarse"))
    assert model.newton(maxit=10).converged
    st = surface_stresses(model)
    assert np.all(np.isfinite(st.pressure)) and np.all(np.isfinite(st.shear))
    assert np.sum(st.weights) == pytest.approx(4 * np.pi * 4.0**2, rel=1e-4)
    scale = np.sum(np.abs(st.pressure * st.normals[:, 0]) * st.weights)
    assert abs(st.axial_force()) < 0.01 * scale
    assert st.pressure[0] > 0 > st.pressure[-1]
    equator = np.argmax(st.points[:, 1])
    assert st.shear[equator] < 0
    assert abs(st.shear[equator]) == pytest.approx(st.peak_shear, rel=0.05)
    assert st.peak_pressure > 0


def test_rim_stretch_in_the_cylinder():
    """The in-surface stretch in the cylinder: stretches of 1 on the
    stress-free sphere, close to 1 at 30 kPa; the hoop stretch is
    (R + d_r) / R and the meridional one the deformed meridian's length
    per reference length (central differences of the deformed position),
    at a point evaluated here on its own"""
    from dclab_hyperlut.solver.core import surface_stretch as rim
    scene = Scene(radius=7.82, resolution="coarse")
    sphere = rim.surface_stretches(AxisymmetricFSI(scene))
    assert sphere.smallest == pytest.approx(np.ones(116), rel=1e-14)
    model = continued_model(scene, [30])
    polar, azimuth, smallest, merid, hoop = rim.surface_stretches(model)
    assert len(polar) == 116 and np.all(azimuth == 0)
    assert smallest == pytest.approx(np.minimum(merid, hoop), rel=1e-12)
    # measured: 0.984 (meridional, polar 125 deg) to 1.003
    assert np.all(np.abs(smallest - 1) < 0.03)
    assert np.min(smallest) < 0.99  # deformed
    d = model.gf.components[2]
    rho = rim.DEPTH * scene.radius

    def deformed(theta):
        X = rho * np.array([np.cos(theta), np.sin(theta)])
        return X + np.asarray(d(model.mesh(*X))), X

    k = int(np.argmin(np.abs(polar - 120)))
    theta = np.radians(polar[k])
    x, X = deformed(theta)
    assert hoop[k] == pytest.approx(x[1] / X[1], rel=1e-12)
    step = 1e-5
    tangent = (deformed(theta + step)[0] - deformed(theta - step)[0]) / (
        2 * step * rho)
    # measured: 6e-12 (the step's truncation and round-off)
    assert merid[k] == pytest.approx(np.linalg.norm(tangent), abs=1e-9)

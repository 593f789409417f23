"""Square channel in 3D on very coarse meshes (needs the solver extra)

Independent references: the quarter domain for the eighth's diagonal
mirror, Faxen's law for a small sphere, mass conservation of the inflow.
"""
import shutil

import numpy as np
import pytest

ng = pytest.importorskip("ngsolve")

from dclab_hyperlut import cli  # noqa: E402
from dclab_hyperlut.solver import Fluid, Scene  # noqa: E402
from dclab_hyperlut.solver.square import duct_flow as duct  # noqa: E402
from dclab_hyperlut.solver.square import inflow
from dclab_hyperlut.solver.square import model as square  # noqa: E402
from dclab_hyperlut.solver.square import rigid_speed, spaces
from dclab_hyperlut.solver.square.mesh import MeshSpec3D  # noqa: E402
from dclab_hyperlut.solver.square.mesh import square_mesh

NEWTONIAN = Fluid("newtonian", viscosity=15.0)


def test_eighth_equals_quarter():
    """The diagonal mirror (penalty) against the quarter's two
    axis-aligned mirrors, same preset: rigid sphere, r/(W/2) = 0.4"""
    scene = Scene(geometry="square", radius=4.0, fluid=NEWTONIAN,
                  resolution="coarse")
    eighth = rigid_speed.rigid_cell_speed(scene, "eighth")
    quarter = rigid_speed.rigid_cell_speed(scene, "quarter")
    # the two meshes differ; their difference is the discretisation's
    # (0.1 %), the medium preset's is the same
    assert eighth.cell_speed == pytest.approx(quarter.cell_speed, rel=3e-3)


def test_small_sphere_follows_faxen():
    """U = w(0) + r^2/6 lap w(0) = w_max - r^2 G / (6 eta); the walls add
    O(lambda^5) (Haberman-Sayre in the tube: 2e-4 at lambda = 0.2)"""
    scene = Scene(geometry="square", radius=2.0, fluid=NEWTONIAN,
                  resolution="medium")
    flow = duct.developed_flow(scene)
    faxen = flow.max_speed - 2.0**2 * flow.pressure_gradient / (6 * 15.0)
    res = rigid_speed.rigid_cell_speed(scene)
    assert res.cell_speed * 1e3 == pytest.approx(faxen, rel=2e-3)
    assert res.max_speed * 1e3 == pytest.approx(flow.max_speed, rel=1e-12)


@pytest.mark.parametrize("domain", ["eighth", "quarter"])
def test_inflow_flow_rate(domain):
    """The developed profile on the inlet's P2 elements carries the flow
    rate before its scaling to the coarse face mesh's error (2e-4 with
    elements of half the half width), and the outlet the same after a
    Stokes solve of the empty channel"""
    scene = Scene(geometry="square", fluid=NEWTONIAN, flow_rate=0.16,
                  channel_width=30)
    spec = MeshSpec3D.from_preset(15.0, 3.0, "coarse")
    mesh = square_mesh(spec, domain, cell=True)  # the cell as fluid
    V = spaces.velocity_space(mesh, moving="none")
    X = V * ng.H1(mesh, order=1)
    (u, p), (v, q) = X.TnT()
    a = ng.BilinearForm(X)
    a += (15.0 * ng.InnerProduct(ng.Grad(u), ng.Grad(v)) - p * ng.div(v)
          - q * ng.div(u)) * ng.dx
    pen = spaces.mirror_penalty(u, v, mesh, 15.0)
    if pen is not None:
        a += pen
    a.Assemble()
    gf = ng.GridFunction(X)
    flow = duct.developed_flow(scene)
    mult = 8 if domain == "eighth" else 4
    scale = inflow.set_inflow(gf.components[0], flow, mult)
    assert scale == pytest.approx(1.0, abs=1e-3)
    res = gf.vec.CreateVector()
    a.Apply(gf.vec, res)
    gf.vec.data -= a.mat.Inverse(spaces.pressure_freedofs(X),
                                 inverse="umfpack") * res
    out = mult * ng.Integrate(gf.components[0][0], mesh,
                              definedon=mesh.Boundaries("outlet"))
    # the quarter conserves mass exactly (the constant is a pressure test
    # function); the eighth's penalised mirror leaks p h / (penalty eta),
    # 6e-6 of the flow rate at the penalty 1e8
    leak = 1e-10 if domain == "quarter" else 2e3 / spaces.MIRROR_PENALTY
    assert out == pytest.approx(flow.flow_rate, rel=leak)
    # the empty channel keeps the developed profile (to the mesh's error)
    pts = mesh(np.zeros(5), np.linspace(0, 14, 5), np.zeros(5))
    w = np.asarray(gf.components[0](pts))[:, 0]
    np.testing.assert_allclose(
        w, flow.velocity(np.linspace(0, 14, 5), 0), rtol=2e-2,
        atol=1e-2 * flow.max_speed)


@pytest.fixture(scope="module")
def seed_square():
    """The seed cell in the square channel, coarse, solved at 1000 and
    5 kPa (one model, Newtonian start, then the power law)"""
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.shape import measure
    model = SquareFSI(Scene(geometry="square", emodulus=1000.0,
                            resolution="coarse"))
    assert model.stiff_start().converged
    stiff = (model.speed(), measure(model))
    model.set_emodulus(5.0)
    assert model.newton(maxit=30).converged
    return model, stiff, measure(model)


def _stiff_sphere(resolution: str):
    """The nearly rigid cell (r = 4 um, 10 MPa) in a Newtonian fluid,
    solved"""
    from dclab_hyperlut.solver.square.model import SquareFSI
    model = SquareFSI(Scene(geometry="square", radius=4.0, fluid=NEWTONIAN,
                            emodulus=1e4, resolution=resolution))
    assert model.newton().converged
    return model


@pytest.fixture(scope="module")
def stiff_sphere_coarse():
    return _stiff_sphere("coarse")


def test_stiff_cell_is_the_rigid_sphere(stiff_sphere_coarse):
    """Newtonian fluid: the FSI model's stiff cell against the two-solve
    rigid sphere (a mesh without the cell), same preset"""
    model = stiff_sphere_coarse
    rigid = rigid_speed.rigid_cell_speed(model.scene)
    assert model.speed() * 1e-3 == pytest.approx(rigid.cell_speed,
                                                 rel=1e-4)


@pytest.mark.slow
def test_compiled_forms_equal_interpreted_ones(stiff_sphere_coarse,
                                              monkeypatch):
    """The forms compiled to machine code (:data:`square.REALCOMPILE`,
    the default where a compiler is found) give the interpreted forms'
    state: the cell speed and D to rounding"""
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.shape import measure
    if not (shutil.which("c++") or shutil.which("g++")):
        pytest.skip("no C++ compiler on the PATH")
    monkeypatch.setattr(square, "REALCOMPILE", True)
    interpreted = stiff_sphere_coarse
    compiled = SquareFSI(interpreted.scene)
    assert compiled.newton().converged
    assert compiled.speed() == pytest.approx(interpreted.speed(), rel=1e-9)
    assert measure(compiled).shape.deform == pytest.approx(
        measure(interpreted).shape.deform, rel=1e-6)


@pytest.mark.slow
def test_stiff_limit_deformation_falls_as_one_over_e_squared():
    """D is quadratic in a small shape perturbation, which is linear in
    1/E for a stiff cell: D E^2 tends to a constant, with no offset in D
    (HE-3D-FEM-22 carries one of about 2e-4: validation/stiff_limit.py,
    docs/solver-cost.md)"""
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.shape import measure
    model = SquareFSI(Scene(geometry="square", radius=6.0, emodulus=1000.0,
                            resolution="coarse"))
    assert model.stiff_start().converged
    c = {}
    for e in (20.0, 10.0, 5.0):
        model.set_emodulus(e)
        assert model.newton(maxit=30).converged
        c[e] = measure(model).shape.deform * e**2
    # D goes from 9e-5 to 1.4e-3 [-] (measured: D E^2 flat to 0.15 %; the
    # contour's polygon adds 1e-7 to D, 0.1 % at 20 kPa); an offset of
    # 1e-5 in D would raise D E^2 at 20 kPa by 10 % against 5 kPa
    assert c[20.0] == pytest.approx(c[5.0], rel=3e-3)
    assert c[10.0] == pytest.approx(c[5.0], rel=3e-3)


def test_square_shape_and_volume(seed_square):
    model, (_, stiff), soft = seed_square
    r = model.scene.radius
    # the undeformed sphere: no geometric deformation, its volume
    assert stiff.shape.deform < 1e-5
    assert stiff.shape.area_um == pytest.approx(np.pi * r**2, rel=1e-3)
    assert stiff.shape.volume == pytest.approx(4 / 3 * np.pi * r**3,
                                               rel=1e-3)
    # incompressible: the volume stays
    assert soft.shape.volume == pytest.approx(stiff.shape.volume, rel=1e-6)
    assert 0.002 < soft.shape.deform < 0.01
    # RT-DC's rotational volume underestimates (Wittwer 2022: -3.87 % to
    # -0.06 % over HE-3D-FEM-22)
    err = soft.volume_rotational / soft.shape.volume - 1
    assert -0.0387 < err < -0.0006


def test_residual_floor_keeps_the_state(seed_square):
    """A continuation step converged at the residual floor (1e-6 of the
    stiff start's residual, MKL Pardiso or the first solver available)
    gives the state of a strict solve (UMFPACK, 1e-11 of the step's own
    residual) to 1e-4 in D (measured at r = 9 um, coarse, 500 -> 10 kPa:
    3e-5 at most, docs/solver-cost.md)"""
    from dclab_hyperlut.solver.square.shape import measure
    model, _, _ = seed_square
    before = model.gf.vec.FV().NumPy().copy()
    assert model.residual_scale > 0
    try:
        model.set_emodulus(4.0)
        floor = model.newton(maxit=30)
        d_floor = measure(model).shape.deform
        model.gf.vec.FV().NumPy()[:] = before
        model.residual_floor, model.inverses = 0.0, ("umfpack",)
        strict = model.newton(maxit=30)
        d_strict = measure(model).shape.deform
    finally:
        for name in ("residual_floor", "inverses"):  # the class's again
            model.__dict__.pop(name, None)
        model.gf.vec.FV().NumPy()[:] = before
        model.set_emodulus(5.0)
    assert floor.converged and strict.converged
    assert floor.iterations <= strict.iterations
    assert d_floor == pytest.approx(d_strict, rel=1e-4)
    assert d_strict > measure(model).shape.deform  # softer: more deformed


def test_newton_gives_up_when_it_stagnates(seed_square, monkeypatch):
    """Where every line search ends at its smallest damping (here: the
    mesh reported folded at every trial), Newton's method gives up after
    `stagnation_limit` such steps instead of running to maxit"""
    model, _, _ = seed_square
    before = model.gf.vec.FV().NumPy().copy()
    monkeypatch.setattr(model, "min_jacobian", lambda: -1.0)
    try:
        model.set_emodulus(4.0)
        rep = model.newton(maxit=8)
        assert not rep.converged and "stagnates" in rep.reason
        assert rep.iterations == square.STAGNATION_LIMIT
        model.gf.vec.FV().NumPy()[:] = before
        model.stagnation_limit = 0
        rep = model.newton(maxit=5)
        assert not rep.converged and rep.iterations == 5
    finally:
        model.__dict__.pop("stagnation_limit", None)
        model.gf.vec.FV().NumPy()[:] = before
        model.set_emodulus(5.0)


@pytest.mark.slow
def test_wall_slip_keeps_the_fluid_mesh_valid(seed_square, monkeypatch):
    """The fluid mesh slides along the wall (:data:`square.WALL_SLIP`):
    the wall's nodes stay on the wall and move along the flow with the
    cell's dragged surface, the mesh is less distorted than one held at
    the wall, the state (a different discretisation of the same problem)
    close to it"""
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.remesh.cell_topology import (
        vertex_positions)
    from dclab_hyperlut.solver.square.shape import measure
    model, _, soft = seed_square
    monkeypatch.setattr(square, "WALL_SLIP", not model.slides)
    other = SquareFSI(Scene(geometry="square", emodulus=1000.0,
                            resolution="coarse"))
    assert other.stiff_start().converged
    other.set_emodulus(5.0)
    assert other.newton(maxit=30).converged
    slides, held = (model, other) if model.slides else (other, model)
    # the wall's nodes: on the wall, held at the inlet and outlet, moved
    # backwards next to the cell (measured -0.42 um at most)
    a, L = slides.spec.half_width, slides.spec.half_length
    x = vertex_positions(slides)
    x0 = np.array([v.point for v in slides.mesh.vertices])
    wall = np.abs(x0[:, 1] - a) < 1e-9 * a
    assert np.all(np.abs(x[wall, 1] - a) < 1e-12 * a)
    shift = x[wall, 0] - x0[wall, 0]
    ends = np.abs(np.abs(x0[wall, 0]) - L) < 1e-9 * L
    assert np.all(shift[ends] == 0.0)
    assert -1.0 < shift.min() < -0.05
    # less distorted (measured: smallest Jacobian 0.846 against 0.806)
    assert slides.min_jacobian() > held.min_jacobian() + 0.02
    # the same D within the coarse preset's error (measured 0.3 %)
    d_slide = measure(slides).shape.deform
    d_held = measure(held).shape.deform
    assert d_slide == pytest.approx(d_held, rel=0.02)
    assert measure(model).shape.deform == soft.shape.deform


def test_jacobian_is_the_residuals_derivative(seed_square):
    """The assembled Jacobian against central differences of the
    residual (each field scaled by the state's own size), on the first
    mesh and on a remeshed one (the reference map's terms): measured
    2e-13 overall and at most 1e-10 per field, at eps = 1e-6"""
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    model, _, _ = seed_square
    state = model.gf.vec.FV().NumPy().copy()
    for m in (model, remesh_fluid(model, centre=False)):
        errors = m.linearization_error(eps=1e-6)
        print(errors)
        assert max(errors.values()) < 1e-7
    np.testing.assert_array_equal(model.gf.vec.FV().NumPy(), state)


def test_fluid_remeshing_keeps_the_cell(seed_square):
    """Remeshing the fluid alone (the eighth): the cell's elements and
    state are carried over exactly, the re-solved D differs by the
    fluid's new discretisation only"""
    from dclab_hyperlut.solver.core.surface_stretch import (
        smallest_surface_stretch)
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.shape import measure
    model, _, soft = seed_square
    new = remesh_fluid(model, centre=False)
    moved = measure(new).shape
    # the surface's stretch from the stress-free sphere, through the
    # reference map: the cell's state is the same
    assert smallest_surface_stretch(new) == pytest.approx(
        smallest_surface_stretch(model), abs=2e-3)
    print("transferred: D", moved.deform / soft.shape.deform - 1, "volume",
          moved.volume / soft.shape.volume - 1)
    assert moved.volume == pytest.approx(soft.shape.volume, rel=1e-9)
    # the remeshed model's outline comes from the interface's faces, the
    # original's from sections of the curved sphere mesh
    assert moved.deform == pytest.approx(soft.shape.deform, rel=1e-3)
    # valid; not near 1: the straight new fluid tets meet the cell's
    # curved faces, the curvature is spread into the fluid (measured 0.67)
    assert new.min_jacobian() > 0.5
    # the cell's mean axial displacement from the stress-free sphere,
    # which the cell speed's row holds at zero, is carried over; the new
    # mesh's own displacement (the curvature on the edges) has a mean
    ng = new.ng
    d = new.gf.components[2]
    cell = new.mesh.Materials("cell")
    volume = ng.Integrate(ng.CF(1.0), new.mesh, definedon=cell)
    from_sphere = ng.Integrate(new._axial_displacement(d), new.mesh,
                               definedon=cell) / volume
    own = ng.Integrate(d[0], new.mesh, definedon=cell) / volume
    print("mean axial displacement [um]: from the sphere", from_sphere,
          "of the new mesh", own)
    assert abs(from_sphere) < 1e-9 * model.scene.radius
    assert abs(own) > 1e3 * abs(from_sphere)
    rep = new.newton(maxit=30)
    assert rep.converged and rep.iterations <= 8
    after = measure(new).shape
    print("D after / before", after.deform / soft.shape.deform,
          "Newton", rep.iterations)
    # measured -1.9 % (coarse): the fluid's new discretisation, within
    # the coarse preset's own error (5-10 % in D at 5 kPa, docs/solver-cost.md)
    assert after.deform == pytest.approx(soft.shape.deform, rel=0.02)
    assert after.volume == pytest.approx(soft.shape.volume, rel=1e-6)
    # the old model is left as it was
    assert measure(model).shape.deform == pytest.approx(soft.shape.deform,
                                                        rel=1e-12)


@pytest.mark.slow
def test_fluid_remeshing_centres_the_interface_edges(seed_square):
    """Remeshing with the interface edges' midpoint nodes moved to the
    middle of their curves: a fresh fluid mesh closer to straight, the
    cell's state carried over up to the curves' interpolation error, the
    re-solved D that of the exact transfer"""
    from dclab_hyperlut.solver.square.remesh.cell_topology import (
        CellTopology3D, cell_nodal_values)
    from dclab_hyperlut.solver.square.remesh.midpoint_centring import (
        edge_offsets)
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.shape import measure
    model, _, soft = seed_square
    exact = remesh_fluid(model, centre=False)
    new = remesh_fluid(model, centre=True)
    # the fluid next to the cell's edges (measured on the coarse seed at
    # 5 kPa, smallest mesh Jacobian after the flow's re-solve: 0.709
    # against 0.677; medium, 1.5 kPa: 0.778 against 0.539)
    assert new.min_jacobian() > exact.min_jacobian() + 0.01
    along = []  # largest offset of a midpoint node along its chord
    for m in (exact, new):
        topo = CellTopology3D(m.mesh)
        along.append(np.max(np.abs(edge_offsets(
            topo.tets, cell_nodal_values(m, topo)["x"],
            topo.faces["interface"], along=True))))
    moved = measure(new).shape
    print("centred: J", new.min_jacobian(), "against", exact.min_jacobian(),
          "volume", moved.volume / soft.shape.volume - 1,
          "largest offset along the chord", along)
    # measured 0.020 of the edge before, 6e-16 after
    assert along[0] > 0.01 and along[1] < 1e-9
    # the curves' P2 interpolation error (measured: volume -1.1e-6)
    assert moved.volume == pytest.approx(soft.shape.volume, rel=1e-5)
    assert moved.deform == pytest.approx(soft.shape.deform, rel=1e-2)
    for m in (exact, new):
        rep = m.newton(maxit=30)
        assert rep.converged and rep.iterations <= 8
    d_new, d_exact = measure(new).shape.deform, measure(exact).shape.deform
    print("D centred / exact transfer", d_new / d_exact)
    # measured 0.99959 (medium, 1.5 kPa: 0.9992)
    assert d_new == pytest.approx(d_exact, rel=2e-3)


@pytest.mark.slow
def test_square_continuation_remeshes(monkeypatch, seed_square):
    """The continuation remeshes the square channel's fluid (forced at
    the first step here) and ends at the same state as without"""
    from dclab_hyperlut.solver import simulate
    from dclab_hyperlut.solver.core import continuation as solver_run
    monkeypatch.setattr(solver_run, "REMESH_JACOBIAN", 0.999)
    monkeypatch.setattr(solver_run, "MAX_REMESH", 1)
    _, _, soft = seed_square
    res = simulate(Scene(geometry="square", emodulus=5.0,
                         resolution="coarse"))
    assert res.converged and res.remeshings == 1
    print("D remeshed / not", res.deform / soft.shape.deform)
    assert res.deform == pytest.approx(soft.shape.deform, rel=0.02)
    assert res.volume == pytest.approx(soft.shape.volume, rel=1e-6)
    # measured after a remeshing on the interface's faces: the shear
    # close to the first mesh's (the peak pressure moves with the coarse
    # fluid mesh by about 10 %: test_remeshed_stresses)
    from dclab_hyperlut.solver.square.surface_stress import surface_stresses
    first = surface_stresses(seed_square[0])
    assert res.peak_surface_shear == pytest.approx(first.peak_shear,
                                                   rel=0.03)
    # the surface's smallest stretch, through the reference map: the
    # first mesh's state gives the same
    from dclab_hyperlut.solver.core.surface_stretch import (
        smallest_surface_stretch)
    model, _, _ = seed_square
    assert res.min_surface_stretch == pytest.approx(
        smallest_surface_stretch(model), abs=5e-3)
    assert res.min_surface_stretch < 0.99


def test_simulate_square_cli_json(capsys):
    """The command line runs the square channel: one JSON line, the
    cell's volume kept, a small deformation (at the continuation's rigid
    start, 1000 kPa, in a Newtonian medium: one Stokes solve; the
    continuation and the power law are tested above)"""
    import json
    code = cli.main(["simulate", "--geometry", "square", "--radius", "3",
                     "--emodulus", "1000", "--viscosity", "15",
                     "--resolution", "coarse", "--json"])
    captured = capsys.readouterr()
    out = captured.out.strip().splitlines()
    assert code == 0 and len(out) == 1
    # progress on stderr, units in the record
    assert "rigid start at E = 1000 kPa" in captured.err
    rec = json.loads(out[0])
    assert rec["units"]["volume"] == "um^3"
    assert rec["units"]["cell_speed"] == "m/s"
    assert rec["converged"] is True
    assert rec["scene"]["geometry"] == "square"
    assert rec["volume"] == pytest.approx(4 / 3 * np.pi * 27, rel=2e-3)
    assert 0 < rec["deform"] < 1e-3
    assert rec["peak_surface_pressure"] > 0 and rec["peak_surface_shear"] > 0
    assert 0.99 < rec["min_surface_stretch"] <= 1.0 + 1e-6


@pytest.mark.parametrize("resolution, imbalance", [
    ("coarse", 0.08), pytest.param("medium", 0.02, marks=pytest.mark.slow)])
def test_square_surface_stresses(resolution, imbalance, request):
    """Force balance of the fluid's traction on the force-free stiff
    cell (measured: 6 % of the pressure force's scale at coarse, 0.8 % at
    medium), and the current surface area"""
    from dclab_hyperlut.solver.square.surface_stress import surface_stresses
    model = (request.getfixturevalue("stiff_sphere_coarse")
             if resolution == "coarse" else _stiff_sphere(resolution))
    st = surface_stresses(model, n_theta=80, n_phi=16)
    assert np.sum(st.weights) == pytest.approx(4 * np.pi * 16, rel=1e-3)
    theta = np.repeat((np.arange(80) + 0.5) * np.pi / 80, 16)
    scale = np.sum(np.abs(st.pressure * np.cos(theta)) * st.weights)
    assert abs(st.axial_force()) < imbalance * scale
    assert st.peak_pressure > 0 and st.peak_shear > 0


def test_face_stresses_on_the_first_and_a_remeshed_mesh(seed_square):
    """The interface faces' sampling of the stresses: on the first mesh
    the peaks of the sphere's grid (measured -1.6 % pressure, -0.1 %
    shear with 33 faces at coarse), on a remeshed mesh the current area
    and the force balance (measured 2 % of the traction's scale)"""
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.surface_stress import (face_stresses,
                                                             surface_stresses)
    model, _, _ = seed_square
    grid, faces = surface_stresses(model), face_stresses(model, order=5)
    assert np.sum(faces.weights) == pytest.approx(np.sum(grid.weights),
                                                  rel=1e-3)
    assert faces.peak_pressure == pytest.approx(grid.peak_pressure,
                                                rel=0.03)
    assert faces.peak_shear == pytest.approx(grid.peak_shear, rel=0.01)
    new = remesh_fluid(model)
    assert new.newton(maxit=30).converged
    st = face_stresses(new, order=5)
    assert np.sum(st.weights) == pytest.approx(np.sum(grid.weights),
                                               rel=1e-3)
    scale = np.sum(np.abs(st.traction_x) * st.weights)
    assert abs(st.axial_force()) < 0.03 * scale


@pytest.mark.slow
def test_remeshed_stresses():
    """Medium seed cell at 3 kPa: the peaks on a remeshed mesh against
    the first mesh's (measured +0.0 % pressure, -1.5 % shear)"""
    from dclab_hyperlut.solver.square.geometry import REMESHED_STRESS_ORDER
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.surface_stress import (face_stresses,
                                                             surface_stresses)
    model = SquareFSI(Scene(geometry="square", emodulus=1000.0,
                            resolution="medium"))
    assert model.stiff_start().converged
    model.set_emodulus(3.0)
    assert model.newton(maxit=30).converged
    first = surface_stresses(model)
    new = remesh_fluid(model)
    assert new.newton(maxit=30).converged
    st = face_stresses(new, order=REMESHED_STRESS_ORDER)
    assert st.peak_pressure == pytest.approx(first.peak_pressure, rel=5e-3)
    assert st.peak_shear == pytest.approx(first.peak_shear, rel=0.02)


@pytest.mark.parametrize("domain", ["eighth", "quarter"])
def test_wall_sizes_follow_the_gap(domain):
    """The wall's element size is the gap's at the narrowest point and
    grows with the local distance to the cell, up to the cell's size;
    on the quarter both walls get it (r = 9 um in W = 20 um, medium)"""
    from dclab_hyperlut.solver.square.mesh import wall_sizes
    spec = MeshSpec3D.from_preset(10.0, 9.0, "medium")
    assert spec.h_wall < spec.h_cell
    pts = wall_sizes(spec, domain)
    x, y, z, h = pts.T
    on_y = np.isclose(y, 10.0)
    assert on_y.all() if domain == "eighth" else on_y.sum() == len(pts) / 2
    # the narrowest gap, 1 um, has h_wall; elsewhere h = h_wall * gap / 1
    gap = np.sqrt(x**2 + y**2 + z**2) - 9.0
    np.testing.assert_allclose(h, spec.h_wall * gap / 1.0, rtol=1e-12)
    assert h.min() == pytest.approx(spec.h_wall, rel=1e-12)
    assert h.max() < spec.h_cell
    # every wall point nearer than the cap is covered, to a grid step
    assert gap.max() > (spec.h_cell / spec.h_wall - 1.5) * 1.0
    # a small cell (the gap's size is the cell's) needs no points
    small = MeshSpec3D.from_preset(10.0, 3.0, "medium")
    assert len(wall_sizes(small, domain)) == 0


def test_weak_bending_keeps_the_state_and_survives_remeshing(seed_square):
    """A vanishing bending stiffness (beta = 1e-4, l = 1 um) gives the
    unregularised D at 5 kPa to 1e-4; after a fluid remeshing the
    director's mirror edges exist, it follows the transferred state and
    Newton's method converges as without bending"""
    from dclab_hyperlut.solver.core.surface_bending import SurfaceBending
    from dclab_hyperlut.solver.square.mesh import INTERFACE_MIRRORS
    from dclab_hyperlut.solver.square.model import SquareFSI
    from dclab_hyperlut.solver.square.remesh.remesh_fluid import remesh_fluid
    from dclab_hyperlut.solver.square.shape import measure
    _, _, soft = seed_square
    model = SquareFSI(Scene(geometry="square", emodulus=1000.0,
                            resolution="coarse",
                            bending=SurfaceBending(1e-4, 1.0)))
    assert model.stiff_start().converged
    model.set_emodulus(5.0)
    assert model.newton(maxit=30).converged
    bent = measure(model).shape.deform
    assert bent == pytest.approx(soft.shape.deform, rel=1e-4)
    new = remesh_fluid(model, centre=False)
    assert {INTERFACE_MIRRORS["mirror_z"], INTERFACE_MIRRORS["mirror_d"]} \
        <= set(new.mesh.GetBBoundaries())
    rep = new.newton(maxit=30)
    assert rep.converged and rep.iterations <= 8
    # the remeshing's own change of D, as without bending (-1.9 %)
    assert measure(new).shape.deform == pytest.approx(bent, rel=0.02)


def test_rim_band_refines_the_rear_rim_only():
    """A rim band (r/9 at 95-135 degrees from the flow direction on the
    medium mesh): the interface's edges there at most 1.15 h_rim
    (median), elsewhere near h_cell; the presets have none"""
    import dataclasses

    from dclab_hyperlut.solver.square.mesh import PRESETS_3D, RIM_BAND
    for preset in PRESETS_3D:
        assert MeshSpec3D.from_preset(10.0, 7.82, preset).h_rim is None
    spec = dataclasses.replace(MeshSpec3D.from_preset(10.0, 7.82, "medium"),
                               h_rim=7.82 / 9)
    mesh = square_mesh(spec)
    pts = np.array([v.point for v in mesh.vertices])
    length, polar = [], []
    for el in mesh.Elements(ng.BND):
        if el.mat != "interface":
            continue
        vs = [v.nr for v in el.vertices]
        for a, b in ((0, 1), (1, 2), (2, 0)):
            pa, pb = pts[vs[a]], pts[vs[b]]
            c = 0.5 * (pa + pb)
            length.append(np.linalg.norm(pa - pb))
            polar.append(np.degrees(np.arccos(c[0] / np.linalg.norm(c))))
    length, polar = np.array(length), np.array(polar)
    rim = (polar > RIM_BAND[0] + 5) & (polar < RIM_BAND[1] - 5)
    front = polar < 60
    assert np.median(length[rim]) < 1.15 * spec.h_rim
    assert np.median(length[front]) > 0.75 * spec.h_cell


@pytest.mark.parametrize("domain", ["eighth", "quarter"])
def test_interface_mirror_edges_are_named(domain):
    """The edges where the cell's surface meets a mirror: half circles
    of the cell's radius, named after the mirror"""
    from dclab_hyperlut.solver.square.mesh import INTERFACE_MIRRORS
    spec = MeshSpec3D.from_preset(10.0, 7.82, "coarse")
    mesh = square_mesh(spec, domain)
    names = {"eighth": ("mirror_z", "mirror_d"),
             "quarter": ("mirror_y", "mirror_z")}[domain]
    for name in names:
        edge = INTERFACE_MIRRORS[name]
        assert edge in set(mesh.GetBBoundaries())
        length = ng.Integrate(ng.CF(1.0), mesh, ng.BBND,
                              definedon=mesh.BBoundaries(edge))
        assert length == pytest.approx(np.pi * 7.82, rel=1e-3)


def test_surface_stretches_of_prescribed_displacements():
    """The square channel's in-surface stretch on the first mesh against
    analytical values: 1 on the stress-free sphere, a for a uniform
    dilation by a, and for an axial compression by c the meridional
    stretch sqrt((c sin th)^2 + cos^2 th) with the hoop stretch 1"""
    from dclab_hyperlut.solver.core.surface_stretch import surface_stretches
    from dclab_hyperlut.solver.square.model import SquareFSI
    model = SquareFSI(Scene(geometry="square", resolution="coarse"))
    st = surface_stretches(model)
    assert st.smallest == pytest.approx(1.0, abs=1e-12)
    d = model.gf.components[2]
    d.Set(ng.CF((0.1 * ng.x, 0.1 * ng.y, 0.1 * ng.z)))
    st = surface_stretches(model)
    assert st.smallest == pytest.approx(1.1, abs=1e-12)
    d.Set(ng.CF((-0.2 * ng.x, 0, 0)))
    st = surface_stretches(model)
    th = np.radians(st.polar)
    assert st.meridional == pytest.approx(
        np.sqrt((0.8 * np.sin(th))**2 + np.cos(th)**2), abs=1e-12)
    assert st.hoop == pytest.approx(1.0, abs=1e-12)
    assert st.smallest == pytest.approx(np.minimum(st.meridional, 1.0),
                                        abs=1e-12)


def test_smallest_surface_stretch_of_prescribed_displacements():
    """The smallest stretch over the interface's quadrature points (what
    a run records): 1 on the stress-free sphere, a for a uniform
    dilation by a, c for an axial compression by c (the meridional
    stretch at the equator)"""
    from dclab_hyperlut.solver.core.surface_stretch import (
        smallest_surface_stretch)
    from dclab_hyperlut.solver.square.model import SquareFSI
    model = SquareFSI(Scene(geometry="square", resolution="coarse"))
    assert smallest_surface_stretch(model) == pytest.approx(1.0, abs=1e-3)
    d = model.gf.components[2]
    d.Set(ng.CF((0.1 * ng.x, 0.1 * ng.y, 0.1 * ng.z)))
    assert smallest_surface_stretch(model) == pytest.approx(1.1, abs=1e-3)
    d.Set(ng.CF((-0.2 * ng.x, 0, 0)))
    assert smallest_surface_stretch(model) == pytest.approx(0.8, abs=5e-3)

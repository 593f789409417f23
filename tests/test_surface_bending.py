"""The cell surface's bending stiffness (solver.core.surface_bending)"""
import functools
import json
import math
import pathlib

import numpy as np
import pytest

from dclab_hyperlut.solver.campaign.store import (read_runs, run_key,
                                                  scene_from_dict)
from dclab_hyperlut.solver.core.scene import Scene
from dclab_hyperlut.solver.core.surface_bending import SurfaceBending

STORES = pathlib.Path(__file__).parent.parent / "lut_data" / "stores"


def test_unregularised_keys_are_the_stored_ones():
    """A scene without bending has the key its runs were stored with"""
    runs = read_runs(STORES / "HE-3D-NGS-26-medium-v2.h5").head(20)
    for key, scene in zip(runs["key"], runs["scene"]):
        assert "bending" not in json.loads(scene)
        assert run_key(scene_from_dict(scene)) == key


def test_bending_is_part_of_the_scene_and_its_key():
    plain = Scene(geometry="square")
    bent = plain.with_(bending=SurfaceBending(0.1, 0.8))
    again = scene_from_dict(json.dumps(bent.as_dict()))
    assert again == bent
    assert again.bending == SurfaceBending(0.1, 0.8)
    assert run_key(bent) != run_key(plain)
    assert run_key(bent) != run_key(
        plain.with_(bending=SurfaceBending(0.2, 0.8)))


@pytest.mark.parametrize("strength, length", [(0, 1), (-1, 1), (1, 0),
                                              (math.nan, 1), (1, math.inf)])
def test_bad_bending_is_refused(strength, length):
    with pytest.raises(ValueError, match="SurfaceBending"):
        SurfaceBending(strength, length)
    with pytest.raises(ValueError, match="bending"):
        Scene(bending=(1.0, 1.0))


@functools.lru_cache
def _sphere(radius: float, maxh: float):
    ng = pytest.importorskip("ngsolve")
    from netgen import occ
    ball = occ.Sphere(occ.Pnt(0, 0, 0), radius)
    ball.faces.name = "interface"
    mesh = ng.Mesh(occ.OCCGeometry(ball).GenerateMesh(maxh=maxh))
    mesh.Curve(2)
    return mesh


def _minimise(director, energy) -> None:
    """The `director` (GridFunction) that minimises `energy` (a form of
    its space's trial function): quadratic in the director, one Newton
    step is its minimum, a second one removes round-off"""
    import ngsolve as ng
    space = director.space
    form = ng.BilinearForm(space)
    form += ng.Variation(energy)
    for _ in range(2):
        res = director.vec.CreateVector()
        form.Apply(director.vec, res)
        form.AssembleLinearization(director.vec)
        director.vec.data -= form.mat.Inverse(space.FreeDofs(),
                                              inverse="umfpack") * res


def _energy(mesh, bending, displacement, director=None, reference=None):
    """The bending energy [Pa um^3] of `displacement` (a CF of the
    position), with the director that minimises it (or `director`), the
    stress-free positions `reference` (a CF; default: the mesh)"""
    import ngsolve as ng

    from dclab_hyperlut.solver.core.surface_bending import (
        deformed_normal, identity_map, surface_bending_energy)
    D = ng.VectorH1(mesh, order=2)
    A = ng.VectorH1(mesh, order=2, definedon=mesh.Boundaries("interface"))
    d = ng.GridFunction(D)
    d.Set(displacement)
    a = ng.GridFunction(A)
    X = identity_map(mesh)
    if reference is not None:
        X.Set(reference)
    mu = 1.0
    ds = ng.ds(definedon=mesh.Boundaries("interface"), bonus_intorder=2)
    if director is None:
        a.Set(deformed_normal(d, X), definedon=mesh.Boundaries("interface"))
        _minimise(a, surface_bending_energy(bending, mu, d, A.TrialFunction(),
                                            X) * ds)
    else:
        a.Set(director, definedon=mesh.Boundaries("interface"))
    return ng.Integrate(surface_bending_energy(bending, mu, d, a, X)
                        * ds, mesh)


def test_dilated_sphere_has_koiters_energy():
    """A sphere dilated from r to s r: the exact minimum over a uniform
    director c N of ``B/2 (2 (s c - 1)^2 / r^2 + (c - 1)^2 / l^2) 4 pi
    r^2``, to 1e-4 at three elements per radius (measured 1.2e-5); the
    error falls faster than h^2"""
    import ngsolve as ng
    r, s = 2.0, 1.2
    bend = SurfaceBending(1.0, 0.5)
    B, l = bend.stiffness(1.0), bend.length
    c = (2 * s / r**2 + 1 / l**2) / (2 * s**2 / r**2 + 1 / l**2)
    exact = 0.5 * B * (2 * (s * c - 1)**2 / r**2
                       + (c - 1)**2 / l**2) * 4 * math.pi * r**2
    x = ng.CF((ng.x, ng.y, ng.z))
    errors = [abs(_energy(_sphere(r, h), bend, (s - 1) * x) / exact - 1)
              for h in (r / 2, r / 3)]
    assert errors[-1] < 1e-4
    assert errors[1] < errors[0] * (2 / 3)**2


def test_remeshed_dilated_sphere_has_the_same_energy():
    """The dilated sphere meshed as it is deformed (radius s r, the
    stress-free positions x / s, no displacement), as after a remeshing:
    the energy of the dilation from the stress-free sphere, to 1e-6"""
    import ngsolve as ng
    r, s = 2.0, 1.2
    bend = SurfaceBending(1.0, 0.5)
    x = ng.CF((ng.x, ng.y, ng.z))
    first = _energy(_sphere(r, r / 3), bend, (s - 1) * x)
    remeshed = _energy(_sphere(s * r, s * r / 3), bend, 0 * x,
                       reference=x / s)
    assert remeshed == pytest.approx(first, rel=1e-6)


def test_rigid_rotation_costs_nothing():
    """Objective: a rigid rotation by 30 degrees with the rotated normal
    as director costs below 1e-3 of the 20 % dilation's energy"""
    import ngsolve as ng
    r = 2.0
    bend = SurfaceBending(1.0, 0.5)
    mesh = _sphere(r, r / 3)
    t = math.radians(30)
    Q = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)],
                  [0, math.sin(t), math.cos(t)]])
    x = ng.CF((ng.x, ng.y, ng.z))
    Qm = ng.CF(tuple(Q.ravel()), dims=(3, 3))
    rotated = _energy(mesh, bend, Qm * x - x, Qm * x / ng.Norm(x))
    dilated = _energy(mesh, bend, 0.2 * x)
    assert abs(rotated) < 1e-3 * dilated


def _disc(radius: float, maxh: float):
    """The meridian half disc of a sphere (x, r >= 0), its arc named
    "interface", curved to order 2"""
    ng = pytest.importorskip("ngsolve")
    from netgen.geom2d import SplineGeometry
    geo = SplineGeometry()
    pts = [geo.AppendPoint(*p) for p in
           [(radius, 0), (radius, radius), (0, radius), (-radius, radius),
            (-radius, 0)]]
    geo.Append(["spline3", pts[0], pts[1], pts[2]], bc="interface")
    geo.Append(["spline3", pts[2], pts[3], pts[4]], bc="interface")
    geo.Append(["line", pts[4], pts[0]], bc="axis")
    mesh = ng.Mesh(geo.GenerateMesh(maxh=maxh))
    mesh.Curve(2)
    return mesh


def test_axisymmetric_dilated_sphere_has_koiters_energy():
    """The meridian plane's energy (hoop curvature added, weighted with
    the radius): per radian, 1 / (2 pi) of the 3D sphere's, to 1e-4 at
    four elements per radius (measured 3.4e-5)"""
    import ngsolve as ng

    from dclab_hyperlut.solver.core.surface_bending import (
        deformed_normal, identity_map, surface_bending_energy)
    r, s = 2.0, 1.2
    bend = SurfaceBending(1.0, 0.5)
    B, l = bend.stiffness(1.0), bend.length
    c = (2 * s / r**2 + 1 / l**2) / (2 * s**2 / r**2 + 1 / l**2)
    exact = 0.5 * B * (2 * (s * c - 1)**2 / r**2
                       + (c - 1)**2 / l**2) * 2 * r**2
    mesh = _disc(r, r / 4)
    d = ng.GridFunction(ng.VectorH1(mesh, order=2))
    d.Set((s - 1) * ng.CF((ng.x, ng.y)))
    X = identity_map(mesh)
    A = ng.VectorH1(mesh, order=2, definedon=mesh.Boundaries("interface"))
    a = ng.GridFunction(A)
    a.Set(deformed_normal(d, X, 2), definedon=mesh.Boundaries("interface"))
    ds = ng.ds(definedon=mesh.Boundaries("interface"), bonus_intorder=2)
    _minimise(a, surface_bending_energy(bend, 1.0, d, A.TrialFunction(), X,
                                        axisymmetric=True) * ds)
    energy = ng.Integrate(surface_bending_energy(
        bend, 1.0, d, a, X, axisymmetric=True) * ds, mesh)
    assert energy == pytest.approx(exact, rel=1e-4)

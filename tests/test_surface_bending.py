"""The cell surface's bending stiffness (solver.core.surface_bending)"""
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


def _sphere(radius: float, maxh: float):
    ng = pytest.importorskip("ngsolve")
    from netgen import occ
    ball = occ.Sphere(occ.Pnt(0, 0, 0), radius)
    ball.faces.name = "interface"
    mesh = ng.Mesh(occ.OCCGeometry(ball).GenerateMesh(maxh=maxh))
    mesh.Curve(2)
    return mesh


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
        trial = A.TrialFunction()
        form = ng.BilinearForm(A)
        form += ng.Variation(surface_bending_energy(bending, mu, d, trial,
                                                    X) * ds)
        a.Set(deformed_normal(d, X), definedon=mesh.Boundaries("interface"))
        # quadratic in the director: one Newton step is its minimum
        for _ in range(2):
            res = a.vec.CreateVector()
            form.Apply(a.vec, res)
            form.AssembleLinearization(a.vec)
            a.vec.data -= form.mat.Inverse(A.FreeDofs(),
                                           inverse="umfpack") * res
    else:
        a.Set(director, definedon=mesh.Boundaries("interface"))
    return ng.Integrate(surface_bending_energy(bending, mu, d, a, X)
                        * ds, mesh)


def test_dilated_sphere_has_koiters_energy():
    """A sphere dilated from r to s r: the exact minimum over a uniform
    director c N of ``B/2 (2 (s c - 1)^2 / r^2 + (c - 1)^2 / l^2) 4 pi
    r^2``, to 1 % at eight elements per radius; the error falls with h"""
    import ngsolve as ng
    r, s = 2.0, 1.2
    bend = SurfaceBending(1.0, 0.5)
    B, l = bend.stiffness(1.0), bend.length
    c = (2 * s / r**2 + 1 / l**2) / (2 * s**2 / r**2 + 1 / l**2)
    exact = 0.5 * B * (2 * (s * c - 1)**2 / r**2
                       + (c - 1)**2 / l**2) * 4 * math.pi * r**2
    x = ng.CF((ng.x, ng.y, ng.z))
    errors = [abs(_energy(_sphere(r, h), bend, (s - 1) * x) / exact - 1)
              for h in (r / 2, r / 4, r / 8)]
    assert errors[-1] < 0.01
    assert errors[2] < errors[0] / 4


def test_remeshed_dilated_sphere_has_the_same_energy():
    """The dilated sphere meshed as it is deformed (radius s r, the
    stress-free positions x / s, no displacement), as after a remeshing:
    the energy of the dilation from the stress-free sphere, to 1 %"""
    import ngsolve as ng
    r, s = 2.0, 1.2
    bend = SurfaceBending(1.0, 0.5)
    x = ng.CF((ng.x, ng.y, ng.z))
    first = _energy(_sphere(r, r / 8), bend, (s - 1) * x)
    remeshed = _energy(_sphere(s * r, s * r / 8), bend, 0 * x,
                       reference=x / s)
    assert remeshed == pytest.approx(first, rel=0.01)


def test_rigid_rotation_costs_nothing():
    """Objective: a rigid rotation by 30 degrees with the rotated normal
    as director costs below 1e-3 of the 20 % dilation's energy"""
    import ngsolve as ng
    r = 2.0
    bend = SurfaceBending(1.0, 0.5)
    mesh = _sphere(r, r / 4)
    t = math.radians(30)
    Q = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)],
                  [0, math.sin(t), math.cos(t)]])
    x = ng.CF((ng.x, ng.y, ng.z))
    Qm = ng.CF(tuple(Q.ravel()), dims=(3, 3))
    rotated = _energy(mesh, bend, Qm * x - x, Qm * x / ng.Norm(x))
    dilated = _energy(mesh, bend, 0.2 * x)
    assert abs(rotated) < 1e-3 * dilated

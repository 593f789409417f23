"""Developed flow in the square duct (needs the solver extra)

Independent references: the Newtonian series and its published constants
(Q = 0.0351443 W^4 G / eta, u_max / u_mean = 2.0963; physics note F), the
exact power-law flow in a tube, and the exact scaling Q ~ G^(1/n) of the
pure power law.
"""
import math

import numpy as np
import pytest

ng = pytest.importorskip("ngsolve")

from dclab_hyperlut.solver import Fluid, Scene  # noqa: E402
from dclab_hyperlut.solver.core.steady_fsi import flow_units
from dclab_hyperlut.solver.square import duct_flow as duct  # noqa: E402

NEWTONIAN = Fluid("newtonian", viscosity=15.0)


def test_newtonian_series_constants():
    assert duct.newtonian_flow_coefficient() == pytest.approx(0.0351443,
                                                              abs=1e-7)
    flow = duct.developed_flow(Scene(geometry="square", fluid=NEWTONIAN))
    assert flow.max_speed / flow.mean_speed == pytest.approx(2.0963,
                                                             abs=1e-4)
    # the series' own flow rate: the velocity integrated on a fine grid
    y = np.linspace(-10, 10, 801)
    yy, zz = np.meshgrid(y, y)
    w = flow.velocity(yy, zz)
    q = np.trapezoid(np.trapezoid(w, y, axis=1), y)
    assert q == pytest.approx(flow.flow_rate, rel=1e-5)
    wall = flow.velocity([10, -10, 3], [0, 3, 10])
    assert np.all(np.abs(wall) <= 1e-12 * flow.max_speed)


def test_finite_elements_against_the_series():
    scene = Scene(geometry="square", fluid=NEWTONIAN, channel_width=30,
                  flow_rate=0.16)
    series = duct.developed_flow(scene)
    fem = duct.developed_flow(scene, method="fem", h_rel=0.1)
    assert fem.pressure_gradient == pytest.approx(series.pressure_gradient,
                                                  rel=1e-6)
    rng = np.random.default_rng(1)
    y, z = rng.uniform(-15, 15, (2, 200))  # mirrored into the eighth
    np.testing.assert_allclose(fem.velocity(y, z), series.velocity(y, z),
                               rtol=1e-5, atol=1e-5 * series.max_speed)


def test_power_law_tube_exact():
    """The cross-section solver on a quarter disc against the power law's
    exact tube flow, Q = n pi R^3 / (3n + 1) (G R / (2 K))^(1/n)"""
    from netgen.geom2d import SplineGeometry
    radius = 10.94
    geo = SplineGeometry()
    pts = [geo.AppendPoint(*p) for p in [(0, 0), (radius, 0),
                                         (radius, radius), (0, radius)]]
    geo.Append(["line", pts[0], pts[1]], bc="mirror")
    geo.Append(["spline3", pts[1], pts[2], pts[3]], bc="wall")
    geo.Append(["line", pts[3], pts[0]], bc="mirror")
    mesh = ng.Mesh(geo.GenerateMesh(maxh=radius / 8))
    mesh.Curve(4)
    scene = Scene(fluid=Fluid(shear_rate_min=1e-3))
    un = flow_units(scene)
    g, q, _, _ = duct.section_flow(mesh, 4, un, un["q"], order=4)
    n, K = un["n"], un["K"]
    exact = (2 * K / radius
             * (un["q"] * (3 * n + 1) / (n * math.pi * radius**3))**n)
    assert q == pytest.approx(un["q"], rel=1e-9)
    assert g == pytest.approx(exact, rel=1e-4)


def test_power_law_scaling():
    """Without regularisation Q ~ G^(1/n) exactly"""
    fluid = Fluid(shear_rate_min=1e-3)
    g1 = duct.developed_flow(Scene(geometry="square", fluid=fluid),
                             h_rel=0.1).pressure_gradient
    g2 = duct.developed_flow(Scene(geometry="square", fluid=fluid,
                                   flow_rate=0.12),
                             h_rel=0.1).pressure_gradient
    assert g2 / g1 == pytest.approx(3**fluid.n, rel=1e-6)


def test_series_needs_a_newtonian_fluid():
    with pytest.raises(ValueError, match="Newtonian only"):
        duct.developed_flow(Scene(geometry="square"), method="series")

"""Each record quantity's scaling law (dclab_hyperlut.quantities) against
two direct simulations of the same state in two scenes"""
from __future__ import annotations

import math

import pytest

pytest.importorskip("ngsolve")

from dclab_hyperlut import quantities, scale  # noqa: E402
from dclab_hyperlut.solver import Fluid, Scene, simulate  # noqa: E402
from dclab_hyperlut.viscosity import PowerLaw  # noqa: E402

#: The store's names of the records' stresses
STORE = {"peak_pressure": "peak_surface_pressure",
         "peak_shear": "peak_surface_shear"}

#: The seed paper's power law, in both scenes (Mietke's scaling is
#: exact for the same flow index)
LAW = PowerLaw(0.4057, 0.6039)


@pytest.fixture(scope="module")
def two_scenes():
    """A cell in the 20 um channel at 0.04 uL/s, and the same state in a
    30 um channel at 0.16 uL/s: radius x 1.5, modulus x the stress
    factor (coarse preset; its far-field element size, the one size in
    um, scaled too, so that the two meshes are similar)"""
    from dclab_hyperlut.solver.cylinder import mesh
    a = Scene(radius=6.0, emodulus=2.0, resolution="coarse",
              fluid=Fluid("power-law", m=LAW.m, n=LAW.n))
    w, q = 30.0, 0.16
    factor = scale.emodulus_factor(
        20.0, w, 0.04, q, LAW.apparent_viscosity(20.0, 0.04),
        LAW.apparent_viscosity(w, q))
    b = a.with_(channel_width=w, flow_rate=q, radius=6.0 * w / 20,
                emodulus=2.0 * factor)
    first = simulate(a)
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(mesh.PRESETS, "coarse",
                   {**mesh.PRESETS["coarse"],
                    "far": mesh.PRESETS["coarse"]["far"] * w / 20})
        second = simulate(b)
    return first, second, factor


@pytest.mark.parametrize("name", [q for q in quantities.QUANTITIES
                                  if q != "radius"])
def test_each_law_maps_one_scene_onto_the_other(two_scenes, name):
    """The quantity of the 30 um run is the 20 um run's times the law's
    factor, to 1e-5 (measured: 8.5e-7 at most, the strain along the
    flow; the meshes are similar and the solves converge to 1e-9)"""
    ra, rb, stress = two_scenes
    assert ra.converged and rb.converged
    law = quantities.QUANTITIES[name].law
    factor = scale.quantity_factor(
        law, 20.0, 30.0, 0.04, 0.16, LAW.apparent_viscosity(20.0, 0.04),
        LAW.apparent_viscosity(30.0, 0.16))
    if name == "emodulus":
        va, vb = 2.0, rb.emodulus_reached
    else:
        va = getattr(ra, STORE.get(name, name))
        vb = getattr(rb, STORE.get(name, name))
    assert va is not None and math.isfinite(va)
    if law == "stress":
        assert factor == pytest.approx(stress, rel=1e-12)
    assert vb == pytest.approx(factor * va, rel=1e-5)

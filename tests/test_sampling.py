"""The campaign's sampling of radii and moduli"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dclab_hyperlut.solver.campaign.sampling import (R_MAX, R_MIN,
                                                     sample_emoduli,
                                                     sample_radii,
                                                     sampling_plan)


def test_sampling_equidistant_and_ranges():
    radii = sample_radii(12)
    assert np.allclose(np.diff(radii**2), np.diff(radii**2)[0])
    assert math.pi * radii[0]**2 == pytest.approx(30)
    assert math.pi * radii[-1]**2 == pytest.approx(290)
    assert (radii[0], radii[-1]) == pytest.approx((R_MIN, R_MAX))
    emod = sample_emoduli(15)
    assert np.allclose(np.diff(emod**-0.5), np.diff(emod**-0.5)[0])
    assert (emod[0], emod[-1]) == (0.3, 30.0)
    assert np.all(np.diff(emod) > 0)
    custom = sample_emoduli(4, 1.0, 16.0)
    assert custom == pytest.approx([1, 1 / (1 - 0.25)**2, 1 / 0.5**2, 16])
    plan = sampling_plan(3, 5, r_min=4, r_max=6)
    assert list(plan) == pytest.approx([4, math.sqrt(26), 6])
    for moduli in plan.values():
        assert moduli == sorted(moduli, reverse=True) and len(moduli) == 5
    assert list(sample_radii(1, 5.0, 5.0)) == [5.0]
    with pytest.raises(ValueError):
        sample_radii(0)
    with pytest.raises(ValueError):
        sample_emoduli(5, 3.0, 1.0)


def test_scene_ranges_follow_mietke_scaling():
    """The default ranges in another scene: radii with W, moduli with
    dclab's own Mietke scaling between the two scenes' viscosities"""
    from dclab.features.emodulus.scale_linear import scale_emodulus

    from dclab_hyperlut.solver.campaign.sampling import (E_MAX, E_MIN,
                                                         scene_ranges)
    from dclab_hyperlut.solver.core.scene import Fluid, Scene
    assert scene_ranges(Scene()) == pytest.approx((R_MIN, R_MAX, E_MIN,
                                                   E_MAX), rel=1e-12)
    scene = Scene(channel_width=30, flow_rate=0.16,
                  fluid=Fluid("newtonian", viscosity=5.0))
    r_min, r_max, e_min, e_max = scene_ranges(scene)
    assert (r_min, r_max) == pytest.approx((1.5 * R_MIN, 1.5 * R_MAX))
    # the seed paper's power law at 20 um, 0.04 uL/s: 6.056 mPa s
    # (HE-2D-FEM-22's and our tables' reference viscosity)
    expected = scale_emodulus(np.array([E_MIN, E_MAX]), channel_width_in=20,
                              channel_width_out=30, flow_rate_in=0.04,
                              flow_rate_out=0.16, viscosity_in=6.05629,
                              viscosity_out=5.0)
    assert (e_min, e_max) == pytest.approx(tuple(expected), rel=1e-5)

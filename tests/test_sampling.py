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

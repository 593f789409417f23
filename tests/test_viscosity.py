"""Viscosity models against dclab (live oracle) and published values"""
import warnings

from dclab.features.emodulus import viscosity as dvis
import numpy as np
import pytest

from dclab_hyperlut import viscosity as vis
from dclab_hyperlut.errors import TemperatureOutOfRangeWarning

MEDIA = ["0.49% MC-PBS", "CellCarrier", "0.59% MC-PBS", "CellCarrierB",
         "cellcarrier b", "0.83% MC-PBS", "0.8% MC-PBS", "water"]
GEOMETRIES = [(15, 0.016), (20, 0.04), (20, 0.06), (30, 0.16), (40, 0.4),
              (25.5, 0.123)]


@pytest.mark.filterwarnings("ignore::dclab.features.emodulus.viscosity."
                            "TemperatureOutOfRangeWarning")
@pytest.mark.parametrize("model", ["herold-2017", "buyukurganci-2022"])
@pytest.mark.parametrize("medium", MEDIA)
@pytest.mark.parametrize("width,flow_rate", GEOMETRIES)
def test_equals_dclab(model, medium, width, flow_rate):
    temperature = np.linspace(10, 40, 31)
    try:
        theirs = dvis.get_viscosity(medium=medium, channel_width=width,
                                    flow_rate=flow_rate,
                                    temperature=temperature, model=model)
    except NotImplementedError:
        with pytest.raises(NotImplementedError):
            vis.get_viscosity(medium, width, flow_rate, temperature, model)
        return
    ours = vis.get_viscosity(medium, width, flow_rate, temperature, model)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=0)
    # scalar temperature
    ours = vis.get_viscosity(medium, width, flow_rate, 23.5, model)
    theirs = dvis.get_viscosity(medium=medium, channel_width=width,
                                flow_rate=flow_rate, temperature=23.5,
                                model=model)
    assert np.isclose(ours, theirs, rtol=1e-9, atol=0)


def test_published_values():
    # dclab tests/test_feat_emodulus_viscosity.py, buyukurganci-2022, 24 degC
    assert np.isclose(vis.get_viscosity("0.49% MC-PBS", 20, 0.04, 24,
                                        "buyukurganci-2022"),
                      5.3024816031010324, rtol=1e-12, atol=0)
    assert np.isclose(vis.get_viscosity("0.59% MC-PBS", 20, 0.04, 24,
                                        "buyukurganci-2022"),
                      6.246173301784982, rtol=1e-12, atol=0)
    # herold-2017 table (rounded to 0.1 mPa s), 24 degC
    for (w, q), cc, ccb in [((15, 0.016), 5.8, 7.5), ((20, 0.04), 5.7, 7.3),
                            ((30, 0.16), 5.4, 6.9), ((40, 0.4), 5.3, 6.7)]:
        assert round(vis.get_viscosity("CellCarrier", w, q, 24,
                                       "herold-2017"), 1) == cc
        assert round(vis.get_viscosity("CellCarrier B", w, q, 24,
                                       "herold-2017"), 1) == ccb
    # Kestin 1978: water at 20 degC is 1.002 mPa s by construction
    assert vis.get_viscosity("water", temperature=20) == pytest.approx(1.002)


@pytest.mark.parametrize("model,temp", [("buyukurganci-2022", 21),
                                        ("buyukurganci-2022", 38),
                                        ("herold-2017", 15),
                                        ("herold-2017", 28)])
def test_temperature_out_of_range(model, temp):
    with pytest.warns(TemperatureOutOfRangeWarning):
        vis.get_viscosity("CellCarrier", 20, 0.04, temp, model)
    # dclab's filters catch ours
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", dvis.TemperatureOutOfRangeWarning)
        vis.get_viscosity("CellCarrier", 20, 0.04, temp, model)


@pytest.mark.parametrize("temp", [-1, 41])
def test_water_out_of_range(temp):
    with pytest.warns(TemperatureOutOfRangeWarning):
        vis.get_viscosity("water", temperature=temp)


def test_zero_flow_rate():
    assert np.isnan(vis.get_viscosity("CellCarrier", 20, 0, 23,
                                      "buyukurganci-2022"))
    assert np.isfinite(vis.get_viscosity("water", 20, 0, 23))


def test_fallback_deprecation():
    with pytest.warns(DeprecationWarning, match="buyukurganci-2022"):
        fallback = vis.get_viscosity("CellCarrier", 20, 0.04, 23)
    assert fallback == vis.get_viscosity("CellCarrier", 20, 0.04, 23,
                                         "herold-2017")


def test_unknown_medium_and_model():
    with pytest.raises(ValueError, match="Unknown medium 'ketchup'"):
        vis.get_viscosity("ketchup", 20, 0.04, 23, "buyukurganci-2022")
    with pytest.raises(NotImplementedError, match="Unknown viscosity model"):
        vis.get_viscosity("CellCarrier", 20, 0.04, 23, "guck-2030")


def test_power_law_uses_dclab_wall_shear_rate():
    # The seed paper's fluid, W = 20 um, Q = 0.04 uL/s:
    # gamma = 8Q/W^3 (0.6671 + 0.2121/n) = 40 733 1/s, eta = 6.056 mPa s
    fluid = vis.PowerLaw(m=0.4057, n=0.6039)
    gamma = dvis.shear_rate_square_channel(0.04, 20, 0.6039)
    assert gamma == pytest.approx(40733, rel=1e-4)
    assert fluid.apparent_viscosity(20, 0.04) == pytest.approx(
        0.4057 * gamma**(0.6039 - 1) * 1e3, rel=1e-12)
    assert fluid.apparent_viscosity(20, 0.04) == pytest.approx(6.056,
                                                               abs=5e-4)
    # Newtonian limit n = 1: eta = m
    assert vis.PowerLaw(m=0.006, n=1).apparent_viscosity(30, 0.16) == \
        pytest.approx(6.0, rel=1e-12)
    # same shear rate as buyukurganci-2022 at the same (K, n)
    kelvin = 24 + 273.15
    k = 5.70e-6 * np.exp(3379.7 / kelvin)
    n = 0.00223 * kelvin - 0.0744
    assert vis.PowerLaw(k, n).apparent_viscosity(20, 0.04) == \
        pytest.approx(6.246173301784982, rel=1e-12)
    with pytest.raises(ValueError, match="positive"):
        vis.PowerLaw(m=-1, n=0.6)
    with pytest.raises(ValueError, match="temperature"):
        vis.get_viscosity(fluid, 20, 0.04, temperature=23)

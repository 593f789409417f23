"""Bad input: NaN with a warning, or a clear exception; inputs untouched"""
import warnings

import numpy as np
import pytest

import dclab_hyperlut as dh

KW = dict(medium="0.59% MC-PBS", channel_width=20, flow_rate=0.04,
          px_um=0.34, temperature=24, lut_data="HE-3D-FEM-22",
          visc_model="buyukurganci-2022")


def ok_events(n=20):
    return np.linspace(80, 150, n), np.full(n, 0.02)


def test_nan_inf_negative_and_out_of_range_give_nan():
    area, deform = ok_events()
    area[:4] = [np.nan, np.inf, -np.inf, -50]
    deform[4:9] = [np.nan, np.inf, -0.01, 1.0, 1.5]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing beyond the NaN warning
        with pytest.warns(dh.YoungsModulusLookupTableExceededWarning,
                          match="45%"):
            emod = dh.get_emodulus(deform=deform, area_um=area, **KW)
    assert np.all(np.isnan(emod[:9]))
    assert np.all(np.isfinite(emod[9:]))


def test_inputs_never_modified():
    area, deform = ok_events()
    a0, d0 = area.copy(), deform.copy()
    dh.get_emodulus(deform=deform, area_um=area, copy=False, **KW)
    assert np.array_equal(area, a0) and np.array_equal(deform, d0)


@pytest.mark.parametrize("dtype", [np.float32, np.float64, np.int64])
def test_dtypes(dtype):
    area, deform = ok_events()
    area = np.round(area)  # exact in every dtype
    ref = dh.get_emodulus(deform=deform, area_um=area, **KW)
    emod = dh.get_emodulus(deform=deform.astype(dtype)
                           if dtype != np.int64 else deform,
                           area_um=area.astype(dtype), **KW)
    assert emod.dtype == np.float64
    # float32 rounding of the inputs only
    np.testing.assert_allclose(emod, ref, rtol=1e-5)


def test_non_contiguous_and_2d():
    area, deform = ok_events(40)
    ref = dh.get_emodulus(deform=deform, area_um=area, **KW)
    emod = dh.get_emodulus(deform=deform[::2], area_um=area[::2], **KW)
    np.testing.assert_array_equal(emod, ref[::2])
    emod2 = dh.get_emodulus(deform=deform.reshape(4, 10),
                            area_um=area.reshape(4, 10), **KW)
    np.testing.assert_array_equal(emod2, ref.reshape(4, 10))


def test_scalars_and_empty():
    e = dh.get_emodulus(deform=0.02, area_um=100.0, **KW)
    assert isinstance(e, np.ndarray) and e.shape == ()
    assert np.isfinite(e)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        empty = dh.get_emodulus(deform=[], area_um=[], **KW)
    assert empty.shape == (0,)


def test_shape_mismatch():
    with pytest.raises(ValueError, match="shape"):
        dh.get_emodulus(deform=[0.01, 0.02], area_um=[100.0], **KW)
    with pytest.raises(ValueError, match="temperature"):
        dh.get_emodulus(deform=[0.01, 0.02], area_um=[100.0, 110],
                        **{**KW, "temperature": [23, 24, 25]})


def test_non_numeric():
    with pytest.raises(TypeError, match="deform"):
        dh.get_emodulus(deform="a lot", area_um=100.0, **KW)


def test_unknown_medium_and_missing_feature():
    with pytest.raises(ValueError, match="Unknown medium 'ketchup'"):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "medium": "ketchup"})
    with pytest.raises(ValueError, match="area_um"):
        dh.get_emodulus(deform=0.02, **KW)
    with pytest.raises(ValueError, match="not both"):
        dh.get_emodulus(deform=0.02, area_um=100, volume=100, **KW)
    with pytest.raises(dh.LUTError, match="volume"):
        dh.get_emodulus(deform=0.02, volume=1000, **KW)


@pytest.mark.parametrize("key,value", [("channel_width", 0),
                                       ("channel_width", -20),
                                       ("flow_rate", 0),
                                       ("flow_rate", np.nan),
                                       ("px_um", -0.34)])
def test_bad_settings(key, value):
    with pytest.raises(ValueError, match=key):
        dh.get_emodulus(deform=0.02, area_um=100.0, **{**KW, key: value})


def test_viscosity_number_with_temperature():
    with pytest.raises(ValueError, match="temperature"):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "medium": 6.0, "visc_model": None})
    with pytest.raises(ValueError, match="medium"):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "medium": -6.0, "temperature": None,
                           "visc_model": None})


def test_temperature_out_of_range_warns():
    with pytest.warns(dh.TemperatureOutOfRangeWarning):
        e = dh.get_emodulus(deform=0.02, area_um=100.0,
                            **{**KW, "temperature": 45})
    assert np.isfinite(e)


def test_unknown_lut():
    with pytest.raises(dh.LUTError, match="Unknown LUT 'HE-4D-FEM-99'"):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "lut_data": "HE-4D-FEM-99"})
    with pytest.raises(dh.LUTError, match="identifier, a path"):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "lut_data": {"a": 1}})


def test_unknown_method():
    with pytest.raises(ValueError, match="method"):
        dh.get_emodulus(deform=0.02, area_um=100.0, method="cubic", **KW)

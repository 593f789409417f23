"""Non-finite and impossible temperatures, 0 degC, and scalar broadcasting

dclab (live) is the oracle where it gives a sane answer: dclab warns with
its TemperatureOutOfRangeWarning for ±inf but returns inf or 0, stays
silent for NaN, and raises (complex or zero-division errors) or returns
extrapolated nonsense below 0 degC. Here every such event is NaN with an
InvalidTemperatureWarning (a subclass of dclab's warning), and only
those events.
"""
import warnings

import dclab
from dclab.features.emodulus import get_emodulus as dclab_get_emodulus
from dclab.features.emodulus.viscosity import (
    TemperatureOutOfRangeWarning as DclabTemperatureOutOfRangeWarning)
import numpy as np
import pytest

import dclab_hyperlut as dh
from dclab_hyperlut.dataset import resolve_settings
from dclab_hyperlut.errors import (DatasetError, InvalidTemperatureWarning,
                                   TemperatureOutOfRangeWarning)

KW = dict(medium="0.59% MC-PBS", channel_width=20, flow_rate=0.04,
          px_um=0.34, temperature=24, lut_data="HE-3D-FEM-22",
          visc_model="buyukurganci-2022")

#: Temperatures [degC] that give no viscosity with every model
BAD = [np.inf, -np.inf, np.nan, -300.0, -273.15, -5.0]
MODELS = [("0.59% MC-PBS", "buyukurganci-2022"),
          ("0.59% MC-PBS", "herold-2017"),
          ("water", "kestin-1978")]


def only_our_warning():
    """Context: every warning an error, except the one expected"""
    cm = warnings.catch_warnings()
    cm.__enter__()
    warnings.simplefilter("error")
    warnings.simplefilter("always", InvalidTemperatureWarning)
    return cm


@pytest.mark.parametrize("medium,model", MODELS)
@pytest.mark.parametrize("temp", BAD)
def test_bad_scalar_temperature_gives_nan_with_warning(medium, model, temp):
    # dclab: inf (buyukurganci) or 0 (herold) for +inf, silent NaN for
    # NaN, a crash or nonsense below 0 degC
    cm = only_our_warning()
    try:
        with pytest.warns(InvalidTemperatureWarning,
                          match="cannot give a viscosity") as rec:
            emod = dh.get_emodulus(deform=0.02, area_um=100.0,
                                   **{**KW, "medium": medium,
                                      "visc_model": model,
                                      "temperature": temp})
    finally:
        cm.__exit__(None, None, None)
    assert emod.shape == () and np.isnan(emod)
    # one warning, not also the table's "not covered by the look-up table"
    assert len(rec) == 1
    # a filter written for dclab's warning catches ours
    assert issubclass(InvalidTemperatureWarning,
                      DclabTemperatureOutOfRangeWarning)


@pytest.mark.parametrize("temp,kind", [(np.inf, "inf"), (-np.inf, "-inf"),
                                       (np.nan, "NaN"),
                                       (-300.0, "absolute zero"),
                                       (-5.0, "frozen")])
def test_warning_names_the_problem(temp, kind):
    with pytest.warns(InvalidTemperatureWarning, match=kind):
        dh.get_emodulus(deform=0.02, area_um=100.0,
                        **{**KW, "temperature": temp})


def test_herold_at_zero_degc_is_nan():
    # herold-2017's (T/T0)^-0.866 with T in degC is infinite at 0 degC:
    # dclab raises ZeroDivisionError (inf for arrays), ours gave inf
    with pytest.warns(InvalidTemperatureWarning, match="at or below 0.0"):
        emod = dh.get_emodulus(deform=0.02, area_um=100.0,
                               **{**KW, "visc_model": "herold-2017",
                                  "temperature": 0.0})
    assert np.isnan(emod)


@pytest.mark.parametrize("medium,model,warns", [
    ("water", "kestin-1978", None),
    ("0.59% MC-PBS", "buyukurganci-2022", TemperatureOutOfRangeWarning)])
def test_zero_degc_equals_dclab(medium, model, warns):
    # 0 degC is a temperature: the lower end of kestin-1978's range (no
    # warning in dclab) and out of buyukurganci-2022's range (a warning)
    kw = {**KW, "medium": medium, "visc_model": model, "temperature": 0.0}
    deform, area = np.array([0.01, 0.02, 0.03]), np.array([80., 100, 120])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = dclab_get_emodulus(deform=deform, area_um=area, **kw)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ours = dh.get_emodulus(deform=deform, area_um=area, method="exact",
                               **kw)
    assert [w.category for w in rec] == ([warns] if warns else [])
    # exact lookup against dclab's griddata: within 1e-5 (as in
    # test_emodulus_dclab.test_dclab_reference_values)
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)


@pytest.mark.parametrize("medium,model", MODELS)
def test_per_event_temperature_only_bad_events_nan(medium, model):
    n = 12
    area = np.linspace(80, 150, n)
    deform = np.full(n, 0.02)
    temp = np.linspace(22.5, 25.5, n)
    bad = np.array([1, 4, 5, 7, 10, 11])
    temp[bad] = [np.inf, np.nan, -np.inf, -300, -5, -273.15]
    kw = {**KW, "medium": medium, "visc_model": model}
    cm = only_our_warning()
    try:
        with pytest.warns(InvalidTemperatureWarning,
                          match=f"6 of {n} events") as rec:
            emod = dh.get_emodulus(deform=deform, area_um=area,
                                   temperature=temp, method="exact",
                                   **{k: v for k, v in kw.items()
                                      if k != "temperature"})
    finally:
        cm.__exit__(None, None, None)
    # half the events NaN, yet no "not covered by the look-up table"
    assert len(rec) == 1
    good = np.setdiff1d(np.arange(n), bad)
    assert np.all(np.isnan(emod[bad]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = dclab_get_emodulus(deform=deform[good], area_um=area[good],
                                    temperature=temp[good],
                                    **{k: v for k, v in kw.items()
                                       if k != "temperature"})
    assert np.all(np.isfinite(theirs))
    np.testing.assert_allclose(emod[good], theirs, rtol=1e-5)


def test_bad_temperatures_raise_no_numpy_warnings():
    # -300 degC used to give "invalid value encountered in log", ±inf
    # "overflow"; all-NaN temperatures must not give "All-NaN slice" or
    # "Mean of empty slice"
    n = 20
    for temp in ([np.inf, -np.inf, np.nan, -300.0] * 5, np.full(n, np.nan),
                 np.full(n, np.inf), []):
        size = len(temp)
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            warnings.simplefilter("ignore", InvalidTemperatureWarning)
            for method in ("bilinear", "exact"):
                for extrapolate in (False, True):
                    emod = dh.get_emodulus(
                        deform=np.full(size, 0.02),
                        area_um=np.full(size, 100.0),
                        **{**KW, "temperature": np.asarray(temp)},
                        method=method, extrapolate=extrapolate)
                    assert np.all(np.isnan(emod))


# ---- datasets --------------------------------------------------------

def make_ds(temp=None, setup_temperature=None, medium="water", n=6):
    data = {"area_um": np.linspace(80, 130, n), "deform": np.full(n, 0.02)}
    if temp is not None:
        data["temp"] = np.asarray(temp, dtype=float)
    ds = dclab.new_dataset(data)
    ds.config["setup"]["channel width"] = 20.0
    ds.config["setup"]["flow rate"] = 0.04
    ds.config["setup"]["chip region"] = "channel"
    ds.config["setup"]["medium"] = medium
    ds.config["imaging"]["pixel size"] = 0.34
    if setup_temperature is not None:
        ds.config["setup"]["temperature"] = setup_temperature
    return ds


def test_setup_temperature_zero_is_a_temperature():
    ds = make_ds(setup_temperature=0.0)
    kw = resolve_settings(ds, lut_data="HE-3D-FEM-22")
    assert kw["temperature"] == 0.0
    assert kw["temperature_source"] == "setup:temperature"
    # water at 0 degC against dclab (kestin-1978, no warning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ours = dh.emodulus(ds, lut_data="HE-3D-FEM-22", method="exact")
    theirs = dclab_get_emodulus(deform=ds["deform"], area_um=ds["area_um"],
                                medium="water", channel_width=20.0,
                                flow_rate=0.04, px_um=0.34, temperature=0.0,
                                lut_data="HE-3D-FEM-22",
                                visc_model="kestin-1978")
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)


@pytest.mark.parametrize("medium", ["water", "0.59% MC-PBS"])
@pytest.mark.parametrize("temp", [np.inf, -np.inf, np.nan, -300.0, -5.0,
                                  "warm"])
def test_bad_temperature_argument_raises(medium, temp):
    ds = make_ds(medium=medium, setup_temperature=24.0)
    with pytest.raises(DatasetError, match=r"`temperature` argument"):
        resolve_settings(ds, lut_data="HE-3D-FEM-22", temperature=temp)


def test_bad_setup_temperature_raises():
    ds = make_ds(setup_temperature=-300.0)
    with pytest.raises(DatasetError,
                       match=r"\[setup\] 'temperature'.*absolute zero"):
        dh.emodulus(ds, lut_data="HE-3D-FEM-22")


def test_herold_zero_degc_argument_raises():
    ds = make_ds(medium="0.59% MC-PBS")
    with pytest.raises(DatasetError, match="frozen"):
        resolve_settings(ds, lut_data="HE-3D-FEM-22", temperature=0.0,
                         visc_model="herold-2017")


def test_temp_feature_with_inf_gives_nan_for_those_events():
    temp = np.array([23.0, np.inf, 24.0, -np.inf, 25.0, 24.5])
    ds = make_ds(temp=temp, medium="0.59% MC-PBS")
    with pytest.warns(InvalidTemperatureWarning, match="2 of 6 events"):
        ours = dh.emodulus(ds, lut_data="HE-3D-FEM-22", method="exact")
    assert np.all(np.isnan(ours[[1, 3]]))
    good = [0, 2, 4, 5]
    theirs = dclab_get_emodulus(deform=ds["deform"][good],
                                area_um=ds["area_um"][good],
                                medium="0.59% MC-PBS", channel_width=20.0,
                                flow_rate=0.04, px_um=0.34,
                                temperature=temp[good],
                                lut_data="HE-3D-FEM-22",
                                visc_model="buyukurganci-2022")
    np.testing.assert_allclose(ours[good], theirs, rtol=1e-5)


# ---- broadcasting ----------------------------------------------------

def test_scalar_area_broadcasts_against_deform():
    deform = np.array([0.01, 0.015, 0.02, 0.03])
    theirs = dclab_get_emodulus(deform=deform, area_um=100.0, **KW)
    ours = dh.get_emodulus(deform=deform, area_um=100.0, method="exact",
                           **KW)
    assert ours.shape == deform.shape
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)


@pytest.mark.parametrize("px_um", [0, 0.34])
def test_scalar_deform_broadcasts_against_area(px_um):
    area = np.array([80.0, 100.0, 120.0, 140.0])
    kw = {**KW, "px_um": px_um}
    # dclab broadcasts a scalar deform without the pixelation correction;
    # with it, its in-place subtraction fails, so the oracle is the
    # repeated deform
    theirs = dclab_get_emodulus(deform=np.full(area.size, 0.02),
                                area_um=area, **kw)
    if not px_um:
        np.testing.assert_array_equal(
            dclab_get_emodulus(deform=0.02, area_um=area, **kw), theirs)
    ours = dh.get_emodulus(deform=0.02, area_um=area, method="exact", **kw)
    assert ours.shape == area.shape
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)


def test_scalar_events_broadcast_against_temperature():
    temp = np.array([23.0, 24.0, 25.0])
    ours = dh.get_emodulus(deform=0.02, area_um=100.0,
                           **{**KW, "temperature": temp})
    each = [dh.get_emodulus(deform=0.02, area_um=100.0,
                            **{**KW, "temperature": t}) for t in temp]
    np.testing.assert_allclose(ours, each, rtol=1e-12)


def test_arrays_of_different_shapes_still_refused():
    # only scalars broadcast: a length-1 array against many events is a
    # mistake more often than not
    with pytest.raises(ValueError, match="shape"):
        dh.get_emodulus(deform=[0.01, 0.02], area_um=[100.0], **KW)

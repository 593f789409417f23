"""get_emodulus against dclab's get_emodulus (live oracle)"""
import warnings

from dclab.features import emodulus as demod
import numpy as np
import pytest

import dclab_hyperlut as dh
from dclab_hyperlut import pxcorr

BUILTIN = ["LE-2D-FEM-19", "HE-2D-FEM-22", "HE-3D-FEM-22"]

#: dclab tests/test_feat_emodulus.py, test_lut_he_*.py: grid
#: x = linspace(0, 250, 100) (area), y = linspace(0, 0.1, 100) (deform),
#: CellCarrier, 30 um, 0.16 uL/s, px 0, 23 degC, herold-2017
REFERENCE = {
    "LE-2D-FEM-19": [1.1875799054283109, 0.5527066911133949,
                     0.4567858941760323, 1.5744560306483262,
                     0.73534561544655519, 0.60737083178222251],
    "HE-2D-FEM-22": [1.2520069112713232, 0.6442165714687615,
                     0.575373042660183, 1.638297273096505,
                     0.8191788744746755, 0.716695164528623],
    "HE-3D-FEM-22": [1.301024899951213, 0.6713689164185259, np.nan,
                     1.7172087155883002, 0.8595551172406175, np.nan],
}
REF_INDEX = [(10, 50), (50, 50), (80, 50), (10, 80), (50, 80), (80, 80)]


def scenarios(rng, count):
    """Random experiments: channel, flow rate, medium, model, temperature"""
    for _ in range(count):
        width = rng.uniform(15, 40)
        # flow rates as used: 0.04 uL/s at 20 um, scaled like W^3 (x0.5-3)
        flow_rate = 0.04 * (width / 20)**3 * rng.uniform(0.5, 3)
        px_um = rng.choice([0, rng.uniform(0.2, 0.7)])
        kind = rng.integers(5)
        if kind == 0:
            yield width, flow_rate, px_um, dict(
                medium=float(rng.uniform(1, 15)), temperature=None,
                visc_model=None)
        elif kind == 1:
            yield width, flow_rate, px_um, dict(
                medium="water", temperature=rng.uniform(5, 35),
                visc_model="kestin-1978")
        elif kind == 2:
            yield width, flow_rate, px_um, dict(
                medium=rng.choice(["CellCarrier", "0.59% MC-PBS"]),
                temperature=rng.uniform(19, 25), visc_model="herold-2017")
        else:
            medium = rng.choice(["0.49% MC-PBS", "0.59% MC-PBS",
                                 "0.83% MC-PBS"])
            yield width, flow_rate, px_um, dict(
                medium=medium, temperature=rng.uniform(22, 36),
                visc_model="buyukurganci-2022")


def events_inside(lut_id, rng, size, width, px_um):
    """Events (area_um, measured deform) inside the table's support"""
    table = dh.load_table(lut_id)
    grid = table.grid("area_um")
    a_lut = rng.uniform(table.records.area_um.min(),
                        table.records.area_um.max(), 4 * size)
    lo, hi = np.log(table.records.deform.min()), \
        np.log(table.records.deform.max())
    d = np.exp(rng.uniform(lo, hi, 4 * size))
    inside = np.isfinite(grid.evaluate_exact(a_lut, d))
    a_lut, d = a_lut[inside][:size], d[inside][:size]
    area = a_lut * (width / table.channel_width)**2
    if px_um:
        d = d + pxcorr.corr_deform_with_area_um(area, px_um)
    return area, d


@pytest.mark.parametrize("lut_id", BUILTIN)
def test_parity_random_scenarios(lut_id):
    rng = np.random.default_rng(42)
    rel_all = []
    nan_mismatch = 0
    for width, flow_rate, px_um, kw in scenarios(rng, 24):
        area, deform = events_inside(lut_id, rng, 2000, width, px_um)
        common = dict(deform=deform, area_um=area, channel_width=width,
                      flow_rate=flow_rate, px_um=px_um, lut_data=lut_id,
                      **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            ref = demod.get_emodulus(**common)
            ours = dh.get_emodulus(**common)
        nan_mismatch += np.count_nonzero(np.isnan(ours) != np.isnan(ref))
        both = np.isfinite(ours) & np.isfinite(ref)
        rel_all.append(np.abs(ours[both] / ref[both] - 1))
    rel = np.concatenate(rel_all)
    assert rel.size > 40000
    # |E/E_dclab - 1| <= 1e-3 for at least 99.9 % of the events
    assert np.mean(rel <= 1e-3) >= 0.999
    # measured: medians 1.3e-6 (HE-3D) to 3.6e-6 (LE-2D)
    assert np.median(rel) < 1e-5
    assert nan_mismatch == 0


@pytest.mark.parametrize("lut_id", BUILTIN)
def test_parity_per_event_temperature(lut_id):
    rng = np.random.default_rng(7)
    area, deform = events_inside(lut_id, rng, 5000, 30, 0.34)
    temp = rng.uniform(22, 26, area.size)
    common = dict(deform=deform, area_um=area, medium="0.59% MC-PBS",
                  channel_width=30, flow_rate=0.16, px_um=0.34,
                  temperature=temp, lut_data=lut_id,
                  visc_model="buyukurganci-2022")
    ref = demod.get_emodulus(**common)
    ours = dh.get_emodulus(**common)
    assert np.array_equal(np.isnan(ours), np.isnan(ref))
    rel = np.abs(ours / ref - 1)[np.isfinite(ref)]
    assert np.mean(rel <= 1e-3) >= 0.999
    # a per-event temperature equal everywhere equals the scalar case
    const = dh.get_emodulus(**{**common, "temperature": 23.5})
    arr = dh.get_emodulus(**{**common,
                             "temperature": np.full(area.size, 23.5)})
    np.testing.assert_allclose(arr, const, rtol=1e-12, equal_nan=True)


@pytest.mark.filterwarnings(
    "ignore::dclab.features.emodulus.YoungsModulusLookupTableExceededWarning")
@pytest.mark.parametrize("method,rtol", [("exact", 1e-5),
                                         ("bilinear", 1e-4)])
@pytest.mark.parametrize("lut_id", BUILTIN)
def test_dclab_reference_values(lut_id, method, rtol):
    x = np.linspace(0, 250, 100)
    y = np.linspace(0, 0.1, 100)
    xx, yy = np.meshgrid(x, y)
    emod = dh.get_emodulus(deform=yy, area_um=xx, medium="CellCarrier",
                           channel_width=30, flow_rate=0.16, px_um=0,
                           temperature=23, lut_data=lut_id,
                           visc_model="herold-2017", method=method)
    assert emod.shape == xx.shape
    values = [emod[ij] for ij in REF_INDEX]
    # dclab asserts np.allclose (rtol 1e-5); the bilinear grid is within
    # 1e-4 of the exact interpolant here (see docs/grid_resolution.md)
    np.testing.assert_allclose(values, REFERENCE[lut_id], rtol=rtol,
                               atol=0, equal_nan=True)
    # same NaN support as dclab on the whole grid
    ref = demod.get_emodulus(deform=yy, area_um=xx, medium="CellCarrier",
                             channel_width=30, flow_rate=0.16, px_um=0,
                             temperature=23, lut_data=lut_id,
                             visc_model="herold-2017")
    assert np.array_equal(np.isnan(emod), np.isnan(ref))


def test_dclab_sanity_numbers():
    # dclab note: HE-2D-FEM-22, 100 um^2, D 0.02, 20 um, 0.04 uL/s, 6 mPa s
    for px_um, expected in [(0, 1.15431), (0.34, 1.33905)]:
        e = dh.get_emodulus(deform=0.02, area_um=100, medium=6.0,
                            channel_width=20, flow_rate=0.04, px_um=px_um,
                            temperature=None, visc_model=None,
                            lut_data="HE-2D-FEM-22")
        assert np.ndim(e) == 0
        assert float(e) == pytest.approx(expected, abs=5e-5)


def test_extrapolation_like_dclab():
    kw = dict(deform=np.array([0.15, 0.02]), area_um=np.array([300, 100]),
              medium=6.0, channel_width=20, flow_rate=0.04, px_um=0,
              temperature=None, visc_model=None, lut_data="HE-2D-FEM-22")
    with pytest.warns(dh.ExtrapolationWarning):
        ours = dh.get_emodulus(extrapolate=True, **kw)
    with pytest.warns(demod.KnowWhatYouAreDoingWarning):
        ref = demod.get_emodulus(extrapolate=True, **kw)
    np.testing.assert_allclose(ours, ref, rtol=1e-3)
    assert ours[0] == pytest.approx(0.9215, abs=1e-4)
    with pytest.warns(dh.YoungsModulusLookupTableExceededWarning):
        assert np.isnan(dh.get_emodulus(**kw)[0])

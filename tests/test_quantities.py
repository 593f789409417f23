"""Lookup of the tables' other record quantities (`get_quantity`) and
their scaling laws to other scenes"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import dclab_hyperlut as hl
from dclab_hyperlut import errors, pxcorr, quantities, scale

from conftest import make_table


def linear(area, deform):
    """The synthetic table's columns (conftest.make_table)"""
    return 1 + 0.01 * area - 20 * deform + 2.0


@pytest.fixture(scope="module")
def table():
    """The synthetic linear table with its modulus's values also as
    inertia ratio, speed and volume: the same grid serves all four"""
    base = make_table()
    rec = base.records.copy()
    for col in ("inert_ratio", "cell_speed", "volume"):
        rec[col] = rec["emodulus"]
    return make_table(records=rec)


#: A second scene: the paper's in-silico experiment's channel and flow
W, Q = 30.0, 0.16


def events():
    rng = np.random.default_rng(3)
    return rng.uniform(80, 600, 500), rng.uniform(0.01, 0.08, 500)


@pytest.mark.parametrize("name, factor", [
    ("inert_ratio", 1.0),
    ("volume", (W / 20) ** 3),
    ("cell_speed", (Q / 0.04) * (20 / W) ** 2),
])
def test_laws_scale_the_records(table, name, factor):
    """At a 30 um channel and 0.16 uL/s the events' area maps back with
    (20/30)^2 and the quantity forward by its law: against the table's
    analytical columns to the grid's tolerance (3e-4)"""
    area, deform = events()
    delta = pxcorr.get_pixelation_delta("deform", "area_um", area, 0.34)
    ref = factor * linear(area * (20 / W) ** 2, deform - delta)
    got = hl.get_quantity(name, deform, area, channel_width=W, flow_rate=Q,
                          lut_data=table)
    np.testing.assert_allclose(got, ref, rtol=4e-4)


def test_stress_law_is_the_modulus(table):
    """A stress scales as the Young's modulus (medium and temperature
    included): get_quantity("emodulus") is get_emodulus"""
    area, deform = events()
    kw = dict(channel_width=W, flow_rate=Q, medium="0.59% MC-PBS",
              temperature=np.linspace(22, 30, area.size),
              visc_model="buyukurganci-2022", lut_data=table)
    np.testing.assert_array_equal(
        hl.get_quantity("emodulus", deform, area, **kw),
        hl.get_emodulus(deform, area, **kw))
    assert scale.quantity_factor("stress", 20, W, 0.04, Q, 6.0, 9.0) \
        == pytest.approx((Q / 0.04) * 1.5 * (20 / W) ** 3, rel=1e-15)


def test_invariants_need_no_viscosity(table):
    """A ratio does not depend on the medium: no temperature warning for
    a temperature the medium has no viscosity at"""
    area, deform = events()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = hl.get_quantity("inert_ratio", deform, area, temperature=-50,
                              channel_width=W, lut_data=table)
    assert np.all(np.isfinite(got))


def test_length_laws():
    assert scale.quantity_factor("length", 20, 30, 1, 1, 1, 1) == 1.5
    assert scale.quantity_factor("area", 20, 30, 1, 1, 1, 1) == 2.25
    assert scale.length_factor("volume", 20, 30) == 3.375
    with pytest.raises(ValueError, match="scaling law 'time'"):
        scale.quantity_factor("time", 20, 30, 1, 1, 1, 1)


def test_outside_is_nan_with_its_warning(table):
    """Outside the support: NaN, and the lookup's warning, of which the
    Young's modulus's (dclab's) is a subclass"""
    area = np.array([100.0, 5000.0, 6000.0])
    with pytest.warns(errors.LookupTableExceededWarning, match="67%"):
        got = hl.get_quantity("volume", [0.02, 0.02, 0.02], area, px_um=0,
                              lut_data=table)
    assert np.isfinite(got[0]) and np.isnan(got[1:]).all()
    assert issubclass(errors.YoungsModulusLookupTableExceededWarning,
                      errors.LookupTableExceededWarning)


def test_records_with_nan_are_left_out(table):
    """A quantity missing from some records has the hull of the others
    as its support"""
    rec = table.records.copy()
    rec.loc[rec["area_um"] > 200, "cell_speed"] = np.nan
    holes = make_table(records=rec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
        got = hl.get_quantity("cell_speed", [0.05, 0.05], [150.0, 250.0],
                              px_um=0, flow_rate=0.04, lut_data=holes)
    assert got[0] == pytest.approx(linear(150.0, 0.05), rel=4e-4)
    assert np.isnan(got[1])


def test_bad_names_are_said(table):
    with pytest.raises(KeyError, match="'stiffness' is not a record "
                                       "quantity; known: area_um"):
        hl.get_quantity("stiffness", 0.02, 100.0, lut_data=table)
    with pytest.raises(hl.LUTError, match="'HE-3D-FEM-22' has no record "
                                          "quantity 'inert_ratio'"):
        hl.get_quantity("inert_ratio", 0.02, 100.0, lut_data="HE-3D-FEM-22")
    with pytest.raises(hl.LUTError, match="no record quantity 'deform'"):
        hl.get_quantity("deform", 0.02, 100.0, lut_data=table)


def test_every_column_of_our_tables_has_a_law():
    """The shipped tables' columns are all record quantities, in their
    files' units"""
    for name in ("HE-2D-NGS-26", "HE-3D-NGS-26"):
        t = hl.load_table(name)
        for col in t.columns:
            assert col in quantities.QUANTITIES, (name, col)


def test_shipped_table_reproduces_its_records():
    """HE-3D-NGS-26's inertia ratio looked up at its own records, in its
    own scene, is the records' (NaN only on the hull)"""
    t = hl.load_table("HE-3D-NGS-26")
    area, deform = t.column("area_um"), t.column("deform")
    got = hl.get_quantity("inert_ratio", deform, area, px_um=0,
                          flow_rate=t.flow_rate, lut_data=t)
    inside = np.isfinite(got)
    assert inside.mean() > 0.98
    np.testing.assert_allclose(got[inside], t.column("inert_ratio")[inside],
                               rtol=5e-4)

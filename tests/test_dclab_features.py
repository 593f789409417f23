"""The record quantities in dclab (plugin features), in a DataFrame, and
through the recipe file DCscope loads"""
from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import dclab_hyperlut as hl
from dclab_hyperlut import dclab_features, errors, pxcorr

from conftest import make_table

BLOOD = "fmt-hdf5_image-mask-blood_2021"


def linear(area, deform):
    """The synthetic table's columns (conftest.make_table)"""
    return 1 + 0.01 * area - 20 * deform + 2.0


@pytest.fixture(scope="module")
def table_file(tmp_path_factory):
    """The synthetic linear table with every feature's quantity equal to
    its modulus (one grid for all), as an HDF5 file"""
    rec = make_table().records.copy()
    for q, _ in dclab_features.FEATURES.values():
        rec[q] = rec["emodulus"]
    path = tmp_path_factory.mktemp("tables") / "TEST-QUANT-01.h5"
    return make_table("TEST-QUANT-01", records=rec).to_hdf5(path)


@pytest.fixture
def blood(shared_rtdc, table_file):
    import dclab
    with dclab.new_dataset(shared_rtdc(BLOOD)) as ds:
        ds.config["calculation"]["emodulus lut"] = str(table_file)
        yield ds


def expected(ds, law_factor=1.0):
    """The table's analytical column at the events, Mietke-scaled to the
    measurement's channel width"""
    width = ds.config["setup"]["channel width"]
    area, deform = ds["area_um"], ds["deform"]
    delta = pxcorr.get_pixelation_delta("deform", "area_um", area,
                                        ds.config["imaging"]["pixel size"])
    return law_factor * linear(area * (20 / width) ** 2, deform - delta)


def test_plugin_features_in_dclab(blood):
    """ds["lut_..."]: the table's quantities at the events, each scaled
    by its law (analytical columns, to the grid's tolerance)"""
    width = blood.config["setup"]["channel width"]
    flow = blood.config["setup"]["flow rate"]
    for name, factor in (("lut_inert_ratio", 1.0),
                         ("lut_volume", (width / 20) ** 3),
                         ("lut_radius", width / 20),
                         ("lut_cell_speed", flow / 0.04 * (20 / width)**2)):
        assert name in blood
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
            got = blood[name]
        ref = expected(blood, factor)
        inside = np.isfinite(got)
        assert inside.sum() >= 5
        np.testing.assert_allclose(got[inside], ref[inside], rtol=4e-4)


def test_stress_features_need_the_medium(blood, table_file):
    """The stresses are scaled like the modulus: with the synthetic
    table's stress columns equal to its modulus, ds["lut_peak_pressure"]
    is get_emodulus at the dataset's [calculation] settings; without a
    medium and temperature they are unavailable, as dclab's emodulus"""
    calc = blood.config["calculation"]
    for key in ("emodulus medium", "emodulus temperature",
                "emodulus viscosity model", "emodulus viscosity"):
        calc.pop(key, None)
    blood.config["setup"].pop("temperature", None)
    assert "temp" not in blood  # this measurement has no temperatures
    assert "lut_peak_pressure" not in blood
    assert "lut_volume" in blood
    calc["emodulus medium"] = "0.49% MC-PBS"
    calc["emodulus temperature"] = 23.0
    calc["emodulus viscosity model"] = "buyukurganci-2022"
    assert "lut_peak_pressure" in blood and "lut_peak_shear" in blood
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
        got = blood["lut_peak_shear"]
        ref = hl.get_emodulus(
            blood["deform"], blood["area_um"], medium="0.49% MC-PBS",
            channel_width=blood.config["setup"]["channel width"],
            flow_rate=blood.config["setup"]["flow rate"],
            px_um=blood.config["imaging"]["pixel size"], temperature=23.0,
            visc_model="buyukurganci-2022", lut_data=str(table_file))
    assert np.isfinite(got).sum() >= 5
    np.testing.assert_array_equal(got, ref)
    # another temperature is another feature (dclab's cache follows)
    calc["emodulus temperature"] = 25.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
        warmer = blood["lut_peak_shear"]
    inside = np.isfinite(got)
    assert np.all(warmer[inside] < got[inside])


def test_dclab_tables_fall_back_to_ours(shared_rtdc):
    """dclab's tables carry the modulus alone (and are all DCscope
    offers): the features come from HE-3D-NGS-26 then, as
    get_quantity gives them"""
    import dclab
    with dclab.new_dataset(shared_rtdc(BLOOD)) as ds:
        ds.config["calculation"]["emodulus lut"] = "HE-3D-FEM-22"
        assert "lut_inert_ratio" in ds
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
            got = ds["lut_inert_ratio"]
            ref = hl.get_quantity(
                "inert_ratio", ds["deform"], ds["area_um"],
                channel_width=ds.config["setup"]["channel width"],
                flow_rate=ds.config["setup"]["flow rate"],
                px_um=ds.config["imaging"]["pixel size"],
                lut_data=dclab_features.FALLBACK_TABLE)
        np.testing.assert_array_equal(got, ref)
        assert np.isfinite(got).sum() >= 5


def test_event_quantities_frame(blood, table_file):
    """All quantities as a DataFrame with their units; a stress needs
    the medium's temperature, and says so"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", errors.LookupTableExceededWarning)
        frame = hl.event_quantities(blood, names=["inert_ratio", "volume"])
        assert list(frame.columns) == ["inert_ratio", "volume"]
        assert frame.attrs["units"] == {"inert_ratio": "", "volume": "um^3"}
        assert frame.attrs["lut"] == "TEST-QUANT-01"
        np.testing.assert_array_equal(frame["volume"], blood["lut_volume"])
        with pytest.raises(hl.DatasetError, match="no temperature"):
            hl.event_quantities(blood)
        full = hl.event_quantities(blood, temperature=23.0)
    assert "emodulus" in full.columns and len(full) == len(blood)


def test_recipe_file_as_dcscope_loads_it(shared_rtdc, table_file):
    """A fresh process imports dclab, loads the recipe file (as
    DCscope's preferences do) and gets the features and our tables"""
    script = f"""
import warnings
import dclab
feats = dclab.load_plugin_feature({str(dclab_features.RECIPE)!r})
feats += dclab.load_plugin_feature({str(dclab_features.STRESS_RECIPE)!r})
print(sorted(f.feature_name for f in feats))
from dclab.features.emodulus.load import EXTERNAL_LUTS
print("HE-3D-NGS-26" in EXTERNAL_LUTS)
with dclab.new_dataset({str(shared_rtdc(BLOOD))!r}) as ds:
    ds.config["calculation"]["emodulus lut"] = {str(table_file)!r}
    warnings.simplefilter("ignore")
    print(int(sum(ds["lut_volume"] > 0)))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split("\n")
    assert lines[0] == str(sorted(dclab_features.FEATURES))
    assert lines[1] == "True"
    assert int(lines[2]) >= 5

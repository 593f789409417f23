"""dclab integration: registration, ds["emodulus"], dataset-level call"""
import dclab
from dclab.features import emodulus as demod
from dclab.features.emodulus import load as dload
import numpy as np
import pytest

import dclab_hyperlut as dh

from conftest import make_table


@pytest.fixture
def registered(tmp_path, monkeypatch):
    """A synthetic table registered with dclab (unregistered afterwards)"""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    table = make_table("TEST-REG-01")
    path = table.to_hdf5(tmp_path / "TEST-REG-01.h5")
    yield path
    dload.EXTERNAL_LUTS.pop("TEST-REG-01", None)


def dict_dataset(area, deform, region="channel", **extra):
    ds = dclab.new_dataset({"area_um": area, "deform": deform, **extra})
    ds.config["setup"]["channel width"] = 20.0
    ds.config["setup"]["flow rate"] = 0.04
    ds.config["setup"]["chip region"] = region
    ds.config["setup"]["medium"] = "0.59% MC-PBS"
    ds.config["imaging"]["pixel size"] = 0.34
    return ds


def use_lut(ds, identifier):
    """dclab's [calculation] keys for ds["emodulus"] with a table"""
    ds.config["calculation"] = {
        "emodulus lut": identifier,
        "emodulus medium": "0.59% MC-PBS",
        "emodulus temperature": 24.0,
        "emodulus viscosity model": "buyukurganci-2022"}


def test_register_makes_dclab_use_our_table(registered):
    out = dh.register_with_dclab([registered])
    assert "TEST-REG-01" in dload.EXTERNAL_LUTS
    # idempotent, no error the second time
    assert dh.register_with_dclab([registered]) == out
    rng = np.random.default_rng(1)
    area = rng.uniform(60, 250, 300)
    deform = rng.uniform(0.01, 0.09, 300)
    ds = dict_dataset(area, deform)
    use_lut(ds, "TEST-REG-01")
    theirs = ds["emodulus"]
    ours = dh.get_emodulus(deform=deform, area_um=area,
                           medium="0.59% MC-PBS", channel_width=20,
                           flow_rate=0.04, px_um=0.34, temperature=24.0,
                           lut_data=registered,
                           visc_model="buyukurganci-2022", method="exact")
    assert np.count_nonzero(np.isfinite(ours)) > 250
    # dclab reads the text copy (10 significant digits)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, equal_nan=True)
    # the dataset-level call honours [calculation]; bilinear grid error
    # bound for this linear table is 5e-6 absolute (see test_table.py)
    np.testing.assert_allclose(dh.emodulus(ds), ours, rtol=0, atol=5e-6,
                               equal_nan=True)


def test_register_refuses_dclab_identifier(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = make_table("HE-3D-FEM-22").to_hdf5(tmp_path / "clash.h5")
    with pytest.raises(dh.LUTError, match="built-in"):
        dh.register_with_dclab([path])


def test_import_registers_lut_data():
    """Every table in lut_data/ is registered with dclab on import"""
    for ident in dh.catalog.lut_data_files():
        assert ident in dload.EXTERNAL_LUTS


def test_dataset_settings_from_metadata():
    rng = np.random.default_rng(2)
    area = rng.uniform(60, 200, 100)
    deform = rng.uniform(0.01, 0.05, 100)
    temp = rng.uniform(23, 25, 100)
    ds = dict_dataset(area, deform, temp=temp)
    e = dh.emodulus(ds, lut_data="HE-3D-FEM-22")
    expected = dh.get_emodulus(deform=deform, area_um=area,
                               medium="0.59% MC-PBS", channel_width=20,
                               flow_rate=0.04, px_um=0.34, temperature=temp,
                               lut_data="HE-3D-FEM-22",
                               visc_model="buyukurganci-2022")
    np.testing.assert_array_equal(e, expected)
    # arguments override
    e2 = dh.emodulus(ds, lut_data="HE-3D-FEM-22", medium=6.0,
                     flow_rate=0.08)
    expected2 = dh.get_emodulus(deform=deform, area_um=area, medium=6.0,
                                channel_width=20, flow_rate=0.08,
                                px_um=0.34, temperature=None,
                                visc_model=None, lut_data="HE-3D-FEM-22")
    np.testing.assert_array_equal(e2, expected2)


def test_dataset_refuses_reservoir():
    ds = dict_dataset(np.ones(3) * 100, np.ones(3) * 0.02,
                      region="reservoir")
    with pytest.raises(dh.DatasetError, match="reservoir"):
        dh.emodulus(ds, temperature=23)


def test_dataset_missing_metadata_and_medium():
    ds = dclab.new_dataset({"area_um": np.ones(3) * 100,
                            "deform": np.ones(3) * 0.02})
    with pytest.raises(dh.DatasetError, match="channel width"):
        dh.emodulus(ds, temperature=23)
    ds = dict_dataset(np.ones(3) * 100, np.ones(3) * 0.02)
    ds.config["setup"]["medium"] = "other"
    with pytest.raises(dh.DatasetError, match="medium 'other'"):
        dh.emodulus(ds, temperature=23)
    ds.config["setup"]["medium"] = "0.59% MC-PBS"
    with pytest.raises(dh.DatasetError, match="temperature"):
        dh.emodulus(ds)


# Real measurements -------------------------------------------------------

MEASUREMENTS = ["fmt-hdf5_fl-no-contour_2019", "fmt-hdf5_fl_2018",
                "fmt-hdf5_image-mask-blood_2021",
                "fmt-hdf5_mask-contour_2018", "fmt-hdf5_reference_2025",
                "fmt-hdf5_wide-channel_2023"]


@pytest.mark.filterwarnings(
    "ignore::dclab.features.emodulus.YoungsModulusLookupTableExceededWarning")
@pytest.mark.parametrize("lut_id", ["HE-2D-FEM-22", "HE-3D-FEM-22",
                                    "LE-2D-FEM-19"])
@pytest.mark.parametrize("stem", MEASUREMENTS)
def test_real_measurement_equals_dclab(shared_rtdc, stem, lut_id):
    with dclab.new_dataset(shared_rtdc(stem)) as ds:
        ours = dh.emodulus(ds, lut_data=lut_id, temperature=24.0,
                           visc_model="buyukurganci-2022")
        ds.config["calculation"] = {
            "emodulus lut": lut_id,
            "emodulus medium": ds.config["setup"]["medium"],
            "emodulus temperature": 24.0,
            "emodulus viscosity model": "buyukurganci-2022"}
        theirs = np.asarray(ds["emodulus"])
    assert np.array_equal(np.isnan(ours), np.isnan(theirs))
    np.testing.assert_allclose(ours, theirs, rtol=1e-3, equal_nan=True)


@pytest.mark.filterwarnings(
    "ignore::dclab.features.emodulus.YoungsModulusLookupTableExceededWarning")
def test_real_measurement_temp_feature(shared_rtdc):
    """wide_channel_issue_224: temp feature, 30 um, 0.02 uL/s (case A)"""
    expected = {  # dclab 0.73.4, see ../shared/notes/dclab.md
        "HE-2D-FEM-22": [1.47847, np.nan, 1.90425, np.nan, 1.31646,
                         0.96777, 1.80042, 1.62806],
        "HE-3D-FEM-22": [1.71198, np.nan, np.nan, np.nan, 1.47332,
                         1.05037, 2.20110, 1.92696],
        "LE-2D-FEM-19": [1.41516, np.nan, 1.82313, 2.46100, 1.26103,
                         0.95370, 1.72460, 1.55893]}
    with dclab.new_dataset(shared_rtdc("fmt-hdf5_wide-channel_2023")) as ds:
        assert "temp" in ds
        for lut_id, values in expected.items():
            e = dh.emodulus(ds, lut_data=lut_id,
                            visc_model="buyukurganci-2022")
            np.testing.assert_allclose(e[:8], values, rtol=1e-4,
                                       equal_nan=True)
            e = dh.emodulus(ds, lut_data=lut_id, method="exact",
                            visc_model="buyukurganci-2022")
            # rounded to 5 decimals; dclab computes the viscosity in float32
            # for the float32 temp feature (3e-7 relative), we in float64
            np.testing.assert_allclose(e[:8], values, rtol=0, atol=1e-5,
                                       equal_nan=True)
            ref = demod.get_emodulus(
                deform=ds["deform"], area_um=ds["area_um"],
                medium="CellCarrierB", channel_width=30,
                flow_rate=ds.config["setup"]["flow rate"],
                px_um=ds.config["imaging"]["pixel size"],
                temperature=np.asarray(ds["temp"], dtype=float),
                lut_data=lut_id, visc_model="buyukurganci-2022")
            np.testing.assert_allclose(e, ref, rtol=1e-12, equal_nan=True)


@pytest.mark.skipif("HE-2D-NGS-26" not in dh.catalog.lut_data_files(),
                    reason="the regenerated cylindrical table is not built")
def test_regenerated_table_in_dclab_against_he_2d_fem_22():
    """dclab's own ds["emodulus"] with our regenerated HE-2D-NGS-26

    Independent reference: the records of dclab's HE-2D-FEM-22, each a
    COMSOL run of the same scene. Looked up in ours by dclab in the
    table's reference conditions (no pixelation correction, scaling the
    identity), every 4th record with D > 5e-4: 99.5 % of them inside
    ours, median |E/E_ref - 1| 0.27 %, 95th percentile 0.84 % (all
    records: the same,
    ``validation/table_vs_reference.py``; the issue asks for 1 % and
    3 %). And ds["emodulus"] with our table equals our plugin's lookup.
    """
    table = dh.catalog.load_table("HE-2D-NGS-26")
    ref, _ = dload.load_lut("HE-2D-FEM-22")
    ref = ref[ref[:, 1] > 5e-4][::4]  # 4098 of them, for speed
    ours = demod.get_emodulus(
        area_um=ref[:, 0], deform=ref[:, 1],
        medium=table.reference_viscosity, channel_width=20,
        flow_rate=0.04, px_um=0, temperature=None, visc_model=None,
        lut_data="HE-2D-NGS-26")
    inside = np.isfinite(ours)
    assert inside.mean() > 0.95
    dev = np.abs(ours[inside] / ref[inside, 2] - 1)
    assert np.median(dev) < 0.01
    assert np.percentile(dev, 95) < 0.03
    # the plugin's lookup and dclab's agree on measured-like events
    ds = dict_dataset(ref[::5, 0], ref[::5, 1])
    use_lut(ds, "HE-2D-NGS-26")
    np.testing.assert_allclose(dh.emodulus(ds), ds["emodulus"], rtol=1e-3,
                               equal_nan=True)

@pytest.mark.skipif("HE-3D-NGS-26" not in dh.catalog.lut_data_files(),
                    reason="the regenerated square-channel table is not built")
def test_regenerated_square_table_in_dclab_against_he_3d_fem_22():
    """dclab's own lookup with our regenerated HE-3D-NGS-26

    Independent reference: the records of dclab's HE-3D-FEM-22 (COMSOL,
    same scene), looked up in ours by dclab in the reference conditions,
    D > 5e-4: 85 % of them inside ours (its runs reach D 0.030-0.07).
    Above D = 0.005: median |E/E_ref - 1| 1.0 %, 95th percentile 2.2 %.
    Below, the reference's D carries an offset: D E^2 of its stiff cells
    grows instead of tending to a constant (``validation/stiff_limit.py``;
    ours is flat, ``test_solver_square.py``). Over all records the 95th
    percentile is 12 %; with the reference's D lowered by 1.5e-4 it is
    1.8 % (median 0.49 %).
    """
    table = dh.catalog.load_table("HE-3D-NGS-26")
    ref, _ = dload.load_lut("HE-3D-FEM-22")
    ref = ref[ref[:, 1] > 5e-4]

    def deviation(offset):
        ours = demod.get_emodulus(
            area_um=ref[:, 0], deform=ref[:, 1] - offset,
            medium=table.reference_viscosity, channel_width=20,
            flow_rate=0.04, px_um=0, temperature=None, visc_model=None,
            lut_data="HE-3D-NGS-26")
        inside = np.isfinite(ours)
        return inside, np.abs(ours[inside] / ref[inside, 2] - 1)

    inside, dev = deviation(0.0)
    assert inside.mean() > 0.7
    large = ref[inside, 1] > 0.005
    assert np.median(dev[large]) < 0.015
    assert np.percentile(dev[large], 95) < 0.035
    # characterisation, not a feature (docs/validation-square.md): below
    # D = 0.005 the two tables agree once the reference's D is lowered by
    # its stiff-end offset
    _, dev = deviation(1.5e-4)
    assert np.median(dev) < 0.01
    assert np.percentile(dev, 95) < 0.03

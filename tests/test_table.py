"""Table model: HDF5 round trip, dclab text format, malformed files"""
import json

from dclab.features.emodulus import load as dload
import numpy as np
import pytest

import dclab_hyperlut as dh
from dclab_hyperlut.table import LookupTable

from conftest import make_table


def test_hdf5_round_trip(tmp_path, linear_table):
    path = linear_table.to_hdf5(tmp_path / "TEST-LIN-01.h5")
    back = LookupTable.from_hdf5(path)
    for key in ("identifier", "geometry", "channel_width", "flow_rate",
                "fluid", "reference_viscosity", "material", "provenance"):
        assert getattr(back, key) == getattr(linear_table, key), key
    assert list(back.records.columns) == list(linear_table.records.columns)
    np.testing.assert_array_equal(back.records.to_numpy(),
                                  linear_table.records.to_numpy())
    assert back.abscissae == ("area_um", "volume")


def test_dclab_text_round_trip(tmp_path, linear_table):
    path = linear_table.to_dclab_text(tmp_path / "lut.txt")
    data, meta = dload.load_mtext(path)  # dclab reads it
    assert meta["identifier"] == "TEST-LIN-01"
    assert meta["fluid_viscosity"] == linear_table.reference_viscosity
    assert meta["column features"] == ["area_um", "deform", "emodulus"]
    np.testing.assert_allclose(data[:, 2], linear_table.column("emodulus"),
                               rtol=1e-10)
    back = LookupTable.from_dclab(path)
    assert back.geometry == "square" and back.material == "neo-hookean"
    assert back.fluid == linear_table.fluid


@pytest.mark.parametrize("lut_id", ["HE-2D-FEM-22", "HE-3D-FEM-22"])
def test_single_precision_lookup_against_float64_bilinear(lut_id):
    """The lookup's float32 arithmetic against scipy's bilinear
    interpolation of the same nodes in double precision"""
    from scipy.interpolate import RegularGridInterpolator
    table = dh.load_table(lut_id)
    grid = table.grid()
    xs, ys = grid.nodes()
    rgi = RegularGridInterpolator((xs, np.log(ys)),
                                  grid.padded[1:-1, 1:-1],
                                  bounds_error=False)
    rng = np.random.default_rng(11)
    x = rng.uniform(xs[0], xs[-1], 200000)
    y = np.exp(rng.uniform(np.log(ys[0]), np.log(ys[-1]), x.size))
    ours = dh.get_emodulus(y, x, medium=table.reference_viscosity,
                           channel_width=table.channel_width,
                           flow_rate=table.flow_rate, px_um=0,
                           temperature=None, visc_model=None,
                           lut_data=table)
    ref = rgi(np.column_stack([x, np.log(y)]))
    # events in cells evaluated exactly are not bilinear; within 1e-3
    # of a cell edge, single precision may pick the neighbouring cell
    fx = (x - grid.x0) / grid.dx
    fy = (np.log(y) - grid.y0) / grid.dy
    i, j = np.floor(fx).astype(int) + 1, np.floor(fy).astype(int) + 1
    edge = np.minimum(np.abs(fx - np.round(fx)), np.abs(fy - np.round(fy)))
    bilinear = (~grid.exact_cells[i, j] & np.isfinite(ref) & (edge > 1e-3))
    assert bilinear.sum() > 0.3 * x.size
    # rounding bound: the cell coordinates are rounded to a few units in
    # the last place of ~1000 (1.2e-4), times the slopes of the cell,
    # and the value to a few units in the last place
    p = grid.padded
    sx = np.maximum(np.abs(p[i + 1, j] - p[i, j]),
                    np.abs(p[i + 1, j + 1] - p[i, j + 1]))
    sy = np.maximum(np.abs(p[i, j + 1] - p[i, j]),
                    np.abs(p[i + 1, j + 1] - p[i + 1, j]))
    eps = np.finfo(np.float32).eps
    bound = 1024 * eps * (sx + sy) + 8 * eps * np.abs(ref)
    err = np.abs(ours - ref)
    assert np.all(err[bilinear] <= bound[bilinear])
    rel = err[bilinear] / np.abs(ref[bilinear])
    assert np.quantile(rel, 0.999) <= 2e-6
    assert np.array_equal(np.isnan(ours[bilinear]), np.isnan(ref[bilinear]))


def test_builtin_metadata():
    he3 = dh.load_table("HE-3D-FEM-22")
    assert he3.source == "dclab"
    assert he3.geometry == "square"
    assert he3.material == "neo-hookean"
    assert he3.fluid == dh.Fluid("power-law", m=0.4057, n=0.6039)
    assert he3.reference_viscosity == 6.0
    assert len(he3.records) == 1241
    le = dh.load_table("LE-2D-FEM-19")
    assert le.geometry == "cylinder" and le.material == "linear-elastic"
    assert le.fluid == dh.Fluid("newtonian", viscosity=15.0)
    assert dh.load_table("HE-2D-FEM-22").geometry == "cylinder"
    # cached: the same object, grid built once
    assert dh.load_table("HE-3D-FEM-22") is he3
    assert he3.grid() is he3.grid()


def test_tuple_like_dclab():
    data, meta = dload.load_lut("HE-3D-FEM-22")
    table = dh.load_table((data, meta))
    x = np.array([100.0, 150.0])
    y = np.array([0.01, 0.02])
    kw = dict(medium=6.0, channel_width=20, flow_rate=0.04, px_um=0,
              temperature=None, visc_model=None)
    np.testing.assert_allclose(
        dh.get_emodulus(y, x, lut_data=table, **kw),
        dh.get_emodulus(y, x, lut_data="HE-3D-FEM-22", **kw), rtol=1e-12)


def test_linear_table_is_exact(linear_table):
    """Piecewise linear interpolation of a linear function is exact

    The grid is uniform in log(deform): bilinear interpolation then has
    the error bound h^2/8 max|d^2E/dt^2| with t = log(deform), i.e.
    h^2/8 * 20 * max(deform) for E = 3 + 0.01 A - 20 D.
    """
    rng = np.random.default_rng(0)
    area = rng.uniform(31, 299, 5000)
    deform = rng.uniform(0.0011, 0.099, 5000)
    kw = dict(medium=6.056, channel_width=20, flow_rate=0.04, px_um=0,
              temperature=None, visc_model=None, lut_data=linear_table)
    expected = 3 + 0.01 * area - 20 * deform
    exact = dh.get_emodulus(deform, area, method="exact", **kw)
    np.testing.assert_allclose(exact, expected, rtol=1e-10)
    e = dh.get_emodulus(deform, area, **kw)
    grid = linear_table.grid()
    bound = grid.dy**2 / 8 * 20 * 0.1
    # plus the rounding of the single-precision lookup (WORK_DTYPE): a
    # few units in the last place of the largest modulus
    rounding = 8 * np.finfo(np.float32).eps * np.max(np.abs(expected))
    assert np.max(np.abs(e - expected)) <= bound + rounding
    assert np.max(np.abs(e - expected)) > bound / 10  # the bound is tight
    # outside the support: NaN
    with pytest.warns(dh.YoungsModulusLookupTableExceededWarning):
        out = dh.get_emodulus([0.05, 0.05, 0.2], [20, 400, 100], **kw)
    assert np.all(np.isnan(out))


def test_mietke_scaling_of_linear_table(linear_table):
    """A 40 um channel at 8x the flow rate: area x4, E x(8*eta'/eta)/8"""
    e20 = dh.get_emodulus(0.05, 100, medium=6.056, channel_width=20,
                          flow_rate=0.04, px_um=0, temperature=None,
                          visc_model=None, lut_data=linear_table)
    e40 = dh.get_emodulus(0.05, 400, medium=12.112, channel_width=40,
                          flow_rate=0.32, px_um=0, temperature=None,
                          visc_model=None, lut_data=linear_table)
    assert e40 == pytest.approx(2 * e20, rel=1e-12)


def test_volume_axis(linear_table):
    vol = 100.0**1.5
    e_vol = dh.get_emodulus(0.05, volume=vol, medium=6.056,
                            channel_width=20, flow_rate=0.04, px_um=0,
                            temperature=None, visc_model=None,
                            lut_data=linear_table)
    assert np.isfinite(e_vol)


def write_text_lut(path, meta, header="area_um [um^2]\tdeform\temodulus [kPa]"):
    lines = ["# test", "# BEGIN METADATA"]
    lines += ["# " + ln for ln in json.dumps(meta, indent=1).splitlines()]
    lines += ["# END METADATA", "#", "# " + header]
    rows = ["100\t0.01\t1.0", "150\t0.02\t1.5", "120\t0.05\t0.7",
            "200\t0.03\t2.0"]
    path.write_text("\n".join(lines + rows) + "\n")
    return path


GOOD_META = {"identifier": "TEXT-1", "channel_width": 20.0,
             "channel_width_unit": "um", "flow_rate": 0.04,
             "flow_rate_unit": "uL/s", "fluid_viscosity": 15.0,
             "fluid_viscosity_unit": "mPa s"}


def test_text_lut_by_path(tmp_path):
    path = write_text_lut(tmp_path / "ok.txt", GOOD_META)
    table = dh.load_table(path)
    assert table.identifier == "TEXT-1" and table.source == "file"


@pytest.mark.parametrize("change,match", [
    ({"flow_rate_unit": "mL/h"}, "flow_rate' must be in 'uL/s'"),
    ({"fluid_viscosity_unit": "Pa s"}, "fluid_viscosity' must be in"),
    ({"channel_width": None}, "channel_width"),
])
def test_text_lut_bad_metadata(tmp_path, change, match):
    meta = {k: v for k, v in {**GOOD_META, **change}.items()
            if v is not None}
    path = write_text_lut(tmp_path / "bad.txt", meta)
    with pytest.raises(dh.LUTFormatError, match=match):
        dh.load_table(path)


def test_text_lut_bad_units_and_columns(tmp_path):
    path = write_text_lut(tmp_path / "u.txt", GOOD_META,
                          "area_um [mm^2]\tdeform\temodulus [kPa]")
    with pytest.raises(dh.LUTFormatError, match="area_um"):
        dh.load_table(path)
    path = write_text_lut(tmp_path / "c.txt", GOOD_META,
                          "area_um [um^2]\tdeform\tfoo_bar [kPa]")
    with pytest.raises(dh.LUTFormatError, match="foo_bar"):
        dh.load_table(path)
    path = tmp_path / "nometa.txt"
    path.write_text("# area_um [um^2]\tdeform\temodulus [kPa]\n"
                    + "100\t0.01\t1.0\n" * 5)
    with pytest.raises(dh.LUTFormatError, match="metadata"):
        dh.load_table(path)


def test_hdf5_bad_files(tmp_path, linear_table):
    import h5py
    path = linear_table.to_hdf5(tmp_path / "t.h5")
    with h5py.File(path, "a") as h5:
        h5.attrs["flow_rate_unit"] = "mL/h"
    with pytest.raises(dh.LUTFormatError, match="flow_rate' must be in"):
        LookupTable.from_hdf5(path)
    with h5py.File(path, "a") as h5:
        del h5.attrs["geometry"]
    with pytest.raises(dh.LUTFormatError, match="geometry"):
        LookupTable.from_hdf5(path)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    with pytest.raises(dh.LUTFormatError, match="HDF5"):
        LookupTable.from_hdf5(junk)


def test_table_validation():
    with pytest.raises(dh.LUTFormatError, match="geometry"):
        make_table(geometry="hexagonal")
    with pytest.raises(dh.LUTFormatError, match="channel_width"):
        make_table(channel_width=-1.0)

"""dclab-hyperlut plot: isoelasticity lines (PNG), scaled like the lookup"""
import numpy as np
import pytest

pytest.importorskip("matplotlib")

import dclab_hyperlut as dh  # noqa: E402
from dclab_hyperlut import cli  # noqa: E402
from dclab_hyperlut.example import write_example_rtdc  # noqa: E402
from dclab_hyperlut.plot import (data_limits, figure,  # noqa: E402
                                 isoelastics, plot)


def test_isoelastics_follow_mietke_scaling():
    a20, d20, e20 = isoelastics("HE-3D-FEM-22")
    a30, d30, e30 = isoelastics("HE-3D-FEM-22", channel_width=30,
                                flow_rate=0.04 * 3.375, viscosity=12.0)
    np.testing.assert_allclose(a30, a20 * 2.25)
    np.testing.assert_array_equal(d30, d20)
    np.testing.assert_allclose(e30, e20 * 2.0, equal_nan=True)
    # the lines are the looked-up moduli: a node of the grid
    j, i = 300, 500
    assert np.isfinite(e20[j, i])
    e = dh.get_emodulus(d20[j], a20[i], medium=6.0, temperature=None,
                        visc_model=None, channel_width=20, flow_rate=0.04,
                        px_um=0, lut_data="HE-3D-FEM-22")
    # (the lookup computes in single precision: rounding 6e-8 relative)
    assert float(e) == pytest.approx(e20[j, i], rel=1e-6)


def test_plot_png(tmp_path):
    import matplotlib.image as mpimg
    m1 = write_example_rtdc(tmp_path / "m1.rtdc", size=1000)
    m2 = write_example_rtdc(tmp_path / "m2.rtdc", size=5000, seed=3)
    out = plot([m1, m2], output=tmp_path / "iso.png", levels=[1, 2, 3])
    img = mpimg.imread(out)
    assert img.shape[1] > img.shape[0] > 300  # two panels side by side
    assert img.std() > 0.05  # not blank
    assert cli.main(["plot", "-o", str(tmp_path / "ref.png"), "--lut",
                     "HE-2D-FEM-22"]) == 0
    assert (tmp_path / "ref.png").stat().st_size > 10000


def test_plot_bad_input(tmp_path, capsys):
    bad = tmp_path / "x.rtdc"
    bad.write_text("junk")
    assert cli.main(["plot", str(bad), "-o", str(tmp_path / "x.png")]) == 1
    assert "ERROR" in capsys.readouterr().err


def _events_outside(ax, a, d) -> int:
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    return int(np.count_nonzero((a < x0) | (a > x1) | (d < y0) | (d > y1)))


def test_data_limits_show_the_events():
    """few events: all inside; many: at most 1 % outside; negative
    deformations shown; the deformation axis from 0 for events near it"""
    rng = np.random.default_rng(0)
    table_area = (20.0, 280.0)
    a, d = rng.uniform(150, 200, 20), rng.uniform(-0.001, 0.004, 20)
    (x0, x1), (y0, y1) = data_limits(a, d, table_area)
    assert x0 < a.min() and x1 > a.max() and y0 < d.min() < 0 < d.max() < y1
    assert x1 - x0 < 0.5 * (table_area[1] - table_area[0])  # zoomed
    a = rng.lognormal(4.5, 0.3, 10000)
    d = rng.lognormal(-4.5, 0.5, 10000)
    (x0, x1), (y0, y1) = data_limits(a, d, table_area)
    outside = (a < x0) | (a > x1) | (d < y0) | (d > y1)
    assert 0 < outside.mean() <= 0.01
    assert y0 == 0.0


def test_figure_zooms_to_the_events_and_lists_the_lines_drawn(tmp_path):
    """a 13-event measurement: every event inside its panel (zoom
    "data"), which is smaller than the table's; the table's panel lists
    only the lines it draws; zoom "table" counts the events outside"""
    import dclab
    import matplotlib.pyplot as plt
    path = write_example_rtdc(tmp_path / "m.rtdc", size=13, seed=5)
    with dclab.new_dataset(path) as ds:
        a = np.asarray(ds["area_um"])
        d = np.asarray(ds["deform"]) - dh.pxcorr.corr_deform_with_area_um(
            a, ds.config["imaging"]["pixel size"])
    fig = figure([path])
    ax = fig.axes[0]
    assert _events_outside(ax, a, d) == 0
    assert ax.get_legend().get_texts()[0].get_text() == "events (13)"
    table_fig = figure([], levels=[0.1, 1.0, 2.0])
    tab = table_fig.axes[0]
    assert np.ptp(ax.get_xlim()) < np.ptp(tab.get_xlim())
    # 0.1 kPa lies outside HE-3D-FEM-22: not drawn, not listed
    names = [t.get_text() for t in table_fig.legends[0].get_texts()]
    assert names == ["E = 1 kPa", "E = 2 kPa"]
    # no contour label on the frame
    for text in tab.texts:
        x, y = tab.transAxes.inverted().transform(
            tab.transData.transform(text.get_position()))
        assert min(x, y, 1 - x, 1 - y) >= 0.04
    wide = figure([path], zoom="table")
    n = _events_outside(wide.axes[0], a, d)
    label = wide.axes[0].get_legend().get_texts()[0].get_text()
    assert label == (f"events (13, {n} outside the axes)" if n
                     else "events (13)")
    plt.close("all")


def test_inertia_ratio_plane_passes_through_the_records(tmp_path, capsys,
                                                       shared_rtdc):
    """--y inert_ratio: the table's records with E within 1 % of a level
    lie on that level's line in the (area, inertia ratio) plane (the
    lines are the (area, D) contours mapped with the table's inertia
    ratio); a table without inertia ratios is refused, naming it"""
    import matplotlib.pyplot as plt
    table = dh.load_table("HE-2D-NGS-26")
    fig = figure([], lut_data="HE-2D-NGS-26", levels=[1.0], y="inert_ratio")
    ax = fig.axes[0]
    pts = np.concatenate([ln.get_xydata() for ln in ax.lines])
    rec = table.records
    near = rec[(np.abs(rec["emodulus"] / 1.0 - 1) < 0.01)
               & (rec["area_um"] > 60)]
    assert len(near) >= 10
    for a, i in zip(near["area_um"], near["inert_ratio"]):
        k = np.argmin(np.abs(pts[:, 0] - a))
        assert abs(pts[k, 0] - a) < 1.0
        assert pts[k, 1] == pytest.approx(i, abs=0.01)
    assert ax.get_ylabel() == "Inertia ratio [-]"
    with pytest.raises(dh.LUTError, match="'HE-3D-FEM-22' has no "
                                          "'inert_ratio' records"):
        figure([], lut_data="HE-3D-FEM-22", y="inert_ratio")
    real = shared_rtdc("fmt-hdf5_reference_2025")
    assert cli.main(["plot", "-o", str(tmp_path / "i.png"), "--lut",
                     "HE-2D-NGS-26", "--y", "inert_ratio", str(real)]) == 0
    # the example's events have no contour
    assert cli.main(["plot", "-o", str(tmp_path / "j.png"), "--lut",
                     "HE-2D-NGS-26", "--y", "inert_ratio",
                     str(write_example_rtdc(tmp_path / "m.rtdc", size=50))]
                    ) == 1
    assert "has no 'inert_ratio_raw' feature" in capsys.readouterr().err
    plt.close("all")

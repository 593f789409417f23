"""dclab-hyperlut plot: isoelasticity lines (PNG), scaled like the lookup"""
import numpy as np
import pytest

pytest.importorskip("matplotlib")

import dclab_hyperlut as dh  # noqa: E402
from dclab_hyperlut import cli  # noqa: E402
from dclab_hyperlut.example import write_example_rtdc  # noqa: E402
from dclab_hyperlut.plot import isoelastics, plot  # noqa: E402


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

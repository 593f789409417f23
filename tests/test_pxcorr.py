"""Pixelation correction against dclab (live oracle) and its test values"""
from dclab.features.emodulus import pxcorr as dpx
import numpy as np
import pytest

from dclab_hyperlut import pxcorr


@pytest.mark.parametrize("px_um", [0.1, 0.2675, 0.34, 0.68, 1.0])
@pytest.mark.parametrize("feat_absc", ["area_um", "volume"])
@pytest.mark.parametrize("feat_corr", ["deform", "circ", "area_um"])
def test_pixelation_delta_equals_dclab(px_um, feat_absc, feat_corr):
    data = np.concatenate([np.geomspace(0.1, 5000, 500), [0.0]])
    if feat_corr == feat_absc:
        with pytest.raises(ValueError):
            pxcorr.get_pixelation_delta(feat_corr, feat_absc, data, px_um)
        return
    ours = pxcorr.get_pixelation_delta(feat_corr, feat_absc, data, px_um)
    theirs = dpx.get_pixelation_delta(feat_corr=feat_corr,
                                      feat_absc=feat_absc, data_absc=data,
                                      px_um=px_um)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=0)


def test_dclab_reference_values():
    # dclab tests/test_feat_emodulus.py
    assert np.isclose(
        pxcorr.get_pixelation_delta("deform", "volume", 100, 0.34),
        0.011464479831134636, rtol=1e-12, atol=0)
    np.testing.assert_allclose(
        pxcorr.get_pixelation_delta("deform", "volume",
                                    np.array([100, 100, 90]), 0.34),
        [0.01146448, 0.01146448, 0.01199665], rtol=0, atol=5e-9)


def test_area_delta_values():
    # Herold 2017 triple exponential at 0.34 um/px: 100 um^2 -> 0.005516
    assert np.isclose(pxcorr.corr_deform_with_area_um(100, 0.34), 0.005516,
                      rtol=0, atol=5e-7)
    # coarser pixels, larger correction: 0.68 um/px at 400 um^2 equals
    # 0.34 um/px at 100 um^2
    assert np.isclose(pxcorr.corr_deform_with_area_um(400, 0.68),
                      pxcorr.corr_deform_with_area_um(100, 0.34),
                      rtol=1e-12)


def test_unknown_abscissa():
    with pytest.raises(KeyError, match="abscissa"):
        pxcorr.get_pixelation_delta("deform", "bright_avg", 1.0)


@pytest.mark.parametrize("lut_id", ["HE-2D-FEM-22", "HE-3D-FEM-22",
                                    "LE-2D-FEM-19"])
def test_tabulated_correction_of_the_lookup(lut_id):
    """The lookup interpolates the correction linearly from a table;
    against the exact correction over the table's support, for channels
    of 15-40 um and pixels of 0.2-0.7 um: below 2e-8 in deformation"""
    import functools

    import dclab_hyperlut as dh
    from dclab_hyperlut import lookup, scale
    table = dh.load_table(lut_id)
    grid = table.grid()
    nx = grid.shape[0]
    sub = lookup.PIXELATION_SUBCELLS
    worst = 0.0
    for width in (15, 20, 40):
        x_factor = scale.length_factor("area_um", width, table.channel_width)
        ax, bx = x_factor / grid.dx, 1 - grid.x0 / grid.dx
        x = np.linspace(grid.x0, grid.x0 + grid.dx * (nx - 1),
                        100001) / x_factor
        for px_um in (0.2, 0.34, 0.7):
            delta = functools.partial(pxcorr.get_pixelation_delta,
                                      "deform", "area_um", px_um=px_um)
            cells = lookup.pixelation_cells(delta, ax, bx, nx + 1)
            f = (x * ax + bx) * sub
            i = np.floor(f).astype(int)
            approx = cells[i, 0] + (f - i) * cells[i, 1]
            worst = max(worst, np.max(np.abs(approx - delta(x))))
    assert worst <= 2e-8

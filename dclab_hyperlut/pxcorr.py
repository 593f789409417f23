"""Pixelation correction of the deformation (Herold 2017)

The contour of an RT-DC event is found on a pixel grid, which makes the
measured deformation too large. dclab subtracts a triple-exponential
fit of that error, as a function of the event area (or volume) and of
the pixel size. The formulas and constants here are dclab's
(``dclab.features.emodulus.pxcorr``), agreement is tested to 1e-9
relative against dclab itself.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

#: Reference pixel size of the fits [µm]
PX_REF = 0.34

#: Fit parameters (offset, ((amplitude, decay), ...)) for the area [µm²]
#: abscissa, Herold 2017, valid for areas of about 10-1250 µm²
AREA_FIT = (0.0012, ((0.020, 7.1), (0.010, 38.6), (0.005, 296.0)))

#: Fit parameters for the volume [µm³] abscissa (dclab's
#: scripts/pixelation_correction.py)
VOLUME_FIT = (0.0013, ((0.0172, 40.0), (0.0070, 450.0), (0.0032, 6040.0)))


def _triple_exponential(x: npt.ArrayLike, scale: float, fit: tuple,
                        dtype: npt.DTypeLike = np.float64) -> npt.NDArray:
    """``offset + sum(amp * exp(-x * scale / decay))`` in `dtype`"""
    offset, terms = fit
    x = np.asarray(x, dtype=dtype)
    rates = np.array([-scale / decay for _, decay in terms], dtype=dtype)
    amps = np.array([amp for amp, _ in terms], dtype=dtype)
    # all exponentials in one pass, summed by a matrix-vector product
    expo = np.multiply.outer(rates, x)
    np.exp(expo, out=expo)
    delta = np.tensordot(amps, expo, axes=1)
    delta += offset
    return delta


def corr_deform_with_area_um(area_um: float | npt.ArrayLike,
                             px_um: float = PX_REF, *,
                             dtype: npt.DTypeLike = np.float64
                             ) -> npt.NDArray:
    """Deformation error due to pixelation, from the area

    Parameters
    ----------
    area_um
        Projected area of the event(s) [µm²]
    px_um
        Detector pixel size [µm]
    dtype
        Floating-point type of the computation and of the result
        (float64, dclab's; float32 for the fast lookup)

    Returns
    -------
    delta
        Deformation error [-] to subtract from the measured
        deformation: ``deform_corr = deform - delta``
    """
    return _triple_exponential(area_um, (PX_REF / px_um)**2, AREA_FIT,
                               dtype)


def corr_deform_with_volume(volume: float | npt.ArrayLike,
                            px_um: float = PX_REF, *,
                            dtype: npt.DTypeLike = np.float64
                            ) -> npt.NDArray:
    """Deformation error due to pixelation, from the volume

    Parameters
    ----------
    volume
        Volume of the event(s) (rotation of the raw contour) [µm³]
    px_um
        Detector pixel size [µm]
    dtype
        Floating-point type of the computation and of the result
        (float64, dclab's; float32 for the fast lookup)

    Returns
    -------
    delta
        Deformation error [-] to subtract from the measured deformation
    """
    return _triple_exponential(volume, (PX_REF / px_um)**3, VOLUME_FIT,
                               dtype)


def get_pixelation_delta(feat_corr: Literal["deform", "circ"],
                         feat_absc: Literal["area_um", "volume"],
                         data_absc: float | npt.ArrayLike,
                         px_um: float = PX_REF, *,
                         dtype: npt.DTypeLike = np.float64) -> npt.NDArray:
    """Pixelation correction of `feat_corr` with abscissa `feat_absc`

    Same signature and semantics as dclab's function of the same name:
    the delta is positive for the deformation and negative for the
    circularity (to be subtracted in both cases), and zero for the
    abscissa features themselves.

    Parameters
    ----------
    feat_corr
        Feature to correct
    feat_absc
        Feature the correction depends on
    data_absc
        Values of `feat_absc` [µm² or µm³]
    px_um
        Detector pixel size [µm]
    dtype
        Floating-point type of the computation and of the result
    """
    if feat_corr == feat_absc:
        raise ValueError("`feat_corr` and `feat_absc` must differ, "
                         f"got '{feat_corr}' twice!")
    funcs = {"area_um": corr_deform_with_area_um,
             "volume": corr_deform_with_volume}
    if feat_absc not in funcs:
        raise KeyError(f"No pixelation correction with abscissa "
                       f"'{feat_absc}' (expected 'area_um' or 'volume')!")
    if feat_corr in ("area_um", "volume"):
        return np.zeros_like(np.asarray(data_absc, dtype=dtype))
    delta = funcs[feat_absc](data_absc, px_um=px_um, dtype=dtype)
    if feat_corr == "deform":
        return delta
    elif feat_corr == "circ":
        return -delta
    raise KeyError(f"No pixelation correction for '{feat_corr}'!")

"""Mietke scaling of look-up tables to other channels, flow rates, media

Dimensional analysis of steady creeping flow around an elastic cell
(Mietke 2015) gives a characteristic length L (the channel width) and
stress ``eta Q / L^3``, so that

- the deformation is not scaled,
- an area scales with ``(L_out / L_in)^2``, a volume with ``^3``,
- the Young's modulus scales with ``(Q_out/Q_in) (eta_out/eta_in)
  (L_in/L_out)^3``.

These are dclab's rules (``dclab.features.emodulus.scale_linear``). They
are exact for a Newtonian medium and for any elastic law with a single
modulus (neo-Hookean included). For a shear-thinning medium with the
apparent viscosity at a fixed wall-shear-rate definition they are exact
when the flow index n of the table and the experiment agree, and
approximate otherwise.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .quantities import LENGTH_EXPONENTS, QUANTITIES, ScalingLaw


def length_factor(feature: str, channel_width_in: float,
                  channel_width_out: float) -> float:
    """Factor that converts `feature` from one channel width to another

    Parameters
    ----------
    feature
        "area_um" or "volume" (or "deform"/"circ", factor 1)
    channel_width_in, channel_width_out
        Channel widths [µm]
    """
    if feature in ("deform", "circ"):
        return 1.0
    law = QUANTITIES[feature].law if feature in QUANTITIES else None
    if law not in LENGTH_EXPONENTS:
        raise KeyError(f"No scaling rule for feature '{feature}'!")
    return (channel_width_out / channel_width_in)**LENGTH_EXPONENTS[law]


def emodulus_factor(channel_width_in: float, channel_width_out: float,
                    flow_rate_in: float, flow_rate_out: float,
                    viscosity_in: float,
                    viscosity_out: float | npt.NDArray
                    ) -> float | npt.NDArray:
    """Factor that converts a Young's modulus between two experiments

    ``(Q_out/Q_in) * (eta_out/eta_in) * (W_in/W_out)^3``

    Parameters
    ----------
    channel_width_in, channel_width_out
        Channel widths [µm]
    flow_rate_in, flow_rate_out
        Flow rates [µL/s]
    viscosity_in
        Viscosity of the source [mPa s]
    viscosity_out
        Viscosity of the target [mPa s], a number or one per event
    """
    return (flow_rate_out / flow_rate_in) \
        * np.divide(viscosity_out, viscosity_in) \
        * (channel_width_in / channel_width_out)**3


def quantity_factor(law: ScalingLaw, channel_width_in: float,
                    channel_width_out: float, flow_rate_in: float,
                    flow_rate_out: float, viscosity_in: float,
                    viscosity_out: float | npt.NDArray
                    ) -> float | npt.NDArray:
    """Factor that converts a record quantity between two experiments,
    by its scaling law (:mod:`.quantities`)

    Parameters
    ----------
    law
        "stress" (:func:`emodulus_factor`), "invariant" (1), "length",
        "area", "volume" (``(W_out/W_in)^1, ^2, ^3``) or "speed"
        (``(Q_out/Q_in) (W_in/W_out)^2``)
    channel_width_in, channel_width_out, flow_rate_in, flow_rate_out, viscosity_in, viscosity_out
        As in :func:`emodulus_factor`
    """
    if law == "stress":
        return emodulus_factor(channel_width_in, channel_width_out,
                               flow_rate_in, flow_rate_out, viscosity_in,
                               viscosity_out)
    if law == "invariant":
        return 1.0
    if law == "speed":
        return (flow_rate_out / flow_rate_in) \
            * (channel_width_in / channel_width_out)**2
    try:
        exponent = LENGTH_EXPONENTS[law]
    except KeyError:
        raise ValueError(f"Unknown scaling law {law!r}!") from None
    return (channel_width_out / channel_width_in)**exponent


def scale_feature(feature: str, data: npt.ArrayLike,
                  channel_width_in: float, channel_width_out: float
                  ) -> npt.NDArray:
    """Scale area_um/volume (deform unchanged) to another channel width

    Parameters
    ----------
    feature
        "area_um", "volume", "deform" or "circ"
    data
        Feature values [µm², µm³ or -]
    channel_width_in, channel_width_out
        Channel widths [µm]
    """
    return np.asarray(data, dtype=float) \
        * length_factor(feature, channel_width_in, channel_width_out)


def scale_emodulus(emodulus: npt.ArrayLike, **kwargs) -> npt.NDArray:
    """Scale a Young's modulus [kPa]; `kwargs` as in :func:`emodulus_factor`
    """
    return np.asarray(emodulus, dtype=float) * emodulus_factor(**kwargs)

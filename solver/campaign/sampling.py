"""Sampling of a campaign: which radii and Young's moduli to simulate

As for the published hyperelastic tables (Wittwer et al. 2023): radii
equidistant in r² (so that the projected areas ``pi r²`` are evenly
spread) and Young's moduli equidistant in ``E^(-1/2)`` (more moduli at
the soft end, where the deformation changes fastest: ``D ~ E^-2`` at
small deformation).

The default ranges are for the reference scene of the tables
(W = 20 µm, Q = 0.04 µL/s, the seed paper's power law): radii whose
spheres project onto 30-290 µm², moduli 0.3-30 kPa. In another scene
(:func:`scene_ranges`) they are mapped with Mietke's laws: the radii
with the channel width, the moduli with the stress scale, so that a
campaign covers the same part of the area-deformation plane.
"""
from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ...scale import emodulus_factor
from ..core.scene import Fluid, Scene
from ..tables.build import reference_viscosity

#: Projected areas ``pi r²`` of the default radii [µm²]
AREA_RANGE = (30.0, 290.0)

#: Default smallest and largest radius [µm] (3.09 and 9.61 µm)
R_MIN = math.sqrt(AREA_RANGE[0] / math.pi)
R_MAX = math.sqrt(AREA_RANGE[1] / math.pi)

#: Default softest and stiffest Young's modulus [kPa]
E_MIN = 0.3
E_MAX = 30.0

#: Default densities: numbers of radii and of moduli (1200 runs)
NUM_RADII = 30
NUM_EMODULI = 40


#: The scene of the default ranges: channel width [µm], flow rate [µL/s]
#: and fluid (the seed paper's 0.6 % MC-PBS power law)
REFERENCE_CHANNEL_WIDTH = 20.0
REFERENCE_FLOW_RATE = 0.04
REFERENCE_FLUID = Fluid()


def scene_ranges(scene: Scene) -> tuple[float, float, float, float]:
    """The default ranges mapped to a scene with Mietke's laws

    Parameters
    ----------
    scene
        The campaign's scene (its channel width, flow rate and fluid)

    Returns
    -------
    r_min, r_max
        Radii [µm]: :data:`R_MIN`, :data:`R_MAX` times ``W / 20 µm``
    e_min, e_max
        Young's moduli [kPa]: :data:`E_MIN`, :data:`E_MAX` times the
        modulus factor from the reference scene to `scene`
        (:func:`dclab_hyperlut.scale.emodulus_factor`, the viscosities
        as the tables' reference viscosities)
    """
    length = scene.channel_width / REFERENCE_CHANNEL_WIDTH
    stress = float(emodulus_factor(
        REFERENCE_CHANNEL_WIDTH, scene.channel_width,
        REFERENCE_FLOW_RATE, scene.flow_rate,
        reference_viscosity(REFERENCE_FLUID, REFERENCE_CHANNEL_WIDTH,
                            REFERENCE_FLOW_RATE),
        reference_viscosity(scene.fluid, scene.channel_width,
                            scene.flow_rate)))
    return R_MIN * length, R_MAX * length, E_MIN * stress, E_MAX * stress


def equidistant(num: int, low: float, high: float, power: float
                ) -> npt.NDArray:
    """Values equidistant in ``x**power``, ascending, with exact ends

    Parameters
    ----------
    num
        Number of values (one: `low`)
    low, high
        Smallest and largest value (positive)
    power
        The exponent: 2 for the radii, -1/2 for the moduli

    Returns
    -------
    values
        `num` values from `low` to `high`
    """
    if not (isinstance(num, (int, np.integer)) and num >= 1):
        raise ValueError(f"The number of values must be a positive "
                         f"integer, got {num!r}!")
    if not (0 < low <= high) or (num > 1 and low == high):
        raise ValueError(f"The range must satisfy 0 < min < max, got "
                         f"{low!r}, {high!r}!")
    if num == 1:
        return np.array([float(low)])
    values = np.linspace(low**power, high**power, num)**(1 / power)
    values[[0, -1]] = low, high  # no rounding of the powers at the ends
    return values


def sample_radii(num: int = NUM_RADII, r_min: float = R_MIN,
                 r_max: float = R_MAX) -> npt.NDArray:
    """`num` radii [µm] from `r_min` to `r_max` [µm], equidistant in r²
    (see :func:`equidistant`)"""
    return equidistant(num, r_min, r_max, 2.0)


def sample_emoduli(num: int = NUM_EMODULI, e_min: float = E_MIN,
                   e_max: float = E_MAX) -> npt.NDArray:
    """`num` Young's moduli [kPa] from `e_min` to `e_max` [kPa],
    equidistant in E^(-1/2) (see :func:`equidistant`)"""
    return equidistant(num, e_min, e_max, -0.5)


def sampling_plan(num_radii: int = NUM_RADII,
                  num_emoduli: int = NUM_EMODULI,
                  r_min: float = R_MIN, r_max: float = R_MAX,
                  e_min: float = E_MIN, e_max: float = E_MAX
                  ) -> dict[float, list[float]]:
    """The runs of a campaign: per radius, the Young's moduli

    Parameters
    ----------
    num_radii, num_emoduli
        Numbers of radii and of moduli
    r_min, r_max
        Smallest and largest radius [µm]
    e_min, e_max
        Softest and stiffest modulus [kPa]

    Returns
    -------
    plan
        Radius [µm] -> moduli [kPa] sorted from stiff to soft (the order
        of the continuation), radii ascending
    """
    emoduli = sorted(sample_emoduli(num_emoduli, e_min, e_max).tolist(),
                     reverse=True)
    return {float(r): list(emoduli)
            for r in sample_radii(num_radii, r_min, r_max)}

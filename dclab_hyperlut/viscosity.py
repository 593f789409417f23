"""Apparent viscosity of RT-DC media [mPa s]

Models and constants are dclab's (``dclab.features.emodulus.viscosity``,
dclab 0.73), reproduced to 1e-9 relative (tested against dclab):

- ``buyukurganci-2022`` (Büyükurgancı 2022, Reichel 2023): MC-PBS as a
  power law ``eta = K gamma^(n-1)`` with temperature-dependent K and n,
  at the wall shear rate of :func:`shear_rate_square_channel`;
- ``herold-2017`` (Herold 2017): MC-PBS power laws with a temperature
  factor ``(T/T0)^-0.866`` (T in °C, as dclab codes it);
- ``kestin-1978``: water.

In addition :class:`PowerLaw` is a medium given by its own consistency
m [Pa s^n] and flow index n, evaluated at the same wall shear rate as
``buyukurganci-2022``.

Two constants look odd and are kept on purpose, so that the numbers equal
dclab's: the wall-shear-rate factor of a square duct (Kozicki) is
``0.6671 + 0.2121/n`` in :func:`shear_rate_square_channel` (used by
``buyukurganci-2022`` and :class:`PowerLaw`) but ``0.6771 + 0.2121/n`` in
``herold-2017``; Kozicki's value is 0.6771. The difference is 1 % in the
shear rate and about 0.4 % in the viscosity at n = 0.6.

Temperatures that give no viscosity (NaN, ±inf, at or below absolute
zero, or a frozen medium: below 0 °C, and 0 °C for ``herold-2017``, see
:const:`LOWEST_TEMPERATURES`) give NaN with an
:class:`~dclab_hyperlut.errors.InvalidTemperatureWarning`; there dclab
returns inf or 0 (±inf), extrapolated numbers (below 0 °C) or raises
(complex powers, division by zero).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal
import warnings

import numpy as np
import numpy.typing as npt

from . import errors
from ._dclab_light import submodule as _dclab_submodule

#: dclab's media names (its ``features.emodulus.viscosity``, read without
#: ``import dclab``)
ALIAS_MEDIA = _dclab_submodule("features.emodulus.viscosity").ALIAS_MEDIA
KNOWN_MEDIA = _dclab_submodule("features.emodulus.viscosity").KNOWN_MEDIA

__all__ = ["ALIAS_MEDIA", "KNOWN_MEDIA", "PowerLaw", "ViscosityModel",
           "get_viscosity", "shear_rate_square_channel",
           "temperature_problem"]

ViscosityModel = Literal["herold-2017", "herold-2017-fallback",
                         "buyukurganci-2022", "kestin-1978"]

#: Temperature validity ranges [°C] of the models
TEMPERATURE_RANGES = {
    "buyukurganci-2022": (22.0, 37.0),
    "herold-2017": (18.0, 26.0),
    "kestin-1978": (0.0, 40.0),
}

#: Absolute zero [°C]
ABSOLUTE_ZERO = -273.15

#: Lowest temperature [°C] at which each model gives a viscosity, and
#: whether that bound itself is allowed. All media are aqueous and
#: frozen below 0 °C (the lower end of ``kestin-1978``'s range, where
#: dclab does not warn); ``herold-2017``'s factor ``(T/T0)^-0.866``
#: (T in °C) is infinite at 0 °C and complex below.
LOWEST_TEMPERATURES = {
    "buyukurganci-2022": (0.0, True),
    "herold-2017": (0.0, False),
    "kestin-1978": (0.0, True),
}

#: buyukurganci-2022: shared constants alpha [1/K] and lambda [K], and per
#: medium (A [Pa s^n], beta [-]). A of 0.49 % is 2.30e-6 since Reichel
#: 2023 rev. 2 (2.23e-6 before), as in dclab.
B22_ALPHA = 0.00223
B22_LAMBDA = 3379.7
B22_MEDIA = {
    "0.49% MC-PBS": (2.30e-6, -0.0056),
    "0.59% MC-PBS": (5.70e-6, -0.0744),
    "0.83% MC-PBS": (16.52e-6, -0.1455),
}

#: herold-2017: per medium (K [Pa s^n], n [-], T0 [°C])
H17_MEDIA = {
    "0.49% MC-PBS": (0.179, 0.677, 23.2),
    "0.59% MC-PBS": (0.360, 0.634, 23.6),
}


@dataclass(frozen=True)
class PowerLaw:
    """A power-law medium ``eta = m * gamma_dot^(n - 1)``

    Parameters
    ----------
    m
        Flow consistency [Pa s^n]
    n
        Flow behaviour index [-], 1 for a Newtonian fluid

    Its apparent viscosity in a channel is taken at the wall shear rate
    of :func:`shear_rate_square_channel`, the definition dclab's
    ``buyukurganci-2022`` model uses.
    """
    m: float
    n: float

    def __post_init__(self):
        for name in ("m", "n"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"Power-law `{name}` must be a positive "
                                 f"finite number, got {value!r}!")

    @classmethod
    def from_medium(cls, medium: str, temperature: float) -> "PowerLaw":
        """The power law of an MC-PBS medium at a temperature
        (Büyükurgancı 2022 / Reichel 2023: ``m = A exp(lambda / T)``,
        ``n = alpha T + beta``)

        Parameters
        ----------
        medium
            An MC-PBS medium (a key of :const:`B22_MEDIA` or an alias)
        temperature
            Temperature [°C], within the model's range

        Raises
        ------
        ValueError
            For another medium or a temperature without a viscosity
        """
        name = canonical_medium(medium)
        if name not in B22_MEDIA:
            raise ValueError(f"No power law for the medium {medium!r}: "
                             f"known are {', '.join(B22_MEDIA)} (give "
                             "another fluid's viscosity or power law)!")
        problem = temperature_problem("buyukurganci-2022", temperature)
        if problem:
            raise ValueError(f"Temperature {temperature!r}: {problem}")
        check_temperature("buyukurganci-2022", temperature)
        kelvin = float(temperature) + 273.15
        log_m, n = b22_power_law(name, kelvin)
        return cls(m=float(np.exp(log_m)), n=float(n))

    def apparent_viscosity(self, channel_width: float, flow_rate: float
                           ) -> float:
        """Apparent viscosity [mPa s] in a square channel

        Parameters
        ----------
        channel_width
            Channel width [µm]
        flow_rate
            Flow rate [µL/s]
        """
        if not flow_rate:
            return np.nan
        shear_rate = shear_rate_square_channel(flow_rate, channel_width,
                                               self.n)
        return self.m * shear_rate**(self.n - 1) * 1e3


def shear_rate_square_channel(flow_rate: float | npt.NDArray,
                              channel_width: float,
                              flow_index: float | npt.NDArray
                              ) -> float | npt.NDArray:
    """Wall shear rate [1/s] of a power-law fluid in a square channel

    ``8 Q / W^3 * (0.6671 + 0.2121 / n)`` as in dclab (see the module
    docstring for the constant).

    Parameters
    ----------
    flow_rate
        Flow rate [µL/s]
    channel_width
        Channel width [µm]
    flow_index
        Flow behaviour index n [-]
    """
    width_mm = channel_width * 1e-3
    return 8 * flow_rate / width_mm**3 * (0.6671 + 0.2121 / flow_index)


def invalid_temperature(model: str, temperature: float | npt.NDArray
                        ) -> npt.NDArray:
    """Where a temperature gives no viscosity with `model`

    Parameters
    ----------
    model
        Key of :const:`LOWEST_TEMPERATURES`; another name only rules out
        non-finite values and those at or below absolute zero
    temperature
        Temperature(s) [°C]

    Returns
    -------
    invalid
        Boolean array shaped like `temperature`: NaN, ±inf, at or below
        absolute zero, or below the frozen medium's bound of
        :const:`LOWEST_TEMPERATURES`
    """
    temperature = np.asarray(temperature, dtype=float)
    invalid = ~np.isfinite(temperature)
    tlow, inclusive = LOWEST_TEMPERATURES.get(model, (ABSOLUTE_ZERO, False))
    # comparisons with NaN are False and silent
    invalid |= temperature < tlow if inclusive else temperature <= tlow
    return invalid


def temperature_problem(model: str, temperature: float) -> str | None:
    """Why a single temperature gives no viscosity, or None

    Parameters
    ----------
    model
        Viscosity model (see :func:`invalid_temperature`);
        "herold-2017-fallback" is "herold-2017"
    temperature
        Temperature [°C]

    Returns
    -------
    problem
        A short description ("not a number", "infinite", "at or below
        absolute zero (-273.15 degC)", "the medium is frozen ...") or
        None for a usable temperature
    """
    if model == "herold-2017-fallback":
        model = "herold-2017"
    value = float(temperature)
    if np.isnan(value):
        return "not a number"
    if np.isinf(value):
        return "infinite"
    if value <= ABSOLUTE_ZERO:
        return f"at or below absolute zero ({ABSOLUTE_ZERO} degC)"
    if invalid_temperature(model, value):
        tlow, inclusive = LOWEST_TEMPERATURES[model]
        return (f"{'below' if inclusive else 'at or below'} {tlow} degC, "
                f"where the medium of the '{model}' model is frozen")
    return None


def screen_temperature(model: str, temperature: float | npt.NDArray
                       ) -> float | npt.NDArray:
    """Temperature(s) with the invalid ones set to NaN, with warnings

    Invalid temperatures (see :func:`invalid_temperature`) give a
    :class:`InvalidTemperatureWarning` naming their count and kind and
    become NaN, so that their viscosity is NaN without RuntimeWarnings.
    Usable temperatures outside the model's range give a
    :class:`TemperatureOutOfRangeWarning` (see :func:`check_temperature`).

    Parameters
    ----------
    model
        Key of :const:`TEMPERATURE_RANGES`
    temperature
        Temperature(s) [°C]

    Returns
    -------
    temperature
        Temperature(s) [°C], a float for a scalar input
    """
    temp = np.asarray(temperature, dtype=float)
    invalid = invalid_temperature(model, temp)
    if np.any(invalid):
        bad = temp[invalid]
        kinds = []
        for label, mask in (("NaN", np.isnan(bad)),
                            ("inf", np.isposinf(bad)),
                            ("-inf", np.isneginf(bad))):
            if np.any(mask):
                kinds.append(label)
        finite = bad[np.isfinite(bad)]
        if np.any(finite <= ABSOLUTE_ZERO):
            kinds.append(f"at or below absolute zero, min. "
                         f"{finite.min():.2f} degC")
        frozen = finite[finite > ABSOLUTE_ZERO]
        if frozen.size:
            tlow, inclusive = LOWEST_TEMPERATURES[model]
            kinds.append(f"{'below' if inclusive else 'at or below'} "
                         f"{tlow} degC, a frozen medium, min. "
                         f"{frozen.min():.2f} degC")
        what = (f"{bad.size} of {temp.size} events" if temp.ndim
                else "the temperature")
        warnings.warn(
            f"For the '{model}' model, {what} cannot give a viscosity "
            f"({', '.join(kinds)}): their Young's modulus is NaN!",
            errors.InvalidTemperatureWarning, stacklevel=4)
        temp = np.where(invalid, np.nan, temp)
    check_temperature(model, temp)
    return temp if temp.ndim else float(temp)


def check_temperature(model: str, temperature: float | npt.NDArray) -> None:
    """Warn with :class:`TemperatureOutOfRangeWarning` outside the range

    Only finite temperatures are judged (see :func:`screen_temperature`
    for the others).

    Parameters
    ----------
    model
        Key of :const:`TEMPERATURE_RANGES`
    temperature
        Temperature(s) [°C]
    """
    tmin, tmax = TEMPERATURE_RANGES[model]
    temperature = np.asarray(temperature, dtype=float)
    finite = temperature[np.isfinite(temperature)]
    if not finite.size:
        return  # nothing to judge (empty or none finite)
    tlo = finite.min()
    thi = finite.max()
    if tlo < tmin or thi > tmax:
        warnings.warn(
            f"For the '{model}' model, the temperature should be in "
            f"[{tmin}, {tmax}] degC! Got min/max of [{tlo:.1f}, {thi:.1f}] "
            f"degC.", errors.TemperatureOutOfRangeWarning, stacklevel=4)


def viscosity_buyukurganci_2022(medium: str, channel_width: float,
                                flow_rate: float,
                                temperature: float | npt.NDArray
                                ) -> float | npt.NDArray:
    """MC-PBS viscosity [mPa s] of Büyükurgancı 2022 / Reichel 2023

    Parameters
    ----------
    medium
        Canonical medium name (a key of :const:`B22_MEDIA`)
    channel_width
        Channel width [µm]
    flow_rate
        Flow rate [µL/s]
    temperature
        Temperature [°C]
    """
    temperature = screen_temperature("buyukurganci-2022", temperature)
    kelvin = np.add(temperature, 273.15)
    log_m, n = b22_power_law(medium, kelvin)
    # m gamma^(n-1) 1e3 as one exp: one transcendental per event instead
    # of a power with a per-event exponent
    log_rate = np.log(0.6671 + 0.2121 / n)
    log_rate += np.log(8 * flow_rate / (channel_width * 1e-3)**3)
    arg = log_m
    arg += (n - 1) * log_rate
    arg += np.log(1e3)
    return np.exp(arg)


def b22_power_law(medium: str, kelvin: float | npt.NDArray
                  ) -> tuple[float | npt.NDArray, float | npt.NDArray]:
    """The power law of Büyükurgancı 2022 of an MC-PBS medium:
    ``(log m, n)`` with ``m = A exp(lambda / T)`` [Pa s^n] and
    ``n = alpha T + beta``

    Parameters
    ----------
    medium
        Canonical medium name (a key of :const:`B22_MEDIA`)
    kelvin
        Temperature(s) [K]
    """
    a, beta = B22_MEDIA[medium]
    return np.log(a) + B22_LAMBDA / kelvin, B22_ALPHA * kelvin + beta


def viscosity_herold_2017(medium: str, channel_width: float,
                          flow_rate: float, temperature: float | npt.NDArray
                          ) -> float | npt.NDArray:
    """MC-PBS viscosity [mPa s] of Herold 2017

    Parameters
    ----------
    medium
        Canonical medium name (a key of :const:`H17_MEDIA`)
    channel_width
        Channel width [µm]
    flow_rate
        Flow rate [µL/s]
    temperature
        Temperature [°C]
    """
    temperature = screen_temperature("herold-2017", temperature)
    k, n, t0 = H17_MEDIA[medium]
    # Herold's eq. 5.2 with Kozicki's 0.6771; all factors but the
    # bracket reduce to 8 Q / W^3 [1/s]
    shear_rate = 8 * flow_rate * 1e-9 / (channel_width * 1e-6)**3 \
        * (0.6771 + 0.2121 / n)
    temp_corr = np.power(np.divide(temperature, t0), -0.866)
    return k * shear_rate**(n - 1) * temp_corr * 1e3


def viscosity_water_kestin_1978(temperature: float | npt.NDArray
                                ) -> float | npt.NDArray:
    """Viscosity of water [mPa s], Kestin 1978 eq. 15

    Parameters
    ----------
    temperature
        Temperature [°C]
    """
    temperature = screen_temperature("kestin-1978", temperature)
    dt = np.subtract(20, temperature)
    right = dt / (np.add(temperature, 96)) \
        * (1.2364 - 1.37e-3 * dt + 5.7e-6 * dt**2)
    return 1.002 * 10**right


def canonical_medium(medium: str) -> str:
    """Canonical name of a known medium, or ValueError naming it"""
    if not isinstance(medium, str) or medium not in ALIAS_MEDIA:
        raise ValueError(
            f"Unknown medium {medium!r}: give one of {', '.join(KNOWN_MEDIA)}"
            " or its viscosity in mPa s (or a PowerLaw)!")
    return ALIAS_MEDIA[medium]


def get_viscosity(medium: str | PowerLaw = "0.49% MC-PBS",
                  channel_width: float = 20.0,
                  flow_rate: float = 0.16,
                  temperature: float | npt.NDArray | None = 23.0,
                  model: ViscosityModel = "herold-2017-fallback"
                  ) -> float | npt.NDArray:
    """Apparent viscosity [mPa s] of an RT-DC medium

    Same signature, defaults and semantics as dclab's ``get_viscosity``,
    plus power-law media, and NaN (with an
    :class:`~dclab_hyperlut.errors.InvalidTemperatureWarning`) for
    temperatures that give no viscosity (see the module docstring).

    Parameters
    ----------
    medium
        A known medium name (see :const:`KNOWN_MEDIA`) or a
        :class:`PowerLaw`
    channel_width
        Channel width [µm]
    flow_rate
        Flow rate [µL/s]; zero gives NaN except for water
    temperature
        Temperature(s) [°C]; ignored (must be None) for a
        :class:`PowerLaw`
    model
        Viscosity model for MC-PBS; ignored for water (always
        ``kestin-1978``) and for a :class:`PowerLaw`

    Returns
    -------
    viscosity
        Apparent viscosity [mPa s], a float or an array shaped like
        `temperature`
    """
    if isinstance(medium, PowerLaw):
        if temperature is not None:
            raise ValueError("A PowerLaw medium is defined at one temperature:"
                             " `temperature` must be None!")
        return medium.apparent_viscosity(channel_width, flow_rate)
    medium = canonical_medium(medium)
    if temperature is None:
        raise ValueError(f"The viscosity of '{medium}' needs a temperature!")
    if medium == "water":
        return viscosity_water_kestin_1978(temperature)
    if not flow_rate:
        return np.nan
    if model == "herold-2017-fallback":
        warnings.warn(
            "dclab 0.48.0 introduced a more accurate model for computing the "
            "MC-PBS viscosity. You are now using the old model 'herold-2017'."
            " Unless you are reproducing an old analysis pipeline, you should "
            "consider passing 'buyukurganci-2022' as a viscosity model!",
            DeprecationWarning, stacklevel=2)
        model = "herold-2017"
    if model == "herold-2017":
        if medium not in H17_MEDIA:
            raise NotImplementedError(
                f"Medium {medium} not supported for model `herold-2017`!")
        return viscosity_herold_2017(medium, channel_width, flow_rate,
                                     temperature)
    elif model == "buyukurganci-2022":
        return viscosity_buyukurganci_2022(medium, channel_width, flow_rate,
                                           temperature)
    raise NotImplementedError(f"Unknown viscosity model {model!r} for MC-PBS "
                              "(use 'buyukurganci-2022' or 'herold-2017')!")

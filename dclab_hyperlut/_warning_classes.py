"""The warning classes of :mod:`dclab_hyperlut.errors` (they subclass
dclab's, hence a module of their own, imported on first use)"""
from __future__ import annotations

from dclab.features.emodulus import (
    KnowWhatYouAreDoingWarning as _DclabKnowWhatYouAreDoingWarning)
from dclab.features.emodulus import (
    YoungsModulusLookupTableExceededWarning as _DclabLUTExceededWarning)
from dclab.features.emodulus.viscosity import (
    TemperatureOutOfRangeWarning as _DclabTemperatureOutOfRangeWarning)
from dclab.warn import PipelineWarning


class HyperLUTWarning(PipelineWarning):
    """Base class of all warnings issued by dclab-hyperlut"""
    __module__ = "dclab_hyperlut.errors"


class LookupTableExceededWarning(HyperLUTWarning):
    """More than 10 % of the events lie outside the table support of the
    quantity looked up

    Those events get NaN, as in dclab.
    """
    __module__ = "dclab_hyperlut.errors"


class YoungsModulusLookupTableExceededWarning(LookupTableExceededWarning,
                                              _DclabLUTExceededWarning):
    """More than 10 % of the events lie outside the table support of the
    Young's modulus (dclab's warning)

    Those events get NaN, as in dclab.
    """
    __module__ = "dclab_hyperlut.errors"


class TemperatureOutOfRangeWarning(HyperLUTWarning,
                                   _DclabTemperatureOutOfRangeWarning):
    """The temperature is outside the validity range of a viscosity model"""
    __module__ = "dclab_hyperlut.errors"


class InvalidTemperatureWarning(TemperatureOutOfRangeWarning):
    """A temperature gives no viscosity: NaN, ±inf, at or below absolute
    zero, or a frozen medium (see
    :const:`dclab_hyperlut.viscosity.LOWEST_TEMPERATURES`)

    Those events get NaN. dclab warns with its
    ``TemperatureOutOfRangeWarning`` for ±inf (and returns inf or 0),
    hence the subclass.
    """
    __module__ = "dclab_hyperlut.errors"


class ExtrapolationWarning(HyperLUTWarning, _DclabKnowWhatYouAreDoingWarning):
    """Young's modulus values were extrapolated outside the table support"""
    __module__ = "dclab_hyperlut.errors"

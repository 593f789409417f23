"""Warnings and exceptions of dclab-hyperlut

There is one warning class per numerical risk. Where dclab has a warning
for the same risk, ours subclasses it, so that a filter written for
dclab (``warnings.simplefilter("ignore", dclab_class)``) also applies
to dclab-hyperlut.
"""
from __future__ import annotations

from dclab.features.emodulus import (
    KnowWhatYouAreDoingWarning as _DclabKnowWhatYouAreDoingWarning,
    YoungsModulusLookupTableExceededWarning as _DclabLUTExceededWarning,
)
from dclab.features.emodulus.viscosity import (
    TemperatureOutOfRangeWarning as _DclabTemperatureOutOfRangeWarning,
)
from dclab.warn import PipelineWarning


class HyperLUTWarning(PipelineWarning):
    """Base class of all warnings issued by dclab-hyperlut"""


class YoungsModulusLookupTableExceededWarning(HyperLUTWarning,
                                              _DclabLUTExceededWarning):
    """More than 10 % of the events lie outside the table support

    Those events get NaN, as in dclab.
    """


class TemperatureOutOfRangeWarning(HyperLUTWarning,
                                   _DclabTemperatureOutOfRangeWarning):
    """The temperature is outside the validity range of a viscosity model"""


class ExtrapolationWarning(HyperLUTWarning, _DclabKnowWhatYouAreDoingWarning):
    """Young's modulus values were extrapolated outside the table support"""


class LUTError(ValueError):
    """A look-up table cannot be found, read or used"""


class LUTFormatError(LUTError):
    """A look-up table file is malformed (metadata, units, columns)"""


class DatasetError(ValueError):
    """An RT-DC dataset lacks what the Young's modulus computation needs"""

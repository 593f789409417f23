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


class InvalidTemperatureWarning(TemperatureOutOfRangeWarning):
    """A temperature gives no viscosity: NaN, ±inf, at or below absolute
    zero, or a frozen medium (see
    :const:`dclab_hyperlut.viscosity.LOWEST_TEMPERATURES`)

    Those events get NaN. dclab warns with its
    ``TemperatureOutOfRangeWarning`` for ±inf (and returns inf or 0),
    hence the subclass.
    """


class ExtrapolationWarning(HyperLUTWarning, _DclabKnowWhatYouAreDoingWarning):
    """Young's modulus values were extrapolated outside the table support"""


class LUTError(ValueError):
    """A look-up table cannot be found, read or used"""


class LUTFormatError(LUTError):
    """A look-up table file is malformed (metadata, units, columns)"""


class DatasetError(ValueError):
    """An RT-DC dataset lacks what the Young's modulus computation needs"""


def describe_error(exc: BaseException) -> str:
    """One line naming the reason of a failed conversion"""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if isinstance(exc, (DatasetError, LUTError)):
        return text
    if isinstance(exc, FileNotFoundError):
        return "file not found"
    if isinstance(exc, PermissionError):
        return f"permission denied: {exc.filename or text}"
    if isinstance(exc, OSError):
        if "file signature not found" in text:
            return "not an HDF5 file (not an RT-DC measurement)"
        if "truncated" in text:
            return "truncated HDF5 file (incomplete copy?)"
        if "Unable to" in text or "HDF5" in text or "h5" in text.lower():
            return f"corrupted HDF5 file ({text})"
        return f"I/O error: {text}"
    return f"{type(exc).__name__}: {text}"

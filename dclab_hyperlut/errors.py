"""Warnings and exceptions of dclab-hyperlut

There is one warning class per numerical risk. Where dclab has a warning
for the same risk, ours subclasses it, so that a filter written for
dclab (``warnings.simplefilter("ignore", dclab_class)``) also applies
to dclab-hyperlut.
"""
from __future__ import annotations

#: The warning classes, defined in :mod:`._warning_classes` (which
#: imports dclab, 1-2.6 s) when first used: a conversion that issues no
#: warning does not import dclab
WARNINGS = ("HyperLUTWarning", "LookupTableExceededWarning",
            "YoungsModulusLookupTableExceededWarning",
            "TemperatureOutOfRangeWarning", "InvalidTemperatureWarning",
            "ExtrapolationWarning")


def __getattr__(name: str):
    if name in WARNINGS:
        from . import _warning_classes
        value = getattr(_warning_classes, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(WARNINGS))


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

"""dclab-hyperlut: hyperelastic Young's-modulus look-up tables for RT-DC

Importing the package registers the tables in lut_data/ with dclab, so
that ``ds.config["calculation"]["emodulus lut"] = "<identifier>"`` makes
dclab's own ``ds["emodulus"]`` use them.

The names below are imported on first use, and the registration happens
as soon as dclab is imported (at once if it already is, see
:mod:`dclab_hyperlut._dclab_hook`): the command line does not pay for
dclab, SciPy and pandas when a command does not need them.
"""
import importlib as _importlib

from ._source_tree import sibling_path as _sibling_path

__path__ += _sibling_path(__path__[0])  # noqa: F821 (lut_data/, solver/)

from . import _dclab_hook  # noqa: E402
from ._version import __version__  # noqa: E402

#: Public name -> submodule defining it, imported on first access
_EXPORTS = {
    "available_tables": "catalog", "default_lut": "catalog",
    "load_table": "catalog", "register_with_dclab": "catalog",
    "get_emodulus": "compute", "get_quantity": "compute",
    "emodulus": "dataset", "event_quantities": "dataset",
    "DatasetError": "errors", "ExtrapolationWarning": "errors",
    "HyperLUTWarning": "errors", "InvalidTemperatureWarning": "errors",
    "LUTError": "errors", "LookupTableExceededWarning": "errors",
    "LUTFormatError": "errors",
    "TemperatureOutOfRangeWarning": "errors",
    "YoungsModulusLookupTableExceededWarning": "errors",
    "Fluid": "table", "LookupTable": "table",
    "QUANTITIES": "quantities",
    "PowerLaw": "viscosity", "get_viscosity": "viscosity",
}

#: Submodules that were attributes of the package when it imported them
_SUBMODULES = ("catalog", "compute", "dataset", "errors", "grid", "lookup",
               "pxcorr", "quantities", "scale", "table", "viscosity")

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        module = _importlib.import_module(f".{_EXPORTS[name]}", __name__)
        value = getattr(module, name)
    elif name in _SUBMODULES:
        value = _importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute "
                             f"{name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | set(_SUBMODULES))


_dclab_hook.install()

"""dclab's self-contained submodules without ``import dclab``

``import dclab`` takes 1-2.6 s (it imports its whole package, SciPy
included). A few of its submodules only need NumPy: its definitions
(metadata keys and their types), its version, its media names, its
text-table reader. :func:`submodule` returns such a submodule, executed
from dclab's own files, so that nothing of dclab is re-implemented:

- dclab itself when it is imported already (the same objects);
- otherwise the submodule loaded under a private package name
  (:const:`ALIAS`), whose parent packages are placeholders that do not
  execute dclab's ``__init__`` files. A later ``import dclab`` is not
  affected (it loads its own copies).

Only submodules whose imports stay inside :const:`LIGHT` may be loaded
this way; where a dclab version's submodule imports more, it is taken
from ``import dclab`` instead.
"""
from __future__ import annotations

import importlib
import importlib.util
import pathlib
import sys
import types

#: Private name of dclab's package when loaded without its ``__init__``
ALIAS = "dclab_hyperlut._dclab_light_pkg"

#: Submodules that import nothing heavy (NumPy and each other only)
LIGHT = ("_version", "definitions", "warn", "features.emodulus.viscosity",
         "features.emodulus.load")


def dclab_folder() -> pathlib.Path:
    """dclab's package folder, found without importing dclab"""
    module = sys.modules.get("dclab")
    if module is not None and getattr(module, "__file__", None):
        return pathlib.Path(module.__file__).parent
    spec = importlib.util.find_spec("dclab")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("dclab is not installed")
    return pathlib.Path(list(spec.submodule_search_locations)[0])


def dclab_imported() -> bool:
    """Whether ``import dclab`` has completed in this process"""
    module = sys.modules.get("dclab")
    spec = getattr(module, "__spec__", None)
    return module is not None and not getattr(spec, "_initializing", False)


def _placeholder(name: str, folder: pathlib.Path) -> None:
    if name not in sys.modules:
        pkg = types.ModuleType(name)
        pkg.__path__ = [str(folder)]
        pkg.__package__ = name
        sys.modules[name] = pkg


def submodule(name: str) -> types.ModuleType:
    """dclab's submodule `name` (e.g. "definitions"), see the module
    docstring"""
    if name not in LIGHT:
        raise ValueError(f"dclab.{name} is not a light submodule")
    if dclab_imported():
        return importlib.import_module(f"dclab.{name}")
    try:
        folder = dclab_folder()
        _placeholder(ALIAS, folder)
        parts = name.split(".")
        for i in range(1, len(parts)):
            _placeholder(".".join([ALIAS, *parts[:i]]),
                         folder.joinpath(*parts[:i]))
        return importlib.import_module(f"{ALIAS}.{name}")
    except ImportError:
        # another dclab whose submodule imports more: dclab itself
        return importlib.import_module(f"dclab.{name}")


def version() -> str:
    """dclab's version string (``dclab.__version__``)"""
    return submodule("_version").version

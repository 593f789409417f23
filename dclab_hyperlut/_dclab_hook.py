"""Registration of this package's tables with dclab, once dclab is imported

``import dclab_hyperlut`` does not import dclab (1-2 s): the command
line's ``--help``, ``--version`` and ``luts`` do not need it. The tables
in lut_data/ are still registered with dclab as documented, at the
moment dclab becomes available: at once if dclab is already imported,
otherwise right after ``import dclab`` has finished (an import hook on
sys.meta_path), by whichever module imports it.

When dclab is imported from within one of this package's modules (most
of them import it), the registration waits until that module has
finished executing: the registration itself imports those modules.
"""
from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import threading
import warnings

_lock = threading.RLock()
#: Whether the tables were registered (or registration failed once)
_done = False
#: Whether the registration is running (it imports modules itself)
_running = False
#: Number of this package's modules being executed right now
_depth = 0


def _hooked(fullname: str) -> bool:
    return fullname == "dclab" or fullname.startswith("dclab_hyperlut.")


class _Loader(importlib.abc.Loader):
    """A module's loader that reports the end of its execution"""

    def __init__(self, loader: importlib.abc.Loader, fullname: str):
        self._loader = loader
        self._ours = fullname != "dclab"

    def __getattr__(self, name: str):
        # get_resource_reader, get_source, is_package, ... as the original
        return getattr(self._loader, name)

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        global _depth
        if self._ours:
            with _lock:
                _depth += 1
        try:
            self._loader.exec_module(module)
        finally:
            if self._ours:
                with _lock:
                    _depth -= 1
        # dclab counts as imported once its own code has run (importlib
        # clears `_initializing` only after this method returns)
        _maybe_register(dclab_executed=not self._ours)


class _Finder(importlib.abc.MetaPathFinder):
    """Wraps the loaders of dclab and of this package's modules"""

    def find_spec(self, fullname, path, target=None):
        if not _hooked(fullname):
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        if spec.loader is not None and hasattr(spec.loader, "exec_module") \
                and not isinstance(spec.loader, _Loader):
            spec.loader = _Loader(spec.loader, fullname)
        return spec


_finder = _Finder()


def _dclab_ready() -> bool:
    module = sys.modules.get("dclab")
    spec = getattr(module, "__spec__", None)
    return module is not None and not getattr(spec, "_initializing", False)


def _maybe_register(dclab_executed: bool = False) -> None:
    """Register the tables if dclab is imported and nothing of ours is
    half executed"""
    global _done, _running
    with _lock:
        if _done or _running or _depth \
                or not (dclab_executed or _dclab_ready()):
            return
        _running = True
    try:
        from .catalog import register_with_dclab
        from .dclab_features import register
        register_with_dclab()
        register()
    except Exception as exc:  # never break the import that triggered it
        warnings.warn("dclab-hyperlut could not register its tables with "
                      f"dclab ({type(exc).__name__}: {exc}); call "
                      "dclab_hyperlut.register_with_dclab() to see why.",
                      RuntimeWarning, stacklevel=2)
    finally:
        with _lock:
            _done = True
            _running = False
        uninstall()


def install() -> None:
    """Register the tables now if dclab is imported, else when it is"""
    with _lock:
        if _done:
            return
        if _finder not in sys.meta_path:
            sys.meta_path.insert(0, _finder)
    _maybe_register()


def uninstall() -> None:
    """Remove the import hook (the loaders it wrapped stay harmless)"""
    with _lock:
        while _finder in sys.meta_path:
            sys.meta_path.remove(_finder)


def registered() -> bool:
    """Whether the automatic registration has run"""
    return _done

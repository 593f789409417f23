"""Finding tables: lut_data/, dclab's built-ins, files; registration

Resolution order of a table given by name or path, as in dclab's
``get_lut_path``: an existing file path first, then this package's
tables (lut_data/) and the user's own (:func:`user_tables_dir`), then
dclab's built-in tables, then tables registered with dclab
(``register_lut``).
"""
from __future__ import annotations

from importlib import resources
import os
import pathlib
import tempfile
import threading
import warnings

from ._dclab_light import dclab_folder, dclab_imported
from .errors import LUTError
from .table import LookupTable, file_digest

#: Table used when none is given: dclab's square-channel table. This
#: package's own square-channel table becomes the default once its support
#: covers HE-3D-FEM-22's (at least 99 % of its records with D > 5e-4 and
#: 99.5 % of ``dclab-hyperlut example``'s events with a finite modulus), so
#: that the default never gives more NaN than dclab's table.
DEFAULT_LUT = "HE-3D-FEM-22"

_cache: dict[tuple, LookupTable] = {}
_cache_lock = threading.Lock()


def lut_data_dir() -> pathlib.Path:
    """Folder of this package's table files (wheel or editable install)"""
    return pathlib.Path(str(resources.files("dclab_hyperlut.lut_data")))


#: Environment variable naming the folder of the user's own tables
USER_TABLES_ENV = "DCLAB_HYPERLUT_TABLES"


def user_tables_dir() -> pathlib.Path:
    """Folder of the user's own tables (``dclab-hyperlut table``):
    ``$DCLAB_HYPERLUT_TABLES``, else
    ``$XDG_DATA_HOME/dclab-hyperlut/tables`` or
    ``~/.local/share/dclab-hyperlut/tables``"""
    base = os.environ.get(USER_TABLES_ENV)
    if base:
        return pathlib.Path(base)
    xdg = os.environ.get("XDG_DATA_HOME") or os.path.join(
        os.path.expanduser("~"), ".local", "share")
    return pathlib.Path(xdg) / "dclab-hyperlut" / "tables"


def _source_of(path: pathlib.Path) -> str:
    """The source of a table file: "user" in :func:`user_tables_dir`,
    else "lut_data"
    """
    return "user" if path.parent == user_tables_dir() else "lut_data"


def lut_data_files() -> dict[str, pathlib.Path]:
    """This package's tables and the user's (:func:`user_tables_dir`):
    identifier -> HDF5 file; a user table never shadows a shipped one"""
    files = {}
    for path in sorted(user_tables_dir().glob("*.h5")):
        try:
            table = load_table(path, source="user")
        except LUTError as exc:
            warnings.warn(f"Skipping the user table {path}: {exc}",
                          RuntimeWarning, stacklevel=2)
            continue
        files[table.identifier] = path
    for path in sorted(lut_data_dir().glob("*.h5")):
        table = load_table(path, source="lut_data")
        files[table.identifier] = path
    return files


def default_lut() -> str:
    """Identifier of the default table (see :const:`DEFAULT_LUT`)"""
    return DEFAULT_LUT


def _dclab_internal_luts() -> dict[str, pathlib.Path]:
    """dclab's built-in tables: identifier -> text file

    dclab's ``get_internal_lut_names_dict`` once dclab is imported;
    before, the same files (``lut_<identifier>.txt`` next to its
    ``load`` module) found without importing dclab.
    """
    if dclab_imported():
        from dclab.features.emodulus import load as dload
        return {ident: pathlib.Path(str(resources.files(
            "dclab.features.emodulus") / name))
            for ident, name in dload.get_internal_lut_names_dict().items()}
    folder = dclab_folder() / "features" / "emodulus"
    return {p.stem[4:]: p for p in sorted(folder.glob("lut_*.txt"))}


def dclab_identifiers() -> list[str]:
    """dclab's built-in tables"""
    return sorted(_dclab_internal_luts())


def _dclab_lut_path(lut_data: str) -> pathlib.Path:
    """dclab's ``get_lut_path`` (built-in or registered identifier);
    ValueError for an unknown one. Tables are registered only once dclab
    is imported: before, only the built-in ones exist."""
    if dclab_imported():
        from dclab.features.emodulus.load import get_lut_path
        return pathlib.Path(get_lut_path(lut_data))
    internal = _dclab_internal_luts()
    if str(lut_data) not in internal:
        raise ValueError(f"unknown LUT {lut_data!r}")
    return internal[str(lut_data)]


def load_table(lut_data: str | pathlib.Path | tuple | LookupTable,
               source: str | None = None) -> LookupTable:
    """Resolve and load a table, cached by file path and modification

    Parameters
    ----------
    lut_data
        A :class:`LookupTable`, an identifier (ours, dclab's built-in
        or registered with dclab), a path to an HDF5 table or to a
        dclab text table, or a tuple (array, metadata) as dclab accepts
    source
        Override the source label of the loaded table
    """
    if isinstance(lut_data, LookupTable):
        return lut_data
    if isinstance(lut_data, tuple):
        return LookupTable.from_dclab(lut_data)
    if not isinstance(lut_data, (str, os.PathLike)):
        raise LUTError("`lut_data` must be an identifier, a path, a "
                       "LookupTable or a tuple (array, metadata), got "
                       f"{type(lut_data).__name__}!")
    path = pathlib.Path(lut_data)
    if not path.exists():
        ours = lut_data_files()
        if str(lut_data) in ours:
            path = ours[str(lut_data)]
            source = source or _source_of(path)
        else:
            try:
                path = _dclab_lut_path(lut_data)
            except ValueError:
                known = sorted(set(ours) | set(dclab_identifiers()))
                raise LUTError(f"Unknown LUT {str(lut_data)!r}: not a file "
                               f"and not one of {', '.join(known)} (nor "
                               "registered with dclab)!") from None
            if str(lut_data) in dclab_identifiers():
                source = source or "dclab"
    path = path.resolve()
    if not path.is_file():
        raise LUTError(f"LUT path '{path}' is not a file!")
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    with _cache_lock:
        table = _cache.get(key)
    if table is None:
        if _is_hdf5(path):
            table = LookupTable.from_hdf5(path, source=source or "file")
        else:
            table = LookupTable.from_dclab(path, source=source or "file")
        with _cache_lock:
            table = _cache.setdefault(key, table)
    return table


def _is_hdf5(path: pathlib.Path) -> bool:
    with open(path, "rb") as fd:
        return fd.read(8) == b"\x89HDF\r\n\x1a\n"


def available_tables() -> list[LookupTable]:
    """Every table this package can use: ours first, then dclab's"""
    tables = [load_table(p, source=_source_of(p))
              for p in lut_data_files().values()]
    tables += [load_table(ident) for ident in dclab_identifiers()]
    return tables


def text_cache_dir() -> pathlib.Path:
    """Folder for the dclab-format copies of our HDF5 tables"""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(
        os.path.expanduser("~"), ".cache")
    path = pathlib.Path(base) / "dclab_hyperlut" / "luts"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError:
        path = pathlib.Path(tempfile.gettempdir()) / "dclab_hyperlut-luts"
        path.mkdir(parents=True, exist_ok=True)
    return path


def register_with_dclab(paths: list[pathlib.Path] | None = None
                        ) -> dict[str, pathlib.Path]:
    """Register HDF5 tables with dclab, so that ``ds["emodulus"]`` can use
    them by identifier

    dclab reads only its text format, so each table is written once to
    a text copy in :func:`text_cache_dir` (named by the content hash).
    Registration is idempotent: an identifier dclab already knows is
    left as it is.

    Parameters
    ----------
    paths
        HDF5 tables (default: every table in lut_data/)

    Returns
    -------
    registered
        Identifier -> text file dclab uses, for every table given
    """
    from dclab.features.emodulus import load as dload
    if paths is None:
        paths = list(lut_data_files().values())
    out = {}
    for path in paths:
        table = load_table(path, source=_source_of(path))
        ident = table.identifier
        if ident in dload.get_internal_lut_names_dict():
            raise LUTError(f"Table '{path}' uses the identifier '{ident}' of "
                           "a dclab built-in table!")
        if ident in dload.EXTERNAL_LUTS:
            out[ident] = pathlib.Path(dload.EXTERNAL_LUTS[ident])
            continue
        text = text_cache_dir() / f"{ident}-{file_digest(path)[:12]}.txt"
        if not text.exists():
            table.to_dclab_text(text)
        dload.register_lut(str(text), identifier=ident)
        out[ident] = text
    return out

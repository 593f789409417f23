"""The regular grids of the tables, cached on disk between processes

Building a table's grid (:func:`~dclab_hyperlut.grid.build_grid`) takes
0.2-0.7 s, once per table and process; loading it from the cache takes
a few tens of milliseconds (see ``benchmarks/results_convert_process.md``).

Cache folder: ``$DCLAB_HYPERLUT_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/dclab-hyperlut`` or ``~/.cache/dclab-hyperlut``, sub-folder
``grids``. One uncompressed ``.npz`` file per grid, named by a SHA-256 of
what the grid depends on: :const:`~dclab_hyperlut.grid.GRID_VERSION`, the
table's records (abscissa, deformation, modulus), the grid's shape, axis
and tolerance. A changed table or a new grid version thus gets a new
file; files of other grid versions are removed when a grid is stored.

Concurrent processes may build the same grid: each writes a temporary
file in the cache folder and renames it into place (``os.replace``,
atomic), so that a reader sees a complete file or none. A file that does
not load (truncated, corrupt, another key) is ignored and rebuilt. A
cache folder that cannot be created or written disables the cache
without a word: the grid is built, as without a cache.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import tempfile

import numpy as np
import numpy.typing as npt

from .cell_triangles import CellTriangles
from .grid import (DEFAULT_SHAPE, EXACT_TOLERANCE, GRID_VERSION, Axis,
                   RegularGrid, build_grid)

#: Environment variable naming the cache folder ("" disables the cache)
CACHE_ENV = "DCLAB_HYPERLUT_CACHE_DIR"

#: Scalar fields of :class:`RegularGrid` stored with its arrays
_SCALARS = ("x0", "dx", "y0", "dy", "x_norm", "y_norm")
_ARRAYS = ("padded", "exact_cells", "coefficients")
#: Arrays of the marked cells' triangles, stored with this prefix
_MARKED = "marked_"


def cache_dir() -> pathlib.Path | None:
    """Folder of the cached grids, or None when caching is disabled

    ``$DCLAB_HYPERLUT_CACHE_DIR`` (the empty string disables the
    cache), else ``$XDG_CACHE_HOME/dclab-hyperlut`` or
    ``~/.cache/dclab-hyperlut``; sub-folder ``grids``.
    """
    base = os.environ.get(CACHE_ENV)
    if base is None:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(
            os.path.expanduser("~"), ".cache")
        base = os.path.join(xdg, "dclab-hyperlut")
    elif not base:
        return None
    return pathlib.Path(base) / "grids"


def grid_key(x: npt.NDArray, y: npt.NDArray, z: npt.NDArray,
             shape: tuple[int, int], y_axis: Axis | None,
             exact_tolerance: float) -> str:
    """SHA-256 (hex) of everything a grid depends on"""
    h = hashlib.sha256()
    h.update(repr((GRID_VERSION, tuple(int(s) for s in shape), y_axis,
                   float(exact_tolerance), x.size)).encode())
    for arr in (x, y, z):
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    return h.hexdigest()


def _file_name(key: str) -> str:
    return f"grid-v{GRID_VERSION}-{key[:40]}.npz"


def load_cached(path: pathlib.Path, key: str, x: npt.NDArray,
                y: npt.NDArray, z: npt.NDArray) -> RegularGrid | None:
    """The grid stored in `path`, or None if it is absent or unusable"""
    try:
        with np.load(path, allow_pickle=False) as npz:
            if str(npz["key"]) != key:
                return None
            fields = {name: float(npz[name]) for name in _SCALARS}
            fields.update({name: npz[name] for name in _ARRAYS})
            marked = CellTriangles(
                values=z, **{name: npz[_MARKED + name]
                             for name in CellTriangles.STORED})
            y_axis = str(npz["y_axis"])
    except FileNotFoundError:
        return None
    except Exception:  # truncated, corrupt or foreign: rebuild
        return None
    padded = fields["padded"]
    nodes = (padded.ndim == 2 and fields["exact_cells"].shape == padded.shape
             and fields["coefficients"].shape == (padded.size, 4))
    if not nodes or y_axis not in ("linear", "log"):
        return None
    points = np.column_stack([x / fields["x_norm"], y / fields["y_norm"]])
    return RegularGrid(y_axis=y_axis, points=points, marked=marked,
                       **fields)


def store(grid: RegularGrid, folder: pathlib.Path, key: str) -> bool:
    """Write `grid` to the cache (atomically); False if that failed"""
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-grid-",
                                   suffix=".npz")
        with os.fdopen(fd, "wb") as fobj:
            np.savez(fobj, key=np.array(key), y_axis=np.array(grid.y_axis),
                     **{name: np.float64(getattr(grid, name))
                        for name in _SCALARS},
                     **{name: getattr(grid, name) for name in _ARRAYS},
                     **{_MARKED + name: getattr(grid.marked, name)
                        for name in CellTriangles.STORED})
        os.replace(tmp, folder / _file_name(key))
        tmp = None
    except OSError:
        return False
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    _remove_other_versions(folder)
    return True


def _remove_other_versions(folder: pathlib.Path) -> None:
    current = f"grid-v{GRID_VERSION}-"
    for path in folder.glob("grid-v*.npz"):
        if not path.name.startswith(current):
            try:
                path.unlink()
            except OSError:
                pass


def cached_grid(x: npt.ArrayLike, y: npt.ArrayLike, z: npt.ArrayLike,
                shape: tuple[int, int] = DEFAULT_SHAPE,
                y_axis: Axis | None = None,
                exact_tolerance: float = EXACT_TOLERANCE) -> RegularGrid:
    """:func:`~dclab_hyperlut.grid.build_grid`, through the disk cache

    Parameters are those of :func:`~dclab_hyperlut.grid.build_grid`;
    the grid returned is identical to the one it builds.
    """
    x = np.ascontiguousarray(x, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    z = np.ascontiguousarray(z, dtype=float)
    folder = cache_dir()
    if folder is None:
        return build_grid(x, y, z, shape=shape, y_axis=y_axis,
                          exact_tolerance=exact_tolerance)
    key = grid_key(x, y, z, shape, y_axis, exact_tolerance)
    grid = load_cached(folder / _file_name(key), key, x, y, z)
    if grid is None:
        grid = build_grid(x, y, z, shape=shape, y_axis=y_axis,
                          exact_tolerance=exact_tolerance)
        store(grid, folder, key)
    return grid

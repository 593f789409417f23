"""The tables' grids cached on disk (dclab_hyperlut.grid_cache)"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from dclab_hyperlut import grid, grid_cache

from conftest import make_table

FIELDS = ("x0", "dx", "y0", "dy", "y_axis", "x_norm", "y_norm")
ARRAYS = ("padded", "exact_cells", "coefficients")


@pytest.fixture(autouse=True)
def grid_cache_dir(tmp_path, monkeypatch):
    """An empty cache folder per test (the suite's one is shared)"""
    monkeypatch.setenv(grid_cache.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache" / "grids"


def table_xyz(n=40):
    table = make_table(n=n)
    return (table.column("area_um"), table.column("deform"),
            table.column("emodulus"))


def assert_same_grid(a, b):
    for name in FIELDS:
        assert getattr(a, name) == getattr(b, name), name
    for name in ARRAYS:
        got, want = getattr(a, name), getattr(b, name)
        assert got.dtype == want.dtype and got.shape == want.shape, name
        assert np.array_equal(got, want, equal_nan=True), name
    xs, ys = np.meshgrid(np.linspace(20, 310, 37), np.linspace(0, 0.11, 41))
    assert np.array_equal(a.evaluate_exact(xs, ys), b.evaluate_exact(xs, ys),
                          equal_nan=True)


def cache_files(folder):
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_cache_dir_from_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(grid_cache.CACHE_ENV, str(tmp_path))
    assert grid_cache.cache_dir() == tmp_path / "grids"
    monkeypatch.setenv(grid_cache.CACHE_ENV, "")
    assert grid_cache.cache_dir() is None
    monkeypatch.delenv(grid_cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert grid_cache.cache_dir() == tmp_path / "xdg" / "dclab-hyperlut" \
        / "grids"


def test_hit_is_identical_to_a_fresh_build(grid_cache_dir, monkeypatch):
    x, y, z = table_xyz()
    fresh = grid.build_grid(x, y, z, shape=(64, 48))
    first = grid_cache.cached_grid(x, y, z, shape=(64, 48))
    assert_same_grid(first, fresh)
    files = cache_files(grid_cache_dir)
    assert len(files) == 1 and files[0].startswith(
        f"grid-v{grid.GRID_VERSION}-")

    def no_build(*args, **kwargs):
        raise AssertionError("built although cached")
    monkeypatch.setattr(grid_cache, "build_grid", no_build)
    hit = grid_cache.cached_grid(x, y, z, shape=(64, 48))
    assert_same_grid(hit, fresh)


def test_table_grid_goes_through_the_cache(grid_cache_dir):
    table = make_table(n=30)
    assert_same_grid(table.grid(shape=(40, 40)),
                     grid.build_grid(table.column("area_um"),
                                     table.column("deform"),
                                     table.column("emodulus"), (40, 40)))
    assert len(cache_files(grid_cache_dir)) == 1
    # a new table object (a new process) loads it
    assert_same_grid(make_table(n=30).grid(shape=(40, 40)),
                     table.grid(shape=(40, 40)))


def test_key_covers_records_shape_and_version(monkeypatch):
    x, y, z = table_xyz()
    key = grid_cache.grid_key(x, y, z, (8, 8), None, 3e-4)
    z2 = z.copy()
    z2[7] += 1e-12
    assert grid_cache.grid_key(x, y, z2, (8, 8), None, 3e-4) != key
    assert grid_cache.grid_key(x, y, z, (8, 9), None, 3e-4) != key
    assert grid_cache.grid_key(x, y, z, (8, 8), None, 1e-4) != key
    monkeypatch.setattr(grid_cache, "GRID_VERSION", grid.GRID_VERSION + 1)
    assert grid_cache.grid_key(x, y, z, (8, 8), None, 3e-4) != key


def test_other_versions_are_removed(grid_cache_dir, monkeypatch):
    x, y, z = table_xyz()
    grid_cache.cached_grid(x, y, z, shape=(16, 16))
    old = cache_files(grid_cache_dir)
    monkeypatch.setattr(grid_cache, "GRID_VERSION", grid.GRID_VERSION + 1)
    grid_cache.cached_grid(x, y, z, shape=(16, 16))
    new = cache_files(grid_cache_dir)
    assert len(new) == 1 and new != old
    assert new[0].startswith(f"grid-v{grid.GRID_VERSION + 1}-")


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty",
                                    "other-key"])
def test_corrupt_file_is_rebuilt(grid_cache_dir, damage):
    x, y, z = table_xyz()
    fresh = grid_cache.cached_grid(x, y, z, shape=(50, 30))
    (path,) = grid_cache_dir.iterdir()
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[:len(data) // 2])
    elif damage == "garbage":
        path.write_bytes(os.urandom(len(data)))
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # a complete file of another grid under this name
        other = grid_cache.cached_grid(x, y, z, shape=(20, 30))
        other_path = [p for p in grid_cache_dir.iterdir() if p != path][0]
        os.replace(other_path, path)
        assert other.shape == (20, 30)
    rebuilt = grid_cache.cached_grid(x, y, z, shape=(50, 30))
    assert_same_grid(rebuilt, fresh)
    key = grid_cache.grid_key(x, y, z, (50, 30), None, grid.EXACT_TOLERANCE)
    assert grid_cache.load_cached(path, key, x, y, z) is not None


@pytest.mark.parametrize("how", ["under-a-file", "disabled"])
def test_unusable_cache_dir_still_builds(tmp_path, monkeypatch, how):
    if how == "under-a-file":
        blocker = tmp_path / "a-file"
        blocker.write_text("not a folder")
        monkeypatch.setenv(grid_cache.CACHE_ENV, str(blocker / "cache"))
    else:
        monkeypatch.setenv(grid_cache.CACHE_ENV, "")
    x, y, z = table_xyz()
    got = grid_cache.cached_grid(x, y, z, shape=(32, 32))
    assert_same_grid(got, grid.build_grid(x, y, z, shape=(32, 32)))
    assert cache_files(tmp_path) == (["a-file"] if how == "under-a-file"
                                     else [])


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_read_only_cache_dir_still_builds(tmp_path, monkeypatch):
    folder = tmp_path / "ro"
    (folder / "grids").mkdir(parents=True)
    (folder / "grids").chmod(0o500)
    monkeypatch.setenv(grid_cache.CACHE_ENV, str(folder))
    try:
        x, y, z = table_xyz()
        got = grid_cache.cached_grid(x, y, z, shape=(32, 32))
        assert_same_grid(got, grid.build_grid(x, y, z, shape=(32, 32)))
        assert cache_files(folder / "grids") == []
    finally:
        (folder / "grids").chmod(0o700)


WORKER = """
import hashlib, json, sys
import numpy as np
sys.path.insert(0, {tests!r})
from conftest import make_table
from dclab_hyperlut import grid_cache
t = make_table(n=60)
g = grid_cache.cached_grid(t.column("area_um"), t.column("deform"),
                           t.column("emodulus"), shape=(900, 700))
h = hashlib.sha256()
for a in (g.padded, g.exact_cells, g.coefficients):
    h.update(np.ascontiguousarray(a).tobytes())
print(json.dumps({{"digest": h.hexdigest(), "shape": list(g.shape)}}))
"""


def test_concurrent_processes_both_succeed(grid_cache_dir):
    """Two processes build and store the same grid at the same time"""
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = os.pathsep.join(
        [root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                  if p])
    code = WORKER.format(tests=os.path.dirname(__file__))
    runs = []
    for _ in range(3):
        procs = [subprocess.Popen([sys.executable, "-c", code], env=env,
                                  stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
                 for _ in range(2)]
        runs += [p.communicate(timeout=300) + (p.returncode,)
                 for p in procs]
    for out, err, rc in runs:
        assert rc == 0, err
    digests = {json.loads(out)["digest"] for out, _, _ in runs}
    assert len(digests) == 1
    files = cache_files(grid_cache_dir)
    assert len(files) == 1 and not files[0].startswith(".tmp")

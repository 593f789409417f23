"""lut_data/ and solver/ are found from a wheel and from an editable install

The source tree is copied with a synthetic table added to lut_data/,
built and installed into fresh virtual environments (which reuse this
environment's dependencies through system site packages), and each
installation is asked where its package and tables are. The virtual
environments see this environment's packages through a .pth file (not
through system site packages, which would be the base interpreter's when
the tests run in a virtual environment themselves).
"""
import json
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile

import pytest

from conftest import make_table

ROOT = pathlib.Path(__file__).resolve().parents[1]

PROBE = """
import json, dclab_hyperlut, dclab_hyperlut.solver
from dclab.features.emodulus.load import EXTERNAL_LUTS
from dclab_hyperlut.catalog import lut_data_dir, lut_data_files
print(json.dumps({"file": dclab_hyperlut.__file__,
                  "lut_data": str(lut_data_dir()),
                  "tables": sorted(lut_data_files()),
                  "registered": sorted(EXTERNAL_LUTS)}))
"""


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    src = tmp_path_factory.mktemp("src") / "dclab-hyperlut"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("dclab_hyperlut", "lut_data", "solver"):
        shutil.copytree(ROOT / name, src / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.h5"))
    make_table("TEST-PKG-01").to_hdf5(src / "lut_data" / "TEST-PKG-01.h5")
    return src


def pip(*args):
    proc = subprocess.run([sys.executable, "-m", "pip", "-q",
                           "--disable-pip-version-check", *args],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def install_and_probe(tmp_path, *pip_args) -> dict:
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    python = env_dir / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print("
                           "sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True)
    outer = dict.fromkeys(sysconfig.get_paths()[k]
                          for k in ("purelib", "platlib"))
    pathlib.Path(site.stdout.strip(), "outer-env.pth").write_text(
        "\n".join(outer) + "\n")
    pip("--python", str(python), "install", "--no-deps",
        "--no-build-isolation", *pip_args)
    return probe(python, cwd=tmp_path)


def probe(python: pathlib.Path, cwd: pathlib.Path) -> dict:
    """Where `python` run in `cwd` finds the package and its tables"""
    proc = subprocess.run(
        [str(python), "-c", PROBE], cwd=cwd, capture_output=True,
        text=True, env={"PATH": "/usr/bin:/bin", "HOME": str(cwd),
                        "XDG_CACHE_HOME": str(cwd / ".cache")})
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.slow
def test_wheel(source, tmp_path):
    pip("wheel", "--no-deps", "--no-build-isolation", "-w",
        str(tmp_path / "dist"), str(source))
    wheel, = (tmp_path / "dist").glob("dclab_hyperlut-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "dclab_hyperlut/lut_data/TEST-PKG-01.h5" in names
    assert "dclab_hyperlut/lut_data/README.md" in names
    assert "dclab_hyperlut/solver/__init__.py" in names
    info = install_and_probe(tmp_path, str(wheel))
    site = str(tmp_path / "venv" / "lib")
    assert info["file"].startswith(site)
    assert info["lut_data"].startswith(site)
    assert info["tables"] == ["TEST-PKG-01"]
    assert "TEST-PKG-01" in info["registered"]
    # from the source tree's root the source folder shadows the wheel:
    # its lut_data/ and solver/ are found beside it
    python = tmp_path / "venv" / "bin" / "python"
    info = probe(python, cwd=source)
    assert info["file"] == str(source / "dclab_hyperlut" / "__init__.py")
    assert pathlib.Path(info["lut_data"]) == source / "lut_data"
    assert info["tables"] == ["TEST-PKG-01"]


@pytest.mark.slow
def test_editable(source, tmp_path):
    info = install_and_probe(tmp_path, "-e", str(source))
    assert info["file"] == str(source / "dclab_hyperlut" / "__init__.py")
    assert pathlib.Path(info["lut_data"]) == source / "lut_data"
    assert info["tables"] == ["TEST-PKG-01"]
    assert "TEST-PKG-01" in info["registered"]
    python = tmp_path / "venv" / "bin" / "python"
    assert probe(python, cwd=source)["tables"] == ["TEST-PKG-01"]

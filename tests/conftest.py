"""Shared fixtures of the test suite"""
from __future__ import annotations

import os
import pathlib
import zipfile

import numpy as np
import pandas as pd
import pytest

#: The square channel's forms interpreted, not compiled to machine code:
#: a coarse model assembles a few times in a test, compiling costs 20-45 s
#: per model (``tests/test_solver_square.py::
#: test_compiled_forms_equal_interpreted_ones`` checks both, slow); set
#: before the solver is imported, inherited by subprocesses
os.environ.setdefault("DCLAB_HYPERLUT_REALCOMPILE", "0")

#: Real measurements (see ../shared/data/README.md); absent outside the
#: project's workplace, in which case the tests that need them skip
SHARED_DATA = pathlib.Path(__file__).resolve().parents[2] / "shared" / "data"

#: Zip name -> (.rtdc inside)
SHARED_MEASUREMENTS = {
    "fmt-hdf5_fl-no-contour_2019": "mask_with_artefact.rtdc",
    "fmt-hdf5_fl_2018": "calibration_beads.rtdc",
    "fmt-hdf5_image-mask-blood_2021": "blood_rbc_leukocytes.rtdc",
    "fmt-hdf5_mask-contour_2018": "mask_contour_reference.rtdc",
    "fmt-hdf5_reference_2025": "reference_2025-02-09.rtdc",
    "fmt-hdf5_wide-channel_2023": "wide_channel_issue_224.rtdc",
}


@pytest.fixture(autouse=True)
def grid_cache_dir(tmp_path_factory, monkeypatch):
    """Cached grids go to a folder of the test session, never to the
    user's home (one folder per session: the tests share its grids)"""
    folder = tmp_path_factory.getbasetemp() / "grid-cache"
    monkeypatch.setenv("DCLAB_HYPERLUT_CACHE_DIR", str(folder))
    return folder / "grids"


@pytest.fixture(scope="session")
def shared_rtdc(tmp_path_factory):
    """Function: zip stem -> path of the extracted .rtdc (or skip)"""
    root = tmp_path_factory.mktemp("shared")

    def get(stem: str) -> pathlib.Path:
        zpath = SHARED_DATA / f"{stem}.zip"
        if not zpath.exists():
            pytest.skip(f"real measurement {zpath} not available (the "
                        "shared data folder is absent outside the workplace)")
        out = root / SHARED_MEASUREMENTS[stem]
        if not out.exists():
            with zipfile.ZipFile(zpath) as zf:
                zf.extract(SHARED_MEASUREMENTS[stem], root)
        return out
    return get


def make_table(identifier: str = "TEST-LIN-01", geometry="square",
               n: int = 40, **kw):
    """A synthetic table whose modulus is linear in (area, deform)

    ``E = 1 + 0.01 * area_um - 20 * deform`` [kPa] on a structured set of
    points; the piecewise linear interpolant of a linear function is the
    function itself, which makes the lookup checkable analytically.
    """
    from dclab_hyperlut import Fluid, LookupTable
    a, d = np.meshgrid(np.linspace(30, 300, n), np.linspace(0.001, 0.1, n))
    a, d = a.ravel(), d.ravel()
    rec = pd.DataFrame({"area_um": a, "deform": d,
                        "emodulus": 1 + 0.01 * a - 20 * d + 2.0,
                        "volume": a**1.5})
    args = dict(identifier=identifier, records=rec, geometry=geometry,
                channel_width=20.0, flow_rate=0.04,
                fluid=Fluid("power-law", m=0.4057, n=0.6039),
                reference_viscosity=6.056, material="neo-hookean",
                provenance={"software": "tests", "resolution": "none",
                            "date": "2026-12-12"},
                source="file")
    args.update(kw)
    return LookupTable(**args)


@pytest.fixture
def linear_table():
    return make_table()

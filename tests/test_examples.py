"""The examples in docs/examples run, and give the expected numbers"""
import importlib.util
import pathlib

import numpy as np
import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples"


def run_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ex01_seed_cell():
    ex = run_example("ex01_seed_cell.py")
    # the published isoelastic E = 1 kPa passes (192 um^2, 0.0836)
    assert ex.E_20 == pytest.approx(1.0, abs=0.02)
    # Mietke scaling at constant stress scale leaves E unchanged
    assert ex.E_30 == pytest.approx(ex.E_20, rel=1e-3)
    # the power law's apparent viscosity is 6.056 mPa s, i.e. E x 1.0093
    assert ex.E_pl / ex.E_20 == pytest.approx(6.056 / 6.0, rel=1e-4)


def test_ex02_dataset():
    ex = run_example("ex02_dataset.py")
    assert 0.9 < ex.inside.mean() < 1.0
    assert ex.max_rel_diff < 3e-3
    assert np.median(ex.E_ours[ex.inside]) == pytest.approx(1.67, abs=0.05)

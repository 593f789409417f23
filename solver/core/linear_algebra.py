"""Sparse direct solves and NGSolve's bit arrays
"""
from __future__ import annotations

import logging

import numpy as np

logger = logging.getLogger(__name__)


_UNAVAILABLE: set[str] = set()


def sparse_inverse(mat, free, preferred: tuple[str, ...] = ("umfpack",)):
    """NGSolve's sparse direct inverse, the first available of `preferred`

    A solver NGSolve reports as not available (MKL Pardiso without the
    PyPI package ``mkl``) is skipped, and remembered.
    """
    for name in preferred:
        if name in _UNAVAILABLE:
            continue
        try:
            return mat.Inverse(free, inverse=name)
        except Exception as exc:
            if "not available" not in str(exc):
                raise
            logger.info("%s is not available (%s)", name, exc)
            _UNAVAILABLE.add(name)
    raise RuntimeError(f"None of the sparse solvers {preferred} works")


def bit_mask(bits) -> np.ndarray:
    """An NGSolve BitArray as a boolean array"""
    return np.array([bits[i] for i in range(len(bits))], dtype=bool)

"""The eighth domain's mirror planes z = 0 and y = z: their frames, and which points lie on them
"""
from __future__ import annotations

import math

import numpy as np

#: Tolerance of "on a plane" relative to the channel's half width
PLANE_TOL = 1e-7


#: Unit normals of the mirror planes pointing out of the domain, and the
#: in-plane unit vector across the channel
MIRROR_FRAMES = {"mirror_z": (np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])),
           "mirror_d": (np.array([0.0, -1.0, 1.0]) / math.sqrt(2),
                        np.array([0.0, 1.0, 1.0]) / math.sqrt(2))}


def on_plane(points: np.ndarray, name: str, scale: float) -> np.ndarray:
    """Mask of the points (N, 3) on the mirror plane `name`"""
    n = MIRROR_FRAMES[name][0]
    return np.abs(points @ n) < PLANE_TOL * scale

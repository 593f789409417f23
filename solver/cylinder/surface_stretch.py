"""The cylinder's in-surface stretch (:mod:`..core.surface_stretch`)

In axisymmetry (the meridian plane: x axial, y radial) the meridional
and hoop directions are principal: the meridional stretch is ``|F t|``
(``F = I + grad d`` in the meridian plane, t the sphere's meridional
unit tangent), the hoop stretch ``(R + d_r) / R`` (R the material
point's distance from the axis).
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..core.surface_stretch import DEPTH, POLAR, sphere_points


def surface_metric(model, polar=POLAR, azimuth=None, depth: float = DEPTH
                   ) -> tuple[npt.NDArray, npt.NDArray, npt.NDArray]:
    """The right Cauchy-Green tensor restricted to the sphere's tangent
    plane, (meridional, hoop), diagonal; at material points of the
    meridian plane (`azimuth` is ignored: 0)

    Returns
    -------
    theta, phi, C
        The points' angles [rad] and C, (N, 2, 2)
    """
    import ngsolve as ng
    th, az, normal, pts = sphere_points(model.scene.radius, polar, [0.0],
                                        depth)
    mp = model.mesh(pts[:, 0], pts[:, 1])
    d = model.gf.components[2]
    tangent = np.column_stack([-np.sin(th), np.cos(th)])
    F = np.asarray((ng.Id(2) + ng.Grad(d))(mp)).reshape(-1, 2, 2)
    merid = np.linalg.norm(np.einsum("kij,kj->ki", F, tangent), axis=1)
    R = pts[:, 1]
    hoop = (R + np.asarray(d(mp)).reshape(-1, 2)[:, 1]) / R
    C = np.zeros((th.size, 2, 2))
    C[:, 0, 0], C[:, 1, 1] = merid**2, hoop**2
    return th, az, C

"""The square channel's in-surface stretch (:mod:`..core.surface_stretch`)"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..core.surface_stretch import AZIMUTH, DEPTH, POLAR, sphere_points


def material_points(model, polar=POLAR, azimuth=AZIMUTH,
                    depth: float = DEPTH):
    """Material points of the first mesh's cell (see
    :func:`..core.surface_stretch.sphere_points`), with the points
    mapped into the mesh (for evaluating fields) as the last item"""
    th, az, normal, pts = sphere_points(model.scene.radius, polar,
                                        azimuth, depth)
    return th, az, normal, model.mesh(pts[:, 0], pts[:, 1], pts[:, 2])


def surface_metric(model, polar=POLAR, azimuth=AZIMUTH,
                   depth: float = DEPTH
                   ) -> tuple[npt.NDArray, npt.NDArray, npt.NDArray]:
    """The right Cauchy-Green tensor of ``F = I + grad d`` restricted to
    the sphere's tangent plane, in the basis (meridional, hoop)

    Returns
    -------
    theta, phi, C
        The points' angles [rad] and C, (N, 2, 2)
    """
    import ngsolve as ng
    th, az, normal, mp = material_points(model, polar, azimuth, depth)
    merid = np.column_stack([-np.sin(th), np.cos(th) * np.cos(az),
                             np.cos(th) * np.sin(az)])
    hoop = np.cross(normal, merid)
    d = model.gf.components[2]
    F = np.asarray((ng.Id(3) + ng.Grad(d))(mp)).reshape(-1, 3, 3)
    FB = np.einsum("kij,kjl->kil", F, np.stack([merid, hoop], axis=2))
    return th, az, np.einsum("kil,kim->klm", FB, FB)

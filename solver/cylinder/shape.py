"""The deformed cell's shape in the cylinder, as RT-DC sees it"""
from __future__ import annotations

import numpy as np

from ..core.observables import (CONTOUR_POINTS, ShapeObservables,
                                shape_observables)
from .remesh_whole import deformed_contour


def measure(model) -> ShapeObservables:
    """RT-DC's observables of the current state of an
    :class:`.model.AxisymmetricFSI`: the projected contour is the
    meridian's contour; area, perimeter and volume are integrated on the
    deformed mesh"""
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    half = deformed_contour(model, np.linspace(0, 1, CONTOUR_POINTS))
    mesh.SetDeformation(d)
    try:
        cell = mesh.Materials("cell")
        area = 2 * ng.Integrate(ng.CF(1), mesh, definedon=cell, order=8)
        perim = 2 * ng.Integrate(ng.CF(1), mesh, ng.BND, order=8,
                                 definedon=mesh.Boundaries("interface"))
        volume = 2 * np.pi * ng.Integrate(ng.y, mesh, definedon=cell,
                                          order=8)
    finally:
        mesh.UnsetDeformation()
    return shape_observables(half, model.scene.radius, area_exact=area,
                             perimeter_exact=perim, volume=volume)

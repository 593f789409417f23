"""The interface through which the continuation talks to a geometry

Each channel geometry (the subpackages ``cylinder`` and ``square``)
provides a :class:`Geometry` in its module ``geometry``: how to build the
steady model of a scene, which remeshings to try when its fluid mesh
degrades, how to measure the cell's shape, its surface stresses and its
in-surface stretch, and which of its model choices a run records.
"""
from __future__ import annotations

import importlib
from typing import Callable, Protocol

from .observables import ShapeObservables, StressPeaks
from .scene import Scene


class Geometry(Protocol):
    """What :mod:`.continuation` needs of a channel geometry"""

    def model(self, scene: Scene):
        """The steady model of `scene` on its preset's first mesh (a
        :class:`.steady_fsi.SteadyFSI`)"""

    def options(self, scene: Scene) -> dict:
        """The geometry's model and mesh choices for `scene`, recorded
        in each run's ``solver_options``"""

    def remeshings(self, model) -> list[Callable]:
        """The remeshings to try, in order, on the current state of
        `model`; each returns a new model (the flow not yet re-solved
        with the cell)"""

    def measure(self, model) -> ShapeObservables:
        """RT-DC's observables of the current shape"""

    def rotational_volume(self, model, shape: ShapeObservables) -> float:
        """The volume RT-DC computes by revolving the projected contour
        [µm³], after :meth:`measure`"""

    def surface_stresses(self, model) -> StressPeaks | None:
        """Peak pressure and shear of the fluid on the cell's surface, or
        None where the geometry cannot measure them on this mesh"""

    def surface_metric(self, model, polar, azimuth, depth: float):
        """The right Cauchy-Green tensor restricted to the stress-free
        sphere's tangent plane at material points (first mesh; see
        :mod:`.surface_stretch`): their angles [rad] and C (N, 2, 2) in
        the basis (meridional, hoop)"""


def geometry_for(scene: Scene) -> Geometry:
    """The :class:`Geometry` of `scene` ("cylinder" or "square")"""
    module = importlib.import_module(f"..{scene.geometry}.geometry",
                                     __package__)
    return module.GEOMETRY


def model_for(scene: Scene):
    """The steady model of `scene`'s geometry on its preset's mesh"""
    return geometry_for(scene).model(scene)


def measure(model) -> ShapeObservables:
    """Shape observables of the current state of a model"""
    return geometry_for(model.scene).measure(model)

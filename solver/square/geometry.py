"""The square channel's side of the continuation (:class:`.core.geometry.Geometry`)"""
from __future__ import annotations

from typing import Callable

from . import model as square_model
from ..core.observables import ShapeObservables, StressPeaks
from ..core.scene import Scene
from .mesh import MeshSpec3D
from .model import SquareFSI
from .remesh import remesh_fluid as fluid_remeshing
from .shape import measure
from .surface_stress import surface_stresses
from .surface_stretch import surface_metric


class Square:
    """The cell in the square channel, on the eighth domain"""

    def model(self, scene: Scene) -> SquareFSI:
        return SquareFSI(scene)

    def options(self, scene: Scene) -> dict:
        spec = MeshSpec3D.from_preset(scene.channel_width / 2, scene.radius,
                                      scene.resolution)
        return {"wall_slip": square_model.WALL_SLIP,
                "centre_midpoints": fluid_remeshing.CENTRE_MIDPOINTS,
                "rim_element": (None if spec.h_rim is None
                                else spec.h_rim / scene.radius)}

    def remeshings(self, model) -> list[Callable]:
        # the fluid alone, eighth domain only (the quarter raises)
        return [fluid_remeshing.remesh_fluid]

    def measure(self, model) -> ShapeObservables:
        # the whole shape (with the diagonal contour and the rotational
        # volume) is kept for rotational_volume
        model.last_shape = measure(model)
        return model.last_shape.shape

    def rotational_volume(self, model, shape: ShapeObservables) -> float:
        return model.last_shape.volume_rotational

    def surface_stresses(self, model) -> StressPeaks | None:
        # after a remeshing the sphere's points are no longer the
        # interface of the mesh: the stresses are not measured
        if model.reference_map is not None:
            return None
        return surface_stresses(model)

    def surface_metric(self, model, polar, azimuth, depth: float):
        return surface_metric(model, polar, azimuth, depth)


GEOMETRY = Square()

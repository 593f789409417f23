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
from .surface_stress import face_stresses, surface_stresses
from .surface_stretch import surface_metric

#: Quadrature order of the interface's faces where the stresses are
#: sampled after a remeshing (twelve points a face); medium seed cell at
#: 3 kPa: the first mesh's faces give the peaks of its sphere grid to
#: -0.4 % (pressure) and 0.0 % (shear), a remeshed mesh those of the
#: first to +0.0 % and -1.5 % (docs/validation-square.md)
REMESHED_STRESS_ORDER = 5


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

    def surface_stresses(self, model) -> StressPeaks:
        # the stress-free sphere's grid on the first mesh; after a
        # remeshing the sphere is no longer the mesh's interface: the
        # interface faces' quadrature points
        if model.reference_map is None:
            return surface_stresses(model)
        return face_stresses(model, order=REMESHED_STRESS_ORDER)

    def surface_metric(self, model, polar, azimuth, depth: float):
        return surface_metric(model, polar, azimuth, depth)


GEOMETRY = Square()

"""The cylinder's side of the continuation (:class:`.core.geometry.Geometry`)"""
from __future__ import annotations

import logging
from typing import Callable

import numpy as np

from . import remesh_fluid as fluid_remeshing
from . import remesh_whole as whole_remeshing
from ..core.observables import ShapeObservables, StressPeaks
from ..core.scene import Scene
from .model import AxisymmetricFSI
from .remesh_fluid import edge_turns
from .shape import measure
from .surface_stress import surface_stresses
from .surface_stretch import surface_metric

logger = logging.getLogger(__name__)

#: A remeshing keeps the cell's elements (:mod:`.remesh_fluid`, exact)
#: unless the interface turns by more than this multiple of the mesh's
#: largest turn per edge (``MeshSpec.max_turn``) along one of its edges;
#: then the cell is remeshed too, with shorter edges there
#: (:mod:`.remesh_whole`)
FULL_REMESH_TURN = 1.5


class Cylinder:
    """The axisymmetric cell in a tube"""

    def model(self, scene: Scene) -> AxisymmetricFSI:
        return AxisymmetricFSI(scene)

    def options(self, scene: Scene) -> dict:
        return {}

    def remeshings(self, model) -> list[Callable]:
        turn = float(np.max(edge_turns(model))) / model.spec.max_turn
        logger.debug("largest turn per edge %.2f of the limit", turn)
        ways = [fluid_remeshing.remesh_fluid, whole_remeshing.remesh]
        return ways if turn <= FULL_REMESH_TURN else ways[::-1]

    def measure(self, model) -> ShapeObservables:
        return measure(model)

    def rotational_volume(self, model, shape: ShapeObservables) -> float:
        # the cell is a body of revolution
        return shape.volume

    def surface_stresses(self, model) -> StressPeaks:
        return surface_stresses(model)

    def surface_metric(self, model, polar, azimuth, depth: float):
        return surface_metric(model, polar, azimuth, depth)


GEOMETRY = Cylinder()

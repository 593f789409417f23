"""The developed inflow of the scene's fluid (:mod:`.duct_flow`) at the inlet

Sampled on a grid (NGSolve's VoxelCoefficient) and scaled to the exact
flow rate. Internal units as in the solver: µm, ms, Pa.
"""
from __future__ import annotations

import numpy as np

from .duct_flow import DevelopedFlow

#: Grid points per half width of the sampled inflow profile
INFLOW_SAMPLES = 256


def inflow_coefficient(flow: DevelopedFlow):
    """The developed velocity ``w(y, z) e_x`` as a CoefficientFunction

    Bilinear on a grid of :data:`INFLOW_SAMPLES` points per half width
    over the quarter ``0 <= y, z <= W/2`` (mirrored by ``|y|, |z|``).
    """
    import ngsolve as ng
    a = flow.width / 2
    s = np.linspace(0, a, INFLOW_SAMPLES + 1)
    yy, zz = np.meshgrid(s, s, indexing="xy")  # rows: z, columns: y
    values = flow.velocity(yy, zz)
    w = ng.VoxelCoefficient((0, 0), (a, a), values, linear=True,
                            trafocf=ng.CF((ng.IfPos(ng.y, ng.y, -ng.y),
                                           ng.IfPos(ng.z, ng.z, -ng.z))))
    return ng.CF((w, 0, 0))


def set_inflow(gfu, flow: DevelopedFlow, multiplicity: int) -> float:
    """Set the developed inflow on "inlet", scaled to the flow rate

    Returns
    -------
    scale
        The factor that corrected the sampled profile's flow rate
    """
    import ngsolve as ng
    mesh = gfu.space.mesh
    inlet = mesh.Boundaries("inlet")
    gfu.Set(inflow_coefficient(flow), definedon=inlet)
    q = multiplicity * ng.Integrate(gfu[0], mesh, definedon=inlet)
    scale = flow.flow_rate / q
    gfu.vec.data *= scale
    return scale

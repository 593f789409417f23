"""Steady fluid-structure solver that regenerates the look-up tables

Installed as ``dclab_hyperlut.solver``; needs the extra ``solver``
(NGSolve). ``simulate(Scene(...))`` runs one scene.
"""
from .core.scene import Fluid, Scene  # noqa: F401
from .core.surface_bending import SurfaceBending  # noqa: F401


def simulate(*args, **kwargs):
    """See :func:`dclab_hyperlut.solver.core.continuation.simulate`"""
    from .core.continuation import simulate as _simulate
    return _simulate(*args, **kwargs)


def continuation(*args, **kwargs):
    """See :func:`dclab_hyperlut.solver.core.continuation.continuation`"""
    from .core.continuation import continuation as _continuation
    return _continuation(*args, **kwargs)

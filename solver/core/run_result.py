"""The record of one steady state (or of a failure to find it)"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

#: Units of the RunResult fields that have one (the scene's own are in
#: :class:`.scene.Scene`: µm, µL/s, kPa, mPa s)
RESULT_UNITS = {"seconds": "s", "emodulus_reached": "kPa",
                "cell_speed": "m/s", "area_um": "um^2", "volume": "um^3",
                "volume_rotational": "um^3", "peak_surface_pressure": "Pa",
                "peak_surface_shear": "Pa"}


@dataclass
class RunResult:
    """Outcome of :func:`simulate`; observables are None unless converged
    """
    scene: dict
    converged: bool
    reason: str = ""
    residual: float = float("nan")
    iterations: int = 0
    ndof: int = 0
    seconds: float = 0.0
    emodulus_reached: float = float("nan")
    continuation_steps: int = 0
    remeshings: int = 0
    remesh_failures: int = 0
    min_mesh_jacobian: float = float("nan")
    cell_speed: float | None = None  # [m/s], lab frame
    area_um: float | None = None
    deform: float | None = None
    volume: float | None = None
    #: volume from revolving the projected contour, as RT-DC computes it
    #: (equal to the volume in the cylinder) [µm³]
    volume_rotational: float | None = None
    inert_ratio: float | None = None
    strain_along: float | None = None
    strain_across: float | None = None
    #: peak fluid surface pressure minus its surface mean, and peak
    #: magnitude of the fluid shear stress on the surface [Pa]
    peak_surface_pressure: float | None = None
    peak_surface_shear: float | None = None
    #: smallest principal stretch of the cell's surface from the
    #: stress-free sphere (below 0.646 a neo-Hookean surface creases,
    #: :mod:`.surface_stretch`)
    min_surface_stretch: float | None = None
    contour: list | None = field(default=None, repr=False)
    versions: dict = field(default_factory=dict)
    #: the continuation's settings: ``min_step``, ``chord_contraction``
    solver_options: dict = field(default_factory=dict)

    def as_dict(self, contour: bool = False, units: bool = False) -> dict:
        """The fields as a dict (without the contour unless `contour`;
        with `units`, also ``"units"``: :data:`RESULT_UNITS`)"""
        out = asdict(self)
        if units:
            out["units"] = dict(RESULT_UNITS)
        if not contour:
            out.pop("contour")
        return out


def solver_versions() -> dict:
    """Versions of this package and of NGSolve, as each run records them"""
    import ngsolve

    from ..._version import __version__
    return {"dclab-hyperlut": __version__, "ngsolve": ngsolve.__version__}

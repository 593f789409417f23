"""The scene of one simulation: channel, flow, fluid, cell

Units at the interface are the RT-DC ones: µm, µL/s, kPa, Pa s^n, mPa s.
The solver works internally in µm, ms and Pa (velocities in µm/ms =
mm/s, viscosities in Pa ms = mPa s... see :func:`internal_units`).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
import math
from typing import Literal

from ...table import Fluid as TableFluid
from ...table import Geometry
from .solid_law import SOLID_LAWS, SolidLaw
from .surface_bending import SurfaceBending

#: Equivalent-cylinder factor: radius = 1.094 W/2 (same hydraulic
#: resistance as the square duct; Mietke 2015, dclab)
CYLINDER_FACTOR = 1.094

Resolution = Literal["coarse", "medium", "fine"]


@dataclass(frozen=True)
class Fluid(TableFluid):
    """Fluid of the scene: a table's fluid plus the power law's
    regularisation; the default is the seed paper's 0.6 % MC-PBS

    Parameters
    ----------
    model
        "newtonian" or "power-law"
    viscosity
        Newtonian viscosity [mPa s]
    m
        Power-law consistency [Pa s^n]
    n
        Power-law flow behaviour index [-]
    shear_rate_min
        Low-shear regularisation of the power law [1/s]:
        ``eta = m (gamma^2 + gamma_min^2)^((n-1)/2)``, so that the
        viscosity stays finite (``m gamma_min^(n-1)``) where the shear
        rate vanishes (on the axis, at stagnation points)
    """
    model: Literal["newtonian", "power-law"] = "power-law"
    m: float | None = 0.4057
    n: float | None = 0.6039
    shear_rate_min: float = 10.0

    def __post_init__(self):
        if self.model == "newtonian":
            if not (self.viscosity and self.viscosity > 0):
                raise ValueError("A Newtonian fluid needs a positive "
                                 "`viscosity` [mPa s]!")
        elif self.model == "power-law":
            if not (self.m and self.m > 0 and self.n and self.n > 0):
                raise ValueError("A power-law fluid needs positive `m` "
                                 "[Pa s^n] and `n`!")
        else:
            raise ValueError(f"Unknown fluid model {self.model!r}!")


@dataclass(frozen=True)
class Scene:
    """One simulated cell in a channel

    Parameters
    ----------
    geometry
        "cylinder" (axisymmetric, radius 1.094 W/2) or "square"
    channel_width
        Channel width W [µm]
    flow_rate
        Total flow rate Q [µL/s]
    fluid
        The suspending fluid (default: 0.6 % MC-PBS of Wittwer 2022,
        m = 0.4057 Pa s^n, n = 0.6039)
    material
        The cell's elastic law (:mod:`.solid_law`): "neo-hookean",
        "linear-elastic" (Hooke's law in the Euler-Almansi strain, as
        LE-2D-FEM-19) or "saint-venant-kirchhoff"
    emodulus
        Young's modulus E [kPa]
    radius
        Radius of the undeformed (spherical) cell [µm]
    bulk_modulus
        Bulk modulus [kPa], None for an incompressible cell
    inertia
        Include the fluid's inertia (steady Navier-Stokes in the cell
        frame); off by default (Reynolds number about 0.3)
    density
        Fluid density [kg/m^3] (used with `inertia`)
    resolution
        Mesh preset, see :data:`dclab_hyperlut.solver.cylinder.mesh.PRESETS`
    bending
        A bending stiffness of the cell's surface, the declared curvature
        regulariser of :mod:`.surface_bending` (square channel, first
        mesh); None (default): none. Not in the scene's dict when None,
        so that the keys of the unregularised model's runs stay those
        they were stored with
    """
    geometry: Geometry = "cylinder"
    channel_width: float = 20.0
    flow_rate: float = 0.04
    fluid: Fluid = field(default_factory=Fluid)
    material: SolidLaw = "neo-hookean"
    emodulus: float = 1.0
    radius: float = 7.82
    bulk_modulus: float | None = None
    inertia: bool = False
    density: float = 1000.0
    resolution: Resolution = "medium"
    bending: SurfaceBending | None = None

    def __post_init__(self):
        for key in ("channel_width", "flow_rate", "emodulus", "radius",
                    "density"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ValueError(f"`{key}` must be positive, got {value!r}!")
        if self.geometry not in ("cylinder", "square"):
            raise ValueError(f"Unknown geometry {self.geometry!r}!")
        if self.material not in SOLID_LAWS:
            raise ValueError(f"Unknown material {self.material!r}!")
        if self.resolution not in ("coarse", "medium", "fine"):
            raise ValueError(f"Unknown resolution {self.resolution!r}!")
        if self.bending is not None and not isinstance(self.bending,
                                                       SurfaceBending):
            raise ValueError(f"`bending` must be a SurfaceBending or None, "
                             f"got {self.bending!r}!")
        if self.radius >= self.channel_radius:
            raise ValueError(f"The cell (radius {self.radius} um) does not "
                             f"fit the channel (radius "
                             f"{self.channel_radius:.3g} um)!")

    @property
    def channel_radius(self) -> float:
        """Radius of the (equivalent) cylinder, or W/2 [µm]"""
        factor = CYLINDER_FACTOR if self.geometry == "cylinder" else 1.0
        return factor * self.channel_width / 2

    @property
    def cross_section(self) -> float:
        """Area of the channel's cross-section [µm²]: the equivalent
        cylinder's disc, or the square W²"""
        if self.geometry == "cylinder":
            return math.pi * self.channel_radius**2
        return self.channel_width**2

    def with_(self, **changes) -> "Scene":
        """A copy with some fields changed"""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """The scene as a dict of plain values (without ``bending`` when
        it is None)"""
        out = asdict(self)
        if out["bending"] is None:
            del out["bending"]
        return out

"""The quantities a table's records carry: their units and scaling laws

Every record of a table is one steady state of a cell in the table's
scene (channel width W, flow rate Q, medium of apparent viscosity eta).
Mietke's dimensional analysis (:mod:`.scale`) maps that state onto the
same state in another scene, at the same deformation and at an area
scaled with W^2; each quantity of the state follows from its dimension:

- ``stress``: a stress or modulus [Pa, kPa] scales with the
  characteristic stress ``eta Q / W^3`` (as the Young's modulus);
- ``invariant``: a ratio or strain [-] does not change;
- ``length``, ``area``, ``volume``: with W, W^2, W^3;
- ``speed``: with the mean flow speed ``Q / W^2`` (the flow's
  velocity field is the same up to that factor for the same power-law
  index, Newtonian included).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: How a quantity scales from one scene to another (see the module)
ScalingLaw = Literal["stress", "invariant", "length", "area", "volume",
                     "speed"]

#: Exponent of the channel width of the laws that scale with it alone
LENGTH_EXPONENTS = {"length": 1, "area": 2, "volume": 3}


@dataclass(frozen=True)
class Quantity:
    """A record quantity of the tables

    Parameters
    ----------
    name
        Column name in the tables' records
    unit
        Unit of the column (as in the HDF5 files' ``unit`` attribute)
    law
        Its scaling law to other scenes (see the module)
    description
        What it is, one line
    """
    name: str
    unit: str
    law: ScalingLaw
    description: str


#: The record quantities of this package's tables
QUANTITIES = {q.name: q for q in (
    Quantity("area_um", "um^2", "area", "projected area of the cell"),
    Quantity("deform", "", "invariant",
             "deformation of the projected contour, 1 - circularity"),
    Quantity("emodulus", "kPa", "stress", "apparent Young's modulus"),
    Quantity("volume", "um^3", "volume",
             "true volume of the cell (of the stress-free sphere, "
             "incompressible)"),
    Quantity("inert_ratio", "", "invariant",
             "inertia ratio sqrt(mu20 / mu02) of the projected "
             "contour's second moments, x along the flow (as dclab's "
             "inert_ratio_raw)"),
    Quantity("cell_speed", "m/s", "speed",
             "the cell's steady speed along the channel"),
    Quantity("radius", "um", "length", "radius of the stress-free sphere"),
    Quantity("volume_rotational", "um^3", "volume",
             "volume of revolution of the projected contour about the "
             "flow axis, as RT-DC (dclab's volume feature) computes it"),
    Quantity("strain_along", "", "invariant",
             "the cell's length along the flow over its stress-free "
             "diameter, minus 1"),
    Quantity("strain_across", "", "invariant",
             "the projected contour's half-width across the flow over "
             "the stress-free radius, minus 1"),
    Quantity("peak_pressure", "Pa", "stress",
             "the fluid's largest pressure on the cell's surface minus "
             "its surface mean"),
    Quantity("peak_shear", "Pa", "stress",
             "the largest magnitude of the fluid's shear stress on the "
             "cell's surface"),
)}

#: Units of the record columns
UNITS = {name: q.unit for name, q in QUANTITIES.items()}


def get_quantity_info(name: str) -> Quantity:
    """The :class:`Quantity` `name`

    Raises
    ------
    KeyError
        For a name that is not a record quantity, with the known ones
    """
    try:
        return QUANTITIES[name]
    except KeyError:
        raise KeyError(f"'{name}' is not a record quantity; known: "
                       f"{', '.join(QUANTITIES)}") from None

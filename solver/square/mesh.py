"""Meshes of the square channel with a spherical cell (NGSolve, netgen OCC)

x is the flow direction, (y, z) the cross-section, the channel's axis and
the cell's centre at the origin. The cell is centred, so the problem has
the symmetries of the square cross-section (and none fore and aft: the
steady shape is bullet-like). Two symmetric parts are meshed:

- ``"eighth"``: ``0 <= z <= y <= W/2``, mirror planes z = 0 ("mirror_z")
  and y = z ("mirror_d", normal (0, -1, 1)/sqrt 2), the wall y = W/2;
- ``"quarter"``: ``0 <= y, z <= W/2``, mirror planes y = 0 ("mirror_y")
  and z = 0 ("mirror_z"), the walls y = W/2 and z = W/2.

Boundaries besides the mirrors: "inlet" (x = -L), "outlet" (x = L),
"wall", "interface" (the cell's surface); materials "fluid" and "cell".
The edges where the cell's surface meets a mirror are named
"interface_" plus the mirror's name (:data:`INTERFACE_MIRRORS`).
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Literal

import numpy as np

Domain = Literal["eighth", "quarter"]

#: Copies of each symmetric part that make the whole channel
MULTIPLICITY = {"eighth": 8, "quarter": 4}

#: Unit normals of the mirror planes
MIRROR_NORMALS = {"mirror_y": (0.0, 1.0, 0.0), "mirror_z": (0.0, 0.0, 1.0),
                  "mirror_d": (0.0, -1 / math.sqrt(2), 1 / math.sqrt(2))}

#: Names of the edges where the cell's surface meets each mirror plane
INTERFACE_MIRRORS = {name: "interface_" + name for name in MIRROR_NORMALS}

#: Mesh presets of the square channel: element size on and in the cell
#: (fraction of the cell radius), on the cell's rear rim band
#: (:data:`RIM_BAND`, fraction of the radius; None: the cell's size),
#: far away (fraction of W/2), channel half length (multiple of W/2),
#: elements across the gap between the undeformed cell and the wall (on
#: the wall next to the cell), geometry order. Coarser than the
#: cylinder's: a 3D point costs what hundreds of 2D points cost. The
#: coarse preset (for tests) leaves the gap to one element; two there
#: move the seed cell's E against HE-3D-FEM-22 from +4.4 % to +0.7 % at
#: 5 kPa (7381 -> 20320 unknowns, docs/solver-cost.md). No preset has a
#: rim band: at r/9 it keeps the seed cell's rim smooth on the first
#: mesh to 1.4 kPa, but the remeshed continuation stalls at 1.25 kPa
#: instead of 1.15 (docs/validation-square.md)
PRESETS_3D = {
    "coarse": dict(cell=1 / 3, rim=None, far=0.5, length=6.0, gap=1,
                   order=2),
    "medium": dict(cell=1 / 5, rim=None, far=0.35, length=8.0, gap=3,
                   order=2),
    "fine": dict(cell=1 / 8, rim=None, far=0.25, length=10.0, gap=4,
                 order=2),
}

#: Polar angles [deg] from the flow direction of the cell surface's rear
#: rim band that :attr:`MeshSpec3D.h_rim` refines: the rim's smallest
#: in-surface stretch lies at 104-122 degrees (docs/validation-square.md)
RIM_BAND = (95.0, 135.0)

#: Half length of the wall band next to the cell that is meshed at the
#: gap's element size, as a multiple of the cell radius (without
#: :attr:`MeshSpec3D.wall_grading`)
WALL_BAND = 1.5


@dataclass(frozen=True)
class MeshSpec3D:
    """Sizes of a square-channel mesh [µm]"""
    half_width: float
    cell_radius: float
    h_cell: float
    h_far: float
    half_length: float
    order: int = 2
    #: element size on the wall next to the cell (the gap between the
    #: undeformed cell and the wall over the preset's elements across it)
    h_wall: float | None = None
    #: grade the wall's element size with the local gap: on the wall band
    #: (:data:`WALL_BAND`) ``h_wall`` times the local distance between
    #: the wall and the undeformed cell over the narrowest, at most
    #: ``h_cell`` (:func:`wall_sizes`); False: ``h_wall`` on the whole
    #: band
    wall_grading: bool = True
    #: element size on the cell's surface in the rear rim band
    #: (:data:`RIM_BAND`, :func:`rim_sizes`); None: ``h_cell`` there too
    h_rim: float | None = None

    @classmethod
    def from_preset(cls, half_width: float, cell_radius: float,
                    resolution: str = "medium") -> "MeshSpec3D":
        p = PRESETS_3D[resolution]
        gap = half_width - cell_radius
        h_gap = max(gap / p["gap"], 0.05 * cell_radius)
        h_cell = min(p["cell"] * cell_radius, max(gap, 0.1 * cell_radius))
        return cls(half_width=half_width, cell_radius=cell_radius,
                   h_cell=h_cell, h_far=p["far"] * half_width,
                   half_length=p["length"] * half_width, order=p["order"],
                   h_wall=min(h_gap, h_cell),
                   h_rim=(None if p["rim"] is None
                          else min(p["rim"] * cell_radius, h_cell)))


def wall_sizes(spec: MeshSpec3D, domain: Domain = "eighth") -> np.ndarray:
    """Points on the wall and the element size there, graded with the gap

    The size at a wall point is ``h_wall`` times the point's distance
    from the undeformed cell over the narrowest gap ``W/2 - r``, at most
    ``h_cell``: as many elements across the gap everywhere as at its
    narrowest, where the gap is narrower than ``h_cell`` times that
    count. Points on a grid of spacing ``h_wall`` where the size is
    below ``h_cell``.

    Returns
    -------
    points
        Rows (x, y, z, h) [µm]; empty without ``h_wall``
    """
    if spec.h_wall is None or spec.h_wall >= spec.h_cell:
        return np.empty((0, 4))
    a, r = spec.half_width, spec.cell_radius
    gap = a - r
    # the wall farther from the cell than this has the cell's size
    reach = gap * spec.h_cell / spec.h_wall + r
    extent = math.sqrt(max(reach**2 - a**2, 0.0))
    steps = np.arange(math.ceil(extent / spec.h_wall) + 1)
    x = spec.h_wall * np.concatenate([-steps[:0:-1], steps])
    z = spec.h_wall * steps
    z = z[z <= a]
    xx, zz = np.meshgrid(x, z, indexing="ij")
    xx, zz = xx.ravel(), zz.ravel()
    h = spec.h_wall * (np.sqrt(xx**2 + a**2 + zz**2) - r) / gap
    keep = h < spec.h_cell
    rows = [np.column_stack([xx[keep], np.full(keep.sum(), a), zz[keep],
                             h[keep]])]
    if domain == "quarter":  # the wall z = W/2 too
        rows.append(rows[0][:, [0, 2, 1, 3]])
    return np.concatenate(rows)


def _name_mirror_edges(face) -> None:
    """Name the edges of the cell's surface `face` that lie in a mirror
    plane (:data:`INTERFACE_MIRRORS`)"""
    for edge in face.edges:
        c = edge.center
        for name, normal in MIRROR_NORMALS.items():
            if abs(c.x * normal[0] + c.y * normal[1] + c.z * normal[2]) \
                    < 1e-9 * (1 + abs(c.x) + abs(c.y) + abs(c.z)):
                edge.name = INTERFACE_MIRRORS[name]


def rim_sizes(spec: MeshSpec3D, domain: Domain = "eighth") -> np.ndarray:
    """Points on the cell's surface in the rear rim band and the element
    size there

    A grid of spacing ``h_rim / 2`` in arc length over :data:`RIM_BAND`
    and the part's azimuths (0-45 degrees for the eighth, 0-90 for the
    quarter), on the sphere.

    Returns
    -------
    points
        Rows (x, y, z, h) [µm]; empty without ``h_rim``
    """
    if spec.h_rim is None or spec.h_rim >= spec.h_cell:
        return np.empty((0, 4))
    r, h = spec.cell_radius, spec.h_rim
    lo, hi = np.radians(RIM_BAND)
    polar = np.linspace(lo, hi, math.ceil((hi - lo) * r / (0.5 * h)) + 1)
    span = math.pi / 4 if domain == "eighth" else math.pi / 2
    rows = []
    for th in polar:
        ring = r * math.sin(th)
        az = np.linspace(0.0, span, math.ceil(span * ring / (0.5 * h)) + 1)
        rows.append(np.column_stack([
            np.full(az.size, r * math.cos(th)), ring * np.cos(az),
            ring * np.sin(az), np.full(az.size, h)]))
    return np.concatenate(rows)


def square_mesh(spec: MeshSpec3D, domain: Domain = "eighth",
                cell: bool = True):
    """NGSolve mesh of one symmetric part of the channel with the cell

    Parameters
    ----------
    spec
        Mesh sizes
    domain
        "eighth" or "quarter" (see the module docstring)
    cell
        Mesh the cell too (material "cell"); without it the sphere is a
        hole whose surface is the boundary "interface"

    Returns
    -------
    mesh
        Curved to ``spec.order``
    """
    from netgen import meshing, occ
    import ngsolve as ng
    a, r, L = spec.half_width, spec.cell_radius, spec.half_length
    if domain not in MULTIPLICITY:
        raise ValueError(f"Unknown domain {domain!r} (eighth or quarter)!")
    # three boxes along the channel: the middle one's walls, next to the
    # cell, are meshed at the gap's element size
    band = min(WALL_BAND * r, 0.5 * L)
    xs = [-L, -band, band, L]
    boxes = []
    for x0, x1 in zip(xs[:-1], xs[1:]):
        b = occ.Box(occ.Pnt(x0, 0, 0), occ.Pnt(x1, a, a))
        b.faces.Max(occ.Y).name = "wall"
        b.faces.Min(occ.Z).name = "mirror_z"
        if domain == "quarter":
            b.faces.Max(occ.Z).name = "wall"
            b.faces.Min(occ.Y).name = "mirror_y"
        if x0 == -band and spec.h_wall is not None:
            for face in b.faces:
                if face.name == "wall":
                    face.maxh = (max(spec.h_wall, spec.h_cell)
                                 if spec.wall_grading else spec.h_wall)
        boxes.append(b)
    boxes[0].faces.Min(occ.X).name = "inlet"
    boxes[-1].faces.Max(occ.X).name = "outlet"
    box = occ.Glue(boxes)
    if domain == "quarter":
        part = box
    else:
        half = occ.HalfSpace(occ.Pnt(0, 0, 0), occ.Vec(0, -1, 1))
        half.faces.name = "mirror_d"
        part = box * half
    sphere = occ.Sphere(occ.Pnt(0, 0, 0), r)
    sphere.faces.name = "interface"
    fluid = part - sphere
    fluid.mat("fluid")
    if cell:
        solid = part * sphere
        solid.mat("cell")
        solid.solids.maxh = spec.h_cell
        shape = occ.Glue([fluid, solid])
    else:
        shape = fluid
    for face in shape.faces:
        if face.name == "interface":
            face.maxh = spec.h_cell
            _name_mirror_edges(face)
    geo = occ.OCCGeometry(shape)
    mp = meshing.MeshingParameters(maxh=spec.h_far, grading=0.3)
    if spec.wall_grading:
        for x, y, z, h in wall_sizes(spec, domain):
            mp.RestrictH(x, y, z, h)
    if cell:
        for x, y, z, h in rim_sizes(spec, domain):
            mp.RestrictH(x, y, z, h)
    mesh = ng.Mesh(geo.GenerateMesh(mp))
    mesh.Curve(spec.order)
    return mesh

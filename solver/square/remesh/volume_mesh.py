"""The fluid's fresh volume mesh and the merged mesh of cell and fluid
"""
from __future__ import annotations

import numpy as np

from ..mesh import INTERFACE_MIRRORS
from ..planes import MIRROR_FRAMES
from .cell_topology import CellTopology3D
from .fluid_surface import FluidSurface
from .mirror_mesh import GRADING, oriented

#: Vertex order of netgen's surface elements from a triangle whose
#: right-hand normal points out of the fluid
_NETGEN_ORDER = [0, 1, 2]


#: Face descriptors of the fluid's surface (name, index)
_FLUID_BCS = ("inlet", "outlet", "wall", "interface", "mirror_z", "mirror_d")


def fluid_volume_mesh(surface: FluidSurface, maxh: float):
    """Netgen's tetrahedra of the fluid inside the closed `surface`

    Returns
    -------
    points, tets
        All points (P', 3) [µm]: ``surface.points`` first (unchanged),
        then netgen's interior points; the fluid's tetrahedra (K, 4)
        (netgen's orientation)
    """
    from netgen.meshing import Element2D, FaceDescriptor, Mesh, MeshPoint, Pnt
    from scipy.spatial import cKDTree
    ngm = Mesh(dim=3)
    used = np.unique(np.concatenate([t.ravel() for t in
                                     surface.triangles.values()]))
    ids = {int(i): ngm.Add(MeshPoint(Pnt(*map(float, surface.points[i]))))
           for i in used}
    for k, name in enumerate(_FLUID_BCS, start=1):
        ngm.Add(FaceDescriptor(surfnr=k, domin=1, domout=0, bc=k))
        ngm.SetBCName(k - 1, name)
        for t in surface.triangles[name]:
            # netgen's surface elements: normal out of the domain "domin"
            ngm.Add(Element2D(k, [ids[int(v)] for v in t[_NETGEN_ORDER]]))
    ngm.GenerateVolumeMesh(maxh=maxh, grading=GRADING)
    pts = np.array([[p[0], p[1], p[2]] for p in ngm.Points()])
    tets = np.array([[v.nr - 1 for v in el.vertices]
                     for el in ngm.Elements3D()], dtype=int)
    if len(tets) == 0:
        raise RuntimeError("netgen made no fluid tetrahedra")
    nsurf = sum(len(t) for t in surface.triangles.values())
    if len(ngm.Elements2D()) != nsurf:
        raise RuntimeError("netgen changed the fluid's surface mesh")
    # netgen's points: the surface's (matched by position) and new ones
    scale = np.max(np.abs(surface.points)) + 1.0
    dist, idx = cKDTree(surface.points[used]).query(pts)
    old = dist < 1e-9 * scale
    if old.sum() != len(used):
        raise RuntimeError("netgen moved the fluid's surface points")
    number = np.empty(len(pts), dtype=int)
    number[old] = used[idx[old]]
    number[~old] = len(surface.points) + np.arange((~old).sum())
    all_pts = np.concatenate([surface.points, pts[~old]])
    return all_pts, number[tets]


def merged_mesh(topo: CellTopology3D, surface: FluidSurface,
                fluid_points: np.ndarray, fluid_tets: np.ndarray):
    """One straight-sided NGSolve mesh of the cell's old tetrahedra and the
    fluid's new ones; its first vertices are the cell's, in their old
    order (vertex ``i`` is ``surface.points[i]``)"""
    from netgen.meshing import Element2D, Element3D, Mesh, MeshPoint, Pnt
    import ngsolve as ng
    ngm = Mesh(dim=3)
    ids = [ngm.Add(MeshPoint(Pnt(*map(float, p)))) for p in fluid_points]
    fluid_idx = ngm.AddRegion("fluid", dim=3)
    cell_idx = ngm.AddRegion("cell", dim=3)
    for tet in topo.tets:
        ngm.Add(Element3D(cell_idx, [ids[surface.old_index[int(v)]]
                                     for v in tet]))
    for tet in fluid_tets:
        ngm.Add(Element3D(fluid_idx, [ids[int(v)] for v in tet]))
    regions = [(name, fluid_idx, cell_idx if name == "interface" else 0)
               for name in _FLUID_BCS]
    regions += [("cell " + name, cell_idx, 0) for name in MIRROR_FRAMES]
    for name, inside, outside in regions:
        fd = ngm.AddRegion(name.split()[-1], dim=2)
        desc = ngm.FaceDescriptors()[fd - 1]
        desc.domin, desc.domout = inside, outside
        if name.startswith("cell "):
            tris = topo.faces[name.split()[-1]]
            tris = np.array([[surface.old_index[int(v)] for v in t]
                             for t in tris])
            tris = oriented(fluid_points, tris, np.tile(
                MIRROR_FRAMES[name.split()[-1]][0], (len(tris), 1)))
        else:
            tris = surface.triangles[name]
        for t in tris:
            ngm.Add(Element2D(fd, [ids[int(v)] for v in t[_NETGEN_ORDER]]))
    _add_interface_mirror_edges(ngm, ids, topo, surface)
    return ng.Mesh(ngm)


def _edges(triangles) -> set[tuple[int, int]]:
    return {(min(int(t[i]), int(t[j])), max(int(t[i]), int(t[j])))
            for t in triangles for i, j in ((0, 1), (1, 2), (2, 0))}


def _add_interface_mirror_edges(ngm, ids, topo: CellTopology3D,
                                surface: FluidSurface) -> None:
    """The edges where the cell's surface meets each mirror, named as on
    the first mesh (:data:`..mesh.INTERFACE_MIRRORS`)"""
    from netgen.meshing import Element1D
    interface = _edges(surface.triangles["interface"])
    for k, name in enumerate(MIRROR_FRAMES, start=1):
        if name not in topo.faces:
            continue
        mirror = _edges([[surface.old_index[int(v)] for v in t]
                         for t in topo.faces[name]])
        ngm.SetCD2Name(k, INTERFACE_MIRRORS[name])
        for a, b in sorted(interface & mirror):
            ngm.Add(Element1D([ids[a], ids[b]], index=k))


def edge_table(mesh) -> dict[tuple[int, int], int]:
    return {tuple(sorted(v.nr for v in e.vertices)): e.nr for e in mesh.edges}


def edge_shape_at_midpoint(mesh) -> float:
    """Value of NGSolve's quadratic H1 edge shape function at the edge's
    midpoint (measured on the first edge of `mesh`, straight sided; the
    same for every order-2 H1 space)"""
    import ngsolve as ng
    space = ng.H1(mesh, order=2)
    gf = ng.GridFunction(space)
    edge = mesh.edges[0]
    dofs = list(space.GetDofNrs(ng.NodeId(ng.EDGE, edge.nr)))
    gf.vec.FV().NumPy()[dofs[0]] = 1.0
    a, b = (np.array(mesh.vertices[v.nr].point) for v in edge.vertices)
    m = 0.5 * (a + b)
    val = float(np.asarray(gf(mesh(*m))).ravel()[0])
    if abs(val) < 1e-6:
        raise RuntimeError("the edge shape function vanishes at the midpoint")
    return val


def fluid_min_dihedral(points: np.ndarray, tets: np.ndarray) -> float:
    """Smallest dihedral angle [deg] of tetrahedra (K, 4)"""
    p = points[tets]
    best = 180.0
    for i in range(4):
        for j in range(i + 1, 4):
            k, m = [q for q in range(4) if q not in (i, j)]
            e = p[:, j] - p[:, i]
            n1 = np.cross(e, p[:, k] - p[:, i])
            n2 = np.cross(e, p[:, m] - p[:, i])
            c = np.einsum("ki,ki->k", n1, n2) / (
                np.linalg.norm(n1, axis=1) * np.linalg.norm(n2, axis=1))
            best = min(best, float(np.degrees(np.arccos(
                np.clip(c, -1, 1))).min()))
    return best

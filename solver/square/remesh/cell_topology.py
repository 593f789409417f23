"""The cell's tetrahedra and boundary faces in a 3D mesh, and its P2 fields at their nodes
"""
from __future__ import annotations

import numpy as np

from ...core.topology import TET_EDGES, TET_VERTICES, cell_elements


class CellTopology3D:
    """The cell's elements and boundary in a 3D mesh

    Attributes
    ----------
    element_nrs, tets
        Element numbers (M,) and their vertex numbers (M, 4), local order
    vertices
        Vertex numbers of the cell, increasing (N,)
    faces
        Boundary faces of the cell: ``{name: (K, 3) vertex numbers}`` for
        "interface", "mirror_z" and "mirror_d", oriented with the normal
        out of the cell
    """

    def __init__(self, mesh):
        import ngsolve as ng
        self.element_nrs, self.tets = cell_elements(mesh)
        self.vertices = np.unique(self.tets)
        #: sorted vertex triple of each cell face -> opposite vertex
        self.opposite = {}
        for tet in self.tets:
            for k in range(4):
                tri = tuple(sorted(np.delete(tet, k).tolist()))
                self.opposite[tri] = int(tet[k])
        faces: dict[str, list] = {"interface": [], "mirror_z": [],
                                  "mirror_d": []}
        for el in mesh.Elements(ng.BND):
            if el.mat in faces:
                tri = [v.nr for v in el.vertices]
                if tuple(sorted(tri)) in self.opposite:
                    faces[el.mat].append(tri)
        self.faces = {k: np.array(v, dtype=int).reshape(-1, 3)
                      for k, v in faces.items()}


def vertex_values(gf) -> np.ndarray:
    """Values (nv, 3) of a vector H1 field at the mesh's vertices (its
    vertex dofs are its nodal values; 0 where a component has no dof, as
    in a compressed space)"""
    import ngsolve as ng
    vec = gf.vec.FV().NumPy()
    out = np.zeros((gf.space.mesh.nv, 3))
    for i in range(len(out)):
        dofs = np.array(gf.space.GetDofNrs(ng.NodeId(ng.VERTEX, i)))
        out[i, dofs >= 0] = vec[dofs[dofs >= 0]]
    return out


def vertex_positions(model) -> np.ndarray:
    """Current positions (nv, 3) of all mesh vertices: the mesh point
    plus the mesh motion (the displacement, and the wall's slide) [µm]"""
    pts = np.array([v.point for v in model.mesh.vertices])
    disp = vertex_values(model.gf.components[2])
    if getattr(model, "slides", False):
        disp += vertex_values(model.gf.components[5])
    return pts + disp


def cell_nodal_values(model, topo: CellTopology3D) -> dict[str, np.ndarray]:
    """The cell's current (``x``) and stress-free (``X``) positions on each
    of its elements, nodal P2: (M, 10, 3) at the element's vertices and
    the midpoints of the edges :data:`TET_EDGES` [µm]"""
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    ref = getattr(model, "reference_map", None)
    pts = [np.array(p) for p in TET_VERTICES]
    pts += [0.5 * (pts[i] + pts[j]) for i, j in TET_EDGES]
    ir = ng.IntegrationRule([tuple(p) for p in pts], [1.0] * 10)
    mp = mesh.MapToAllElements(ir, ng.VOL)
    pos = np.asarray(ng.CF((ng.x, ng.y, ng.z))(mp)).reshape(-1, 10, 3)
    disp = np.asarray(d(mp)).reshape(-1, 10, 3)
    X = pos if ref is None else np.asarray(ref(mp)).reshape(-1, 10, 3)
    sel = topo.element_nrs
    return {"x": (pos + disp)[sel], "X": X[sel]}

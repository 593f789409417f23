"""Remeshing of the fluid alone; the cell keeps its elements

The ALE fluid mesh of :mod:`.model` degenerates behind the shoulder of a
strongly deformed cell. :func:`remesh_fluid` builds a new mesh of the
current configuration from

- the cell's own elements, unchanged in number and connectivity, their
  vertices moved to their current positions, and
- a fresh netgen mesh of the fluid around them, whose interface vertices
  are the cell's boundary vertices.

The new mesh is straight sided. The cell's fields are carried over
element by element, exactly: on each cell element the current position
``x`` and the stress-free position ``X`` (the reference map, see
:class:`.model.AxisymmetricFSI`) are the same functions of the
element's barycentric coordinates as before. The new displacement is
zero at the old vertices, its edge and bubble coefficients carry the
curvature of the current configuration; the reference map is the old
one. The solid pressure and the cell's bubbles are copied element by
element. So the cell's discrete equations are those of the old mesh
(from a straight-sided old mesh: identical; from the curved sphere of
the first mesh: to the P2 interpolation of its cubic geometry), and
there is no scattered interpolation of the stress-free state. The flow
is carried over through the inverse mesh motion (see
:func:`.remesh_whole.transfer_flow`) and re-solved around the fixed shape
before the whole problem is solved again.

Netgen splits some of the polygon's edges (where the fluid's mesh size
must be smaller); the cell element at such an edge is replaced by a fan
of children through the split points, whose fields are the parent's
restricted (exact for the positions and the pressure; the cubic bubble
of the displacement starts at zero).

:func:`edge_turns` measures how well the cell's boundary edges still
resolve its shape; the continuation (:mod:`dclab_hyperlut.solver.core.continuation`) remeshes the cell too
(:mod:`.remesh_whole`, with shorter edges where the contour turns fast) when
they do not.
"""
from __future__ import annotations

import numpy as np

from ..core.topology import cell_elements, chain_ends, edge_links, walk_chain

#: Value of NGSolve's quadratic H1 edge shape function at the edge's
#: midpoint (hierarchical basis; measured, see tests)
EDGE_SHAPE_AT_MIDPOINT = -0.125

#: Reference coordinates of the edge midpoints of a triangle, in the
#: order of its local edges (v0 v1), (v0 v2), (v1 v2); NGSolve's
#: reference triangle has v0 = (1, 0), v1 = (0, 1), v2 = (0, 0)
_MIDPOINTS = ((0.5, 0.5), (0.5, 0.0), (0.0, 0.5))
_LOCAL_EDGES = ((0, 1), (0, 2), (1, 2))

#: Largest interface segment of the fluid geometry as a multiple of its
#: length
SEGMENT_MAXH_FACTOR = 1.5


class CellTopology:
    """The cell's elements and boundary in a mesh

    Attributes
    ----------
    vertices
        Vertex numbers of the cell, increasing (N,)
    element_nrs, triangles
        Element numbers (M,) and their vertex numbers (M, 3)
    chain
        Vertex numbers of the interface from the rear axis point to the
        front axis point
    axis
        Vertex pairs of the cell's boundary on the axis
    """

    def __init__(self, mesh):
        import ngsolve as ng
        self.element_nrs, self.triangles = cell_elements(mesh)
        self.vertices = np.unique(self.triangles)
        cell_set = set(self.vertices.tolist())
        interface = []
        self.axis = []
        for el in mesh.Elements(ng.BND):
            a, b = (v.nr for v in el.vertices)
            if el.mat == "interface":
                interface.append((a, b))
            elif el.mat == "axis" and a in cell_set and b in cell_set:
                self.axis.append((a, b))
        links = edge_links(interface)
        ends = chain_ends(links)
        if len(ends) != 2:
            raise ValueError("the cell's interface is not one open chain")
        z = {v: mesh.vertices[v].point[0] for v in ends}
        self.chain = np.array(walk_chain(links, min(ends, key=z.get)),
                              dtype=int)


def cell_nodal_values(model, topo: CellTopology) -> dict[str, np.ndarray]:
    """The cell's fields as nodal P2 (positions) and P1 (solid pressure)
    on each of its elements

    Returns
    -------
    values
        ``x`` current and ``X`` stress-free positions (M, 6, 2) at the
        element's vertices v0, v1, v2 and the midpoints of its edges
        (v0 v1), (v0 v2), (v1 v2); ``ps`` solid pressure (M, 3) at the
        vertices
    """
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    ref = model.reference_map
    ir = ng.IntegrationRule([(1.0, 0.0), (0.0, 1.0), (0.0, 0.0),
                             *_MIDPOINTS], [1.0] * 6)
    mp = mesh.MapToAllElements(ir, ng.VOL)
    pos = np.column_stack([np.asarray(ng.x(mp)).ravel(),
                           np.asarray(ng.y(mp)).ravel()]).reshape(-1, 6, 2)
    disp = np.asarray(d(mp)).reshape(-1, 6, 2)
    X = pos if ref is None else np.asarray(ref(mp)).reshape(-1, 6, 2)
    ps = np.asarray(model.gf.components[3](mp)).reshape(-1, 6)[:, :3]
    sel = topo.element_nrs
    return {"x": (pos + disp)[sel], "X": X[sel], "ps": ps[sel]}


def p2_at(nodal: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Nodal P2 values (..., 6, k) at barycentric coordinates (..., n, 3)
    """
    l0, l1, l2 = lam[..., 0], lam[..., 1], lam[..., 2]
    shape = np.stack([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1),
                      l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l0 * l2,
                      4 * l1 * l2], axis=-1)
    return np.einsum("...ns,...sk->...nk", shape, nodal)


def fluid_mesh(spec, polyline: np.ndarray):
    """NGSolve mesh of the fluid around a polygonal cell (netgen may split
    some of the polygon's edges: see :func:`split_cell`)

    Parameters
    ----------
    spec
        Mesh sizes (:class:`.mesh.MeshSpec`)
    polyline
        Interface vertices (z, r) from the rear to the front axis point
    """
    from netgen.geom2d import SplineGeometry
    import ngsolve
    rc, r, L = spec.channel_radius, spec.cell_radius, spec.half_length
    zw = min(3 * r, L / 2)
    geo = SplineGeometry()
    outer = [geo.AppendPoint(*xy) for xy in
             [(-L, 0), (L, 0), (L, rc), (zw, rc), (-zw, rc), (-L, rc)]]
    cell = [geo.AppendPoint(float(z), float(rr)) for z, rr in polyline]

    def line(a, b, bc, maxh):
        geo.Append(["line", a, b], bc=bc, leftdomain=1, rightdomain=0,
                   maxh=maxh)
    line(outer[0], cell[0], "axis", spec.h_far)
    lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    for k, length in enumerate(lengths):
        line(cell[k], cell[k + 1], "interface",
             SEGMENT_MAXH_FACTOR * length)
    line(cell[-1], outer[1], "axis", spec.h_far)
    line(outer[1], outer[2], "outlet", spec.h_far)
    line(outer[2], outer[3], "wall", spec.h_far)
    line(outer[3], outer[4], "wall", spec.h_wall)
    line(outer[4], outer[5], "wall", spec.h_far)
    line(outer[5], outer[0], "inlet", spec.h_far)
    geo.SetMaterial(1, "fluid")
    return ngsolve.Mesh(geo.GenerateMesh(maxh=spec.h_far, grading=0.3))


class NewCell:
    """The cell's elements for the new mesh: the old ones, those at an
    interface edge that netgen split replaced by a fan of children

    Attributes
    ----------
    points
        Mesh positions (N, 2): the old cell vertices (current positions,
        old order), then the split points
    triangles
        (M, 3) indices into `points`
    parent
        (M,) index of each triangle's old element (into
        ``CellTopology.element_nrs``)
    lam
        (M, 3, 3) barycentric coordinates of each triangle's vertices in
        its parent (identity rows for a kept element)
    kept
        (M,) True where the triangle is its parent
    axis
        Index pairs of the boundary segments on the axis
    """

    def __init__(self, topo: CellTopology, x_vertex: np.ndarray,
                 fluid) -> None:
        index = {int(v): i for i, v in enumerate(topo.vertices)}
        points = [p for p in x_vertex]
        chain = [index[int(v)] for v in topo.chain]
        chain_pts = x_vertex[chain]
        scale = np.max(np.abs(chain_pts)) + 1.0
        # the fluid's interface points that are not cell vertices, each on
        # one edge (chain[k], chain[k + 1]) at a fraction s of it
        splits: dict[int, list[tuple[float, int]]] = {}
        for fv in fluid.vertices:
            p = np.array(fv.point)
            if np.min(np.linalg.norm(chain_pts - p, axis=1)) < 1e-9 * scale:
                continue
            a, b = chain_pts[:-1], chain_pts[1:]
            ab = b - a
            s = np.clip(np.sum((p - a) * ab, axis=1)
                        / np.sum(ab * ab, axis=1), 0, 1)
            dist = np.linalg.norm(a + s[:, None] * ab - p, axis=1)
            k = int(np.argmin(dist))
            if dist[k] < 1e-9 * scale and 0 < s[k] < 1:
                points.append(p)
                splits.setdefault(k, []).append((float(s[k]),
                                                 len(points) - 1))
        edge_of = {tuple(sorted((chain[k], chain[k + 1]))): k
                   for k in range(len(chain) - 1)}
        tris, parent, lam, kept = [], [], [], []
        eye = np.eye(3)
        for e, tri in enumerate(topo.triangles):
            loc = [index[int(v)] for v in tri]
            cut = None
            for i, j in _LOCAL_EDGES:
                k = edge_of.get(tuple(sorted((loc[i], loc[j]))))
                if k is not None and k in splits:
                    cut = (i, j, k)
            if cut is None:
                tris.append(loc)
                parent.append(e)
                lam.append(eye)
                kept.append(True)
                continue
            i, j, k = cut
            o = 3 - i - j
            # the fan from the opposite vertex o over the split edge, in
            # the order of the edge from local vertex i to j
            forward = chain[k] == loc[i]
            pts = sorted(splits[k])
            fracs = [0.0] + [sv for sv, _ in pts] + [1.0]
            ids = [chain[k]] + [pid for _, pid in pts] + [chain[k + 1]]
            if not forward:
                fracs = [1 - f for f in fracs[::-1]]
                ids = ids[::-1]
            for m in range(len(ids) - 1):
                bary = []
                for f in (fracs[m], fracs[m + 1]):
                    b = np.zeros(3)
                    b[i], b[j] = 1 - f, f
                    bary.append(b)
                bary.append(eye[o])
                child = [ids[m], ids[m + 1], loc[o]]
                c_lam = np.array(bary)
                # the parent's orientation: vertex order (i, j, o) is that
                # of the parent when (i, j, o) is an even permutation
                if (i, j, o) not in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
                    child = [child[1], child[0], child[2]]
                    c_lam = c_lam[[1, 0, 2]]
                tris.append(child)
                parent.append(e)
                lam.append(c_lam)
                kept.append(False)
        self.points = np.array(points)
        self.triangles = np.array(tris, dtype=int)
        self.parent = np.array(parent, dtype=int)
        self.lam = np.array(lam)
        self.kept = np.array(kept)
        self.axis = [(index[int(a)], index[int(b)]) for a, b in topo.axis]
        self.n_split = len(points) - len(x_vertex)


def merged_mesh(cell: NewCell, fluid):
    """The new cell's elements and the fluid mesh `fluid`, one
    straight-sided NGSolve mesh; the cell's vertices come first, in their
    old order (so that NGSolve orients edges and element shape functions
    alike on the old and the new cell), its elements too

    Returns
    -------
    mesh
        Vertex ``i`` of the mesh is ``cell.points[i]``
    """
    from netgen.meshing import Element1D, Element2D, Mesh, MeshPoint, Pnt
    import ngsolve as ng
    ngm = Mesh(dim=2)
    ids = [ngm.Add(MeshPoint(Pnt(float(z), float(r), 0)))
           for z, r in cell.points]
    scale = np.max(np.abs(cell.points)) + 1.0
    fluid_ids = {}
    for fv in fluid.vertices:
        p = np.array(fv.point)
        dist = np.linalg.norm(cell.points - p, axis=1)
        k = int(np.argmin(dist))
        if dist[k] < 1e-9 * scale:
            fluid_ids[fv.nr] = ids[k]
        else:
            fluid_ids[fv.nr] = ngm.Add(MeshPoint(Pnt(p[0], p[1], 0)))
    fluid_idx = ngm.AddRegion("fluid", dim=2)
    cell_idx = ngm.AddRegion("cell", dim=2)
    for tri in cell.triangles:
        ngm.Add(Element2D(cell_idx, [ids[v] for v in tri]))
    for el in fluid.Elements(ng.VOL):
        ngm.Add(Element2D(fluid_idx, [fluid_ids[v.nr]
                                      for v in el.vertices]))
    # boundaries, each with the domains on its two sides (which NGSolve
    # needs for the spaces defined on one domain)
    bnd = {}
    for name, inside, outside in (
            ("axis", fluid_idx, 0), ("inlet", fluid_idx, 0),
            ("outlet", fluid_idx, 0), ("wall", fluid_idx, 0),
            ("interface", fluid_idx, cell_idx), ("cell axis", cell_idx, 0)):
        bnd[name] = ngm.AddRegion(name.split()[-1], dim=1)
        desc = ngm.EdgeDescriptors()[bnd[name] - 1]
        desc.domin, desc.domout = inside, outside
    for el in fluid.Elements(ng.BND):
        ngm.Add(Element1D([fluid_ids[v.nr] for v in el.vertices],
                          index=bnd[el.mat]))
    for a, b in cell.axis:
        ngm.Add(Element1D([ids[a], ids[b]], index=bnd["cell axis"]))
    return ng.Mesh(ngm)


def polyline_interface(points: np.ndarray):
    """The interface t -> (z, r) of a straight-sided mesh: the polygon
    through `points`, t proportional to the arc length"""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)]) / np.sum(seg)

    def interface(t, nu: int = 0):
        t = np.asarray(t, dtype=float)
        if nu:
            k = np.clip(np.searchsorted(s, t, side="right") - 1, 0,
                        len(seg) - 1)
            return np.diff(points, axis=0)[k] / np.diff(s)[k, None]
        return np.column_stack([np.interp(t, s, points[:, 0]),
                                np.interp(t, s, points[:, 1])])
    return interface


def _interior_dofs(space, nr: int) -> list[int]:
    """Degrees of freedom of element `nr` that belong to no vertex or edge
    (in the space's order)"""
    import ngsolve as ng
    el = ng.ElementId(ng.VOL, nr)
    shared = set()
    for node in space.mesh[el].vertices:
        shared.update(space.GetDofNrs(node))
    for node in space.mesh[el].edges:
        shared.update(space.GetDofNrs(node))
    return [d for d in space.GetDofNrs(el) if d not in shared and d >= 0]


def _nodal_p2_field(space, cell: NewCell, nodal: np.ndarray):
    """GridFunction of `space` (vector H1, order 2) with nodal values
    (M, 6, 2) on the cell's triangles (vertices, then the midpoints of the
    local edges (v0 v1), (v0 v2), (v1 v2)); zero elsewhere"""
    import ngsolve as ng
    mesh = space.mesh
    edges = {tuple(sorted(v.nr for v in e.vertices)): e.nr
             for e in mesh.edges}
    gf = ng.GridFunction(space)
    vec = gf.vec.FV().NumPy()
    vec[:] = 0.0
    for tri, vals in zip(cell.triangles, nodal):
        for j, v in enumerate(tri):
            vec[list(space.GetDofNrs(ng.NodeId(ng.VERTEX, int(v))))] = vals[j]
        for j, (a, b) in enumerate(_LOCAL_EDGES):
            bubble = vals[3 + j] - 0.5 * (vals[a] + vals[b])
            nr = edges[tuple(sorted((int(tri[a]), int(tri[b]))))]
            dofs = list(space.GetDofNrs(ng.NodeId(ng.EDGE, nr)))
            vec[dofs[:2]] = bubble / EDGE_SHAPE_AT_MIDPOINT
    return gf


def _set_linear(gf, elements: np.ndarray, vertex_values: np.ndarray):
    """Set an L2 order-1 field on `elements` to the linear functions with
    `vertex_values` (len(elements), 3) at their vertices v0, v1, v2"""
    import ngsolve as ng
    mesh = gf.space.mesh
    ir = ng.IntegrationRule([(1.0, 0.0), (0.0, 1.0), (0.0, 0.0)],
                            [1.0] * 3)
    mp = mesh.MapToAllElements(ir, ng.VOL)
    dofs = np.array([gf.space.GetDofNrs(ng.ElementId(ng.VOL, int(e)))
                     for e in elements])
    vec = gf.vec.FV().NumPy()
    keep = vec.copy()
    basis = np.zeros((len(elements), 3, 3))
    for j in range(3):
        vec[:] = 0.0
        vec[dofs[:, j]] = 1.0
        vals = np.asarray(gf(mp)).reshape(-1, 3)
        basis[:, :, j] = vals[elements]
    coef = np.linalg.solve(basis, vertex_values[..., None])[..., 0]
    vec[:] = keep
    vec[dofs] = coef


def remesh_fluid(model):
    """A new model on a mesh of the current configuration of `model`,
    the cell's elements kept (see the module docstring)

    Returns
    -------
    new_model
        Same scene and mesh sizes, the cell's state carried over exactly
        (up to the bubbles of split elements), the flow transferred and
        re-solved around the fixed shape (not yet the coupled problem)
    """
    import ngsolve as ng

    from .model import AxisymmetricFSI
    from .remesh_whole import transfer_flow
    topo = CellTopology(model.mesh)
    nodal = cell_nodal_values(model, topo)
    index = {int(v): i for i, v in enumerate(topo.vertices)}
    x_vertex = np.zeros((len(topo.vertices), 2))
    for tri, vals in zip(topo.triangles, nodal["x"]):
        for j, v in enumerate(tri):
            x_vertex[index[int(v)]] = vals[j]
    chain = [index[int(v)] for v in topo.chain]
    x_vertex[[chain[0], chain[-1]], 1] = 0.0  # the axis points stay on it
    polyline = x_vertex[chain]
    fluid = fluid_mesh(model.spec, polyline)
    cell = NewCell(topo, x_vertex, fluid)
    mesh = merged_mesh(cell, fluid)
    # nodal values on the new triangles: the parents' P2 (and P1) fields
    # at the children's vertices and edge midpoints
    lam = cell.lam
    lam6 = np.concatenate([lam, 0.5 * (lam[:, [0, 0, 1]]
                                       + lam[:, [1, 2, 2]])], axis=1)
    x_new = p2_at(nodal["x"][cell.parent], lam6)
    X_new = p2_at(nodal["X"][cell.parent], lam6)
    ps_new = np.einsum("mnk,mk->mn", lam, nodal["ps"][cell.parent])
    # the mesh positions: straight triangles through the vertices
    straight = cell.points[cell.triangles]
    straight6 = np.concatenate([straight, 0.5 * (
        straight[:, [0, 0, 1]] + straight[:, [1, 2, 2]])], axis=1)
    Xgf = _nodal_p2_field(ng.VectorH1(mesh, order=2), cell, X_new)
    interface = polyline_interface(cell.points[CellTopology(mesh).chain])
    new = AxisymmetricFSI(model.scene, spec=model.spec, interface=interface,
                          reference_map=lambda m: Xgf, mesh=mesh)
    new._mu.Set(model._mu.Get())
    new._power.Set(model._power.Get())
    # displacement: current minus mesh position (zero at the old vertices)
    d_new = new.gf.components[2]
    d_new.vec.data = _nodal_p2_field(d_new.space, cell,
                                     x_new - straight6).vec
    # element-internal parts of kept elements, copied: the cell's
    # displacement bubbles and its pressure; split elements get the
    # parent's linear pressure and no bubble
    d_old, ps_old = model.gf.components[2], model.gf.components[3]
    ps_gf = new.gf.components[3]
    for k in np.flatnonzero(cell.kept):
        nr = int(topo.element_nrs[cell.parent[k]])
        for old_gf, new_gf in ((d_old, d_new), (ps_old, ps_gf)):
            src = _interior_dofs(old_gf.space, nr)
            dst = _interior_dofs(new_gf.space, int(k))
            if len(src) != len(dst):
                raise RuntimeError("the cell's element spaces differ")
            if src:
                new_gf.vec.FV().NumPy()[dst] = old_gf.vec.FV().NumPy()[src]
    children = np.flatnonzero(~cell.kept)
    if len(children):
        _set_linear(ps_gf, children, ps_new[children])
    transfer_flow(model, new)
    if new.director is not None:  # the director follows the state
        new.set_director()
    new.solve_flow()
    return new


#: Sub-chords per interface edge when measuring how much it turns
TURN_SAMPLES = 8


def edge_turns(model) -> np.ndarray:
    """How much the current interface turns along each of its edges
    [rad]: the tangent's change inside the edge plus half the kinks at
    its ends (the displacement is only continuous across vertices)

    Returns
    -------
    turns
        One value per interface edge, from the rear to the front
    """
    from .remesh_whole import deformed_contour, interface_reference_points
    topo = CellTopology(model.mesh)
    ref = np.array([model.mesh.vertices[int(v)].point for v in topo.chain])
    tf = np.linspace(0, 1, 4001)
    curve = interface_reference_points(model, tf)
    t_v = tf[np.argmin(np.linalg.norm(curve[None] - ref[:, None], axis=2),
                       axis=1)]
    t_v[0], t_v[-1] = 0.0, 1.0
    frac = np.linspace(0, 1, TURN_SAMPLES + 1)
    t = (t_v[:-1, None] + np.diff(t_v)[:, None] * frac).ravel()
    pts = deformed_contour(model, t).reshape(len(t_v) - 1,
                                             TURN_SAMPLES + 1, 2)
    chords = np.diff(pts, axis=1)
    theta = np.unwrap(np.arctan2(chords[..., 1], chords[..., 0]).ravel()
                      ).reshape(chords.shape[:2])
    inside = np.abs(theta[:, -1] - theta[:, 0])
    # kinks at the vertices; at the axis points with the contour's mirror
    # image (the chord and its mirror meet at 2 atan(|dz| / |dr|))
    ends = [2 * np.arctan2(abs(c[0]), abs(c[1]))
            for c in (chords[0, 0], chords[-1, -1])]
    kinks = np.concatenate([[ends[0]],
                            np.abs(theta[1:, 0] - theta[:-1, -1]),
                            [ends[1]]])
    return inside + 0.5 * (kinks[:-1] + kinks[1:])

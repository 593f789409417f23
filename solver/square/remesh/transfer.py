"""Carrying the state over to the fresh mesh: P2 nodal values, the flow through the inverse mesh motion, the displacement's extension
"""
from __future__ import annotations

import logging

import numpy as np

from .fluid_surface import FluidSurface
from .volume_mesh import edge_shape_at_midpoint, edge_table

logger = logging.getLogger(__name__)


#: Newton iterations of the inverse mesh motion
INVERSE_ITERATIONS = 30


def set_p2_nodal(gf, vertex_values: dict[int, np.ndarray],
                 edge_values: dict[tuple[int, int], np.ndarray],
                 shape_mid: float) -> None:
    """Set the vertex and edge dofs of an order-2 (vector) H1 field from
    its values at vertices (``{vertex nr: value}``) and edge midpoints
    (``{(a, b) sorted vertex nrs: value}``) of a straight mesh; other
    dofs are left as they are"""
    import ngsolve as ng
    space = gf.space
    vec = gf.vec.FV().NumPy()
    edges = edge_table(space.mesh)
    for v, val in vertex_values.items():
        vec[list(space.GetDofNrs(ng.NodeId(ng.VERTEX, int(v))))] = val
    for (a, b), val in edge_values.items():
        bubble = val - 0.5 * (vertex_values[a] + vertex_values[b])
        dofs = list(space.GetDofNrs(ng.NodeId(ng.EDGE, edges[(a, b)])))
        vec[dofs] = bubble / shape_mid


def inverse_motion(model, x: np.ndarray) -> np.ndarray:
    """Points y of the model's mesh with ``y + d(y) = x`` (Newton), d
    the mesh motion"""
    import ngsolve as ng
    cf = ng.CF(model.mesh_motion())
    a, L = model.spec.half_width, model.spec.half_length
    eps = 1e-12 * a

    def clip(y):
        y = y.copy()
        y[:, 0] = np.clip(y[:, 0], -L + eps, L - eps)
        y[:, 1] = np.clip(y[:, 1], eps, a - eps)
        y[:, 2] = np.clip(y[:, 2], 0.0, y[:, 1])
        return y

    def evaluate(y):
        mp = model.mesh(y[:, 0].copy(), y[:, 1].copy(), y[:, 2].copy())
        return np.asarray(cf(mp)).reshape(len(y), 12)

    y = clip(x - evaluate(clip(x))[:, :3])
    for _ in range(INVERSE_ITERATIONS):
        vals = evaluate(y)
        res = y + vals[:, :3] - x
        if np.max(np.abs(res)) < 1e-10 * a:
            break
        jac = vals[:, 3:].reshape(-1, 3, 3) + np.eye(3)
        y = clip(y - np.linalg.solve(jac, res[..., None])[..., 0])
    else:
        logger.warning("inverse mesh motion: residual %.1e um",
                       np.max(np.abs(res)))
    return y


def transfer_flow(old, new, surface: FluidSurface) -> None:
    """The flow of `old` as initial guess on `new` (same physics)

    Velocity (P2: at the new fluid vertices and edge midpoints) and fluid
    pressure (P1: at the vertices) evaluated in the current configuration
    through the inverse mesh motion of `old`; the interface vertices keep
    their old pressure; the Dirichlet values of `new` are kept.
    """
    import ngsolve as ng
    from scipy.spatial import cKDTree
    mesh = new.mesh
    verts, edges = set(), set()
    for el in mesh.Elements(ng.VOL):
        if el.mat == "fluid":
            vs = [v.nr for v in el.vertices]
            verts.update(vs)
            for i in range(4):
                for j in range(i + 1, 4):
                    edges.add((min(vs[i], vs[j]), max(vs[i], vs[j])))
    verts, edges = sorted(verts), sorted(edges)
    pos = np.array([v.point for v in mesh.vertices])
    x = np.concatenate([pos[verts], 0.5 * (pos[[a for a, _ in edges]]
                                           + pos[[b for _, b in edges]])])
    y = inverse_motion(old, x)
    speed = old.speed()
    comp = old.gf.components
    in_cell = ng.CF([1.0 if m == "cell" else 0.0
                     for m in old.mesh.GetMaterials()])
    cf = ng.CF((comp[0] + speed * old.lift, comp[1], in_cell))
    vals = np.asarray(cf(old.mesh(y[:, 0].copy(), y[:, 1].copy(),
                                  y[:, 2].copy()))).reshape(len(y), 5)
    u, p, cell = vals[:, :3], vals[:, 3], vals[:, 4] > 0.5
    u[cell] = (speed, 0.0, 0.0)
    if cell.any() and (~cell).any():
        _, near = cKDTree(x[~cell]).query(x[cell])
        p[cell] = p[~cell][near]
    nv = len(verts)
    # the interface vertices (the cell's, numbered first): their old
    # pressure, at the same material point
    back = {i: v for v, i in surface.old_index.items()}
    P_old = comp[1]
    n_cell_vertices = len({v.nr for el in mesh.Elements(ng.VOL)
                           if el.mat == "cell" for v in el.vertices})
    for k, v in enumerate(verts):
        if v < n_cell_vertices:
            dofs = list(P_old.space.GetDofNrs(ng.NodeId(ng.VERTEX,
                                                        back[v])))
            p[k] = P_old.vec.FV().NumPy()[dofs[0]]
    ugf = new.gf.components[0]
    free = ugf.space.FreeDofs()
    keep = ugf.vec.FV().NumPy().copy()
    lift = new.lift.vec.FV().NumPy()
    shape_mid = edge_shape_at_midpoint(mesh)
    set_p2_nodal(ugf, dict(zip(verts, u[:nv])),
                 dict(zip(edges, u[nv:])), shape_mid)
    vec = ugf.vec.FV().NumPy()
    vec -= speed * lift
    fixed = np.array([not free[i] for i in range(len(vec))])
    vec[fixed] = keep[fixed]
    pgf = new.gf.components[1]
    pvec = pgf.vec.FV().NumPy()
    for v, val in zip(verts, p[:nv]):
        pvec[list(pgf.space.GetDofNrs(ng.NodeId(ng.VERTEX, v)))] = val
    new.gf.components[4].vec[0] = speed


def extend_into_fluid(model) -> None:
    """Replace the fluid part of the displacement by the harmonic
    extension of its values on the cell (the curvature of the interface,
    which the transfer puts on the interface edges alone)

    Laplace's equation per component on the fluid, the cell's dofs and
    the model's Dirichlet values fixed, the diagonal mirror's
    ``d . n = 0`` by the model's penalty.
    """
    import ngsolve as ng

    from ...core.linear_algebra import sparse_inverse
    from ..mesh import MIRROR_NORMALS
    from ..spaces import MIRROR_PENALTY
    mesh = model.mesh
    d = model.gf.components[2]
    D = d.space
    u, v = D.TnT()
    a = ng.BilinearForm(D)
    a += ng.InnerProduct(ng.Grad(u), ng.Grad(v)) * ng.dx(
        definedon=mesh.Materials("fluid"))
    if "mirror_d" in set(mesh.GetBoundaries()):
        n = ng.CF(MIRROR_NORMALS["mirror_d"])
        a += (MIRROR_PENALTY / ng.specialcf.mesh_size * (u * n) * (v * n)
              * ng.ds(definedon=mesh.Boundaries("mirror_d")))
    a.Assemble()
    free = ng.BitArray(D.FreeDofs())
    for el in mesh.Elements(ng.VOL):
        if el.mat == "cell":
            for dof in D.GetDofNrs(el):
                if dof >= 0:
                    free[dof] = False
    res = d.vec.CreateVector()
    res.data = a.mat * d.vec
    d.vec.data -= sparse_inverse(a.mat, free, model.inverses) * res

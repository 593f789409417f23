"""Remeshing of the fluid alone in the square channel (3D); the cell
keeps its elements

The 3D counterpart of :mod:`dclab_hyperlut.solver.cylinder.remesh_fluid` for :class:`dclab_hyperlut.solver.square.model.SquareFSI`
(prototype). The ALE fluid mesh tangles next to a deformed cell (the
mesh Jacobian falls to zero at D of about 0.025-0.03 on the coarse
preset). :func:`remesh_fluid` builds a new, straight-sided mesh of the
current configuration from

- the cell's own tetrahedra, unchanged in number and connectivity, their
  vertices moved to their current positions ``x = X + d``, and
- a fresh netgen volume mesh of the fluid around them, whose closed
  surface is made of

  - the triangles of the walls, the inlet and the outlet, unchanged
    (the displacement is zero there),
  - the cell's boundary triangles at their current positions,
  - a fresh 2D netgen mesh of each mirror plane (z = 0 and y = z): their
    old triangles slide in the plane and are as distorted near the cell
    as the volume; the new ones keep the boundary edges of the planar
    region (the box edges, the cell's section and the channel axis, its
    fluid vertices at their current positions).

The midpoint nodes of the interface's edges are first moved to the
middle of their curves (:mod:`.midpoint_centring`,
:data:`CENTRE_MIDPOINTS`; the cell's state then changes by the curves'
P2 interpolation error). Otherwise the cell's fields are carried over
element by element, exactly: on each cell element the current position
``x`` and the stress-free position
``X`` (the reference map of :class:`dclab_hyperlut.solver.square.model.SquareFSI`) are the same P2
functions of the element's barycentric coordinates as before (the old
mesh's curved geometry is P2). The new displacement is zero at the old
vertices (but for the diagonal mirror's penalty leak ``d . n``: the
vertices are projected onto the plane, the leak stays in ``d``), its
edge coefficients carry the curvature of the current configuration; the
reference map is the old one (the first mesh: its geometry); the
continuous P1 solid pressure is copied vertex by vertex. The cell's
rows of the residual are then those of the old mesh: the solid part
and the incompressibility rows agree to rounding (measured); only the
diagonal mirror's penalty ``1e8 mu / h (d.n)(e.n)`` differs, by its
``h`` (curved old faces), which Newton corrects by moving the leak by
about 1e-9 µm. The interface's curvature is spread into the fluid's
displacement by a harmonic extension (:func:`extend_into_fluid`; left
on the interface's fluid elements alone, it put the smallest mesh
Jacobian at 0.39 instead of 0.63 at E = 3 kPa, and the re-solved
motion on another branch). The flow is carried over nodally (P2
velocity at the vertices and edge midpoints, P1 pressure at the
vertices) through the inverse of the old mesh motion, and re-solved
around the fixed shape before the whole problem is solved again.

Netgen must not split the cell's edges in the mirror planes (tried at
several gradings, :data:`MIRROR_GRADINGS`); the box edges it splits
split the kept wall, inlet and outlet triangles next to them, the axis
points the second plane adds split the first plane's triangles there.

Measured on the coarse seed (docs in the report of the prototype): the
transfer keeps D to 2e-10 and the volume to 1e-15; re-solving on the
new fluid mesh moves D by -0.3 % at E = 3 kPa (a new fluid mesh of the
coarse preset, one element across the gap, moves D by up to a few per
cent); the fluid's new tetrahedra have dihedral angles down to 6-18
degrees, the mesh Jacobian after re-solving is 0.6-0.7 (the straight
fluid elements next to the curved interface).
"""
from __future__ import annotations

import logging
import time

import numpy as np

from ...core.topology import TET_EDGES
from ..planes import MIRROR_FRAMES, on_plane
from .cell_topology import CellTopology3D, cell_nodal_values, vertex_positions
from .fluid_surface import FluidSurface
from .transfer import extend_into_fluid, set_p2_nodal, transfer_flow
from .volume_mesh import (edge_shape_at_midpoint, fluid_min_dihedral,
                          fluid_volume_mesh, merged_mesh)

logger = logging.getLogger(__name__)


#: Move the midpoint nodes of the cell's interface edges to the middle
#: of their curves when remeshing (:mod:`.midpoint_centring`; medium
#: seed cell: the fresh fluid mesh at 1.5 kPa starts at a
#: smallest Jacobian of 0.78 instead of 0.54, D moves by -0.08 %, and the
#: continuation reaches 1.2 kPa instead of stalling at 1.305)
CENTRE_MIDPOINTS = True


def remesh_fluid(model, solve: bool = True, smooth: bool = True,
                 centre: bool | None = None):
    """A new model on a mesh of the current configuration of `model`,
    the cell's elements kept (see the module docstring)

    Parameters
    ----------
    solve
        Re-solve the flow around the fixed shape (not yet the coupled
        problem)
    smooth
        Spread the interface's curvature into the fluid's displacement
        (:func:`extend_into_fluid`) instead of leaving it to the fluid
        elements at the interface
    centre
        Move the midpoint nodes of the interface's edges to the middle of
        their curves first (:func:`.midpoint_centring.centre_midpoints`;
        default :data:`CENTRE_MIDPOINTS`): the cell's state is then
        carried over up to the curves' P2 interpolation error

    Returns
    -------
    new_model
        Same scene and mesh sizes, the cell's state carried over exactly,
        the flow transferred; its attribute ``remesh_info`` holds the
        sizes, the mirror planes' triangle quality and the timings
    """
    import ngsolve as ng

    from ..model import SquareFSI
    if model.domain != "eighth":
        raise NotImplementedError("fluid remeshing of the eighth channel "
                                  "only (mirror planes z = 0 and y = z)")
    t0 = time.perf_counter()
    centre = CENTRE_MIDPOINTS if centre is None else centre
    topo = CellTopology3D(model.mesh)
    nodal = cell_nodal_values(model, topo)
    if centre:
        from .midpoint_centring import centre_midpoints
        nodal = centre_midpoints(topo.tets, nodal, topo.faces["interface"])
    x_vertex = vertex_positions(model)
    x_true = x_vertex.copy()
    a = model.spec.half_width
    # the mesh's vertices on the mirror planes exactly on them (the
    # diagonal mirror holds d.n = 0 by a penalty only: the leak stays in
    # the cell's new displacement)
    orig = np.array([v.point for v in model.mesh.vertices])
    on_d = on_plane(orig, "mirror_d", a)
    n_d = MIRROR_FRAMES["mirror_d"][0]
    x_vertex[on_d] -= np.outer(x_vertex[on_d] @ n_d, n_d)
    x_vertex[on_plane(orig, "mirror_z", a), 2] = 0.0
    surface = FluidSurface(model, topo, x_vertex)
    t1 = time.perf_counter()
    fpts, ftets = fluid_volume_mesh(surface, model.spec.h_far)
    t2 = time.perf_counter()
    mesh = merged_mesh(topo, surface, fpts, ftets)
    # the cell's P2 fields on the new (straight) cell: nodal values
    ncell = len(topo.vertices)
    new_nr = {int(v): surface.old_index[int(v)] for v in topo.vertices}
    X_vert, X_edge, d_vert, d_edge = {}, {}, {}, {}
    for tet, xv, Xv in zip(topo.tets, nodal["x"], nodal["X"]):
        nt = [new_nr[int(v)] for v in tet]
        for j, v in enumerate(nt):
            X_vert[v] = Xv[j]
            # zero but for the diagonal mirror's leak d.n (the vertices
            # are projected onto the plane): the penalty's reaction,
            # 1e8 mu / h (d.n), is kept
            d_vert[v] = x_true[int(tet[j])] - fpts[v]
        for k, (i, j) in enumerate(TET_EDGES):
            key = (min(nt[i], nt[j]), max(nt[i], nt[j]))
            X_edge[key] = Xv[4 + k]
            straight = 0.5 * (fpts[nt[i]] + fpts[nt[j]])
            d_edge[key] = xv[4 + k] - straight
    Xgf = ng.GridFunction(ng.VectorH1(mesh, order=2))
    shape_mid = edge_shape_at_midpoint(mesh)
    set_p2_nodal(Xgf, X_vert, X_edge, shape_mid)
    new = SquareFSI(model.scene, spec=model.spec, domain=model.domain,
                    reference_map=lambda m: Xgf, mesh=mesh)
    new._mu.Set(model._mu.Get())
    new._power.Set(model._power.Get())
    new.residual_scale = model.residual_scale
    new.set_inflow()
    d_new = new.gf.components[2]
    set_p2_nodal(d_new, d_vert, d_edge, shape_mid)
    # the solid pressure, vertex by vertex
    ps_old, ps_new = model.gf.components[3], new.gf.components[3]
    po, pn = ps_old.vec.FV().NumPy(), ps_new.vec.FV().NumPy()
    for v in topo.vertices:
        src = list(ps_old.space.GetDofNrs(ng.NodeId(ng.VERTEX, int(v))))
        dst = list(ps_new.space.GetDofNrs(ng.NodeId(ng.VERTEX,
                                                    new_nr[int(v)])))
        pn[dst] = po[src]
    j_straight = new.min_jacobian()
    if smooth:
        extend_into_fluid(new)
    transfer_flow(model, new, surface)
    if new.director is not None:  # the director follows the state
        new.set_director()
    t3 = time.perf_counter()
    new.remesh_info = {
        "ne": mesh.ne, "nv": mesh.nv, "ndof": new.X.ndof,
        "cell_vertices": ncell, "fluid_tets": len(ftets),
        "mirror_min_angle": surface.quality,
        "outer_splits": surface.outer_splits,
        "axis_points": surface.axis_points,
        "fluid_min_angle_new": fluid_min_dihedral(fpts, ftets),
        "min_jacobian_transferred": (j_straight, new.min_jacobian()),
        "seconds": {"surface": t1 - t0, "volume": t2 - t1,
                    "model+transfer": t3 - t2}}
    if solve:
        rep = new.newton(maxit=30, freedofs=new.flow_dofs())
        new.remesh_info["flow_solve"] = rep
    return new



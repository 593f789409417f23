"""The closed surface of the fluid around the deformed cell: kept outer faces, the cell's faces, fresh mirror planes
"""
from __future__ import annotations

import numpy as np

from ..planes import MIRROR_FRAMES, PLANE_TOL
from .cell_topology import CellTopology3D
from .mirror_mesh import (boundary_loop, min_angle, mirror_mesh, oriented,
                          split_triangles, with_axis_points)

#: Outward normals of the fluid's flat outer faces
_OUTER = {"inlet": (-1.0, 0.0, 0.0), "outlet": (1.0, 0.0, 0.0),
          "wall": (0.0, 1.0, 0.0)}


class FluidSurface:
    """The closed surface of the fluid region in the current configuration

    Attributes
    ----------
    points
        (P, 3) positions [µm]: the old vertices used (by
        :attr:`old_index`), then the mirror planes' new interior points
    old_index
        ``{old vertex number: index into points}``
    triangles
        ``{boundary name: (K, 3)}`` indices into `points`, normals out of
        the fluid
    quality
        ``{mirror name: (old, new)}`` smallest angle [deg] of the plane's
        fluid triangles before (moved) and after remeshing
    outer_splits
        Points netgen put on the box edges of the mirror planes (the kept
        triangles of the walls, inlet and outlet there are split)
    axis_points
        Points the second plane's mesh put on the channel axis (the first
        plane's triangles there are split)
    """

    def __init__(self, model, topo: CellTopology3D, x_vertex: np.ndarray):
        import ngsolve as ng
        mesh = model.mesh
        spec = model.spec
        a = spec.half_width
        cell_faces = set(topo.opposite)
        outer: dict[str, list] = {k: [] for k in _OUTER}
        mirror: dict[str, list] = {k: [] for k in MIRROR_FRAMES}
        for el in mesh.Elements(ng.BND):
            tri = [v.nr for v in el.vertices]
            if el.mat in outer:
                outer[el.mat].append(tri)
            elif el.mat in mirror and tuple(sorted(tri)) not in cell_faces:
                mirror[el.mat].append(tri)
        points: list[np.ndarray] = []
        self.old_index: dict[int, int] = {}

        def index(v: int) -> int:
            if v not in self.old_index:
                self.old_index[v] = len(points)
                points.append(x_vertex[v])
            return self.old_index[v]

        # the cell's vertices first (old order), then the others
        for v in topo.vertices:
            index(int(v))
        outer_tris = {name: [[index(v) for v in t] for t in lst]
                      for name, lst in outer.items()}
        tris: dict[str, np.ndarray] = {}
        tris["interface"] = np.array(
            [[index(int(v)) for v in t] for t in topo.faces["interface"]])
        ncell = len(topo.vertices)  # the cell's points come first
        self.quality = {}
        self.outer_splits = 0
        ex = np.array([1.0, 0.0, 0.0])
        loops = {name: [index(v) for v in boundary_loop(np.array(lst))]
                 for name, lst in mirror.items()}
        # the planes one after the other: the second one's polygon gets
        # the points netgen put on the channel axis (their common edge)
        # in the first; the points the second one puts there, and those
        # either puts on a box edge, split the triangles next to that edge
        # (a fan from the opposite vertex) in the first plane and the kept
        # faces
        axis_x: list[float] = []
        self.axis_points = 0
        done: dict[str, list] = {}
        for name, base in loops.items():
            _, across = MIRROR_FRAMES[name]
            loop = with_axis_points(base, points, axis_x, ex, a)
            lp = np.array([points[i] for i in loop])
            xy = np.column_stack([lp[:, 0], lp @ across])
            nxt = np.roll(loop, -1)
            on_axis = np.abs(xy[:, 1]) < PLANE_TOL * a
            cell = [(u < ncell and w < ncell) for u, w in zip(loop, nxt)]
            pts2, tri2, splits = mirror_mesh(xy, spec.h_far, np.array(cell))
            ids = list(loop)
            for p in pts2[len(loop):]:
                ids.append(len(points))
                points.append(p[0] * ex + p[1] * across)
            done[name] = [list(t) for t in np.array(ids)[tri2]]
            for k, inner in splits.items():
                u, w = ids[k], ids[(k + 1) % len(loop)]
                inner = [ids[q] for q in inner]
                if on_axis[k] and on_axis[(k + 1) % len(loop)]:
                    axis_x += [float(points[q][0]) for q in inner]
                    self.axis_points += len(inner)
                    for other in done:
                        if other != name:
                            done[other] = split_triangles(done[other], u, w,
                                                          inner)
                else:
                    self.outer_splits += len(inner)
                for oname in outer_tris:
                    outer_tris[oname] = split_triangles(outer_tris[oname],
                                                        u, w, inner)
        allp = np.array(points)
        for name, lst in done.items():
            tris[name] = np.array(lst)
            self.quality[name] = (min_angle(x_vertex[np.array(mirror[name])]),
                                  min_angle(allp[tris[name]]))
        for name, lst in outer_tris.items():
            tris[name] = np.array(lst)
        self.points = np.array(points)
        # normals out of the fluid
        normals = {k: np.array(v) for k, v in _OUTER.items()}
        normals.update({k: v[0] for k, v in MIRROR_FRAMES.items()})
        for name in list(tris):
            if name == "interface":
                continue
            tris[name] = oriented(self.points, tris[name],
                                 np.tile(normals[name], (len(tris[name]), 1)))
        # the interface: towards the cell's vertex opposite each face
        inv = {i: v for v, i in self.old_index.items()}
        opp = np.array([x_vertex[topo.opposite[tuple(sorted(
            inv[int(i)] for i in t))]] for t in tris["interface"]])
        centre = self.points[tris["interface"]].mean(axis=1)
        tris["interface"] = oriented(self.points, tris["interface"],
                                    opp - centre)
        self.triangles = tris

"""Mesh topology shared by the geometries: element lists, edge chains

Pure index bookkeeping (vertex numbers, edges), NGSolve only to list a
mesh's elements.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

#: Reference coordinates of the vertices of NGSolve's tetrahedron and
#: triangle (local vertex i at the i-th point)
TET_VERTICES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0),
                 (0.0, 0.0, 0.0))


TRIG_VERTICES = ((1.0, 0.0), (0.0, 1.0), (0.0, 0.0))

#: Local vertex pairs of a tetrahedron's edges
TET_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def cell_elements(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Numbers of the cell's volume elements and their vertex numbers
    (one row per element), in the mesh's order"""
    import ngsolve as ng
    els, verts = [], []
    for el in mesh.Elements(ng.VOL):
        if el.mat == "cell":
            els.append(el.nr)
            verts.append([v.nr for v in el.vertices])
    return np.array(els, dtype=int), np.array(verts, dtype=int)


def edge_links(edges: Iterable[tuple[int, int]]) -> dict[int, list[int]]:
    """Neighbours of each vertex along `edges` (vertex pairs)"""
    links: dict[int, list[int]] = {}
    for a, b in edges:
        links.setdefault(a, []).append(b)
        links.setdefault(b, []).append(a)
    return links


def chain_ends(links: dict[int, list[int]]) -> list[int]:
    """The vertices with one neighbour (the ends of open chains)"""
    return [v for v, nb in links.items() if len(nb) == 1]


def walk_chain(links: dict[int, list[int]], start: int) -> list[int]:
    """The vertices of one open chain of edges, from its end `start`

    Raises
    ------
    ValueError
        When `links` is not one open chain (a branch, a loop, several
        pieces)
    """
    if len(links.get(start, ())) != 1:
        raise ValueError(f"vertex {start} is not the end of a chain")
    chain, prev = [start], None
    while len(chain) < len(links):
        nxt = [v for v in links[chain[-1]] if v != prev]
        if len(nxt) != 1:
            raise ValueError("the edges are not one open chain")
        prev = chain[-1]
        chain.append(nxt[0])
    return chain


def walk_loop(links: dict[int, list[int]]) -> list[int]:
    """The vertices of one closed loop of edges, from its smallest vertex

    Raises
    ------
    ValueError
        When `links` is not one closed loop
    """
    if any(len(v) != 2 for v in links.values()):
        raise ValueError("the edges are not one closed loop")
    start = min(links)
    loop, prev = [start], None
    while True:
        nxt = [v for v in links[loop[-1]] if v != prev]
        prev = loop[-1]
        if nxt[0] == start:
            break
        loop.append(nxt[0])
    if len(loop) != len(links):
        raise ValueError("the edges form several loops")
    return loop

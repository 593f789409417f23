"""The interface edges' midpoint nodes moved to the middle of their curves
(:mod:`.midpoint_centring`)"""
import itertools

import numpy as np
import pytest

from dclab_hyperlut.solver.core.topology import TET_EDGES
from dclab_hyperlut.solver.square.remesh.midpoint_centring import (
    _p2_edge, centre_midpoints, edge_offsets)


def _cube_tets():
    """Six tetrahedra of the unit cube (Kuhn), positively oriented"""
    pts = np.array([[i, j, k] for i in (0, 1) for j in (0, 1)
                    for k in (0, 1)], dtype=float)
    num = {tuple(p.astype(int)): n for n, p in enumerate(pts)}
    tets = []
    for perm in itertools.permutations(range(3)):
        p = np.zeros(3, dtype=int)
        path = [num[tuple(p)]]
        for axis in perm:
            p[axis] += 1
            path.append(num[tuple(p)])
        tets.append(path)
    tets = np.array(tets)
    vol = np.linalg.det(pts[tets[:, 1:]] - pts[tets[:, :1]])
    tets[vol < 0] = tets[vol < 0][:, [1, 0, 2, 3]]
    return pts, tets


def _nodes(pts, tets):
    nodes = [pts[tets[:, i]] for i in range(4)]
    nodes += [0.5 * (pts[tets[:, i]] + pts[tets[:, j]]) for i, j in TET_EDGES]
    return np.stack(nodes, axis=1)


def _faces(tets):
    count = {}
    for t in tets:
        for k in range(4):
            f = tuple(sorted(np.delete(t, k)))
            count[f] = count.get(f, 0) + 1
    return np.array([f for f, c in count.items() if c == 1])


def test_centre_midpoints_reparametrises_the_curve():
    """The midpoint node moves along its P2 curve to the point over the
    chord's middle; every field is evaluated there; edges off the faces
    are kept"""
    pts, tets = _cube_tets()
    X = _nodes(pts, tets)
    x = X.copy()
    faces = _faces(tets)
    # the cube's edge (0, 1) (z from 0 to 1): its midpoint node slid by
    # 0.15 along it and bent off it by 0.1
    edge = [(k, e) for k, t in enumerate(tets)
            for e, (i, j) in enumerate(TET_EDGES) if {t[i], t[j]} == {0, 1}]
    for k, e in edge:
        x[k, 4 + e] += (0.1, 0.0, 0.15)
    out = centre_midpoints(tets, {"x": x, "X": X}, faces)
    a, b = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    for k, e in edge:
        new = out["x"][k, 4 + e]
        assert new[2] == pytest.approx(0.5, abs=1e-12)
        # on the old curve, at the parameter t* that the stress-free
        # positions (straight: X(t) = t along z) give
        t_star = out["X"][k, 4 + e][2]
        old = _p2_edge(a, b, x[k, 4 + e][None], np.array([t_star]))[0]
        assert np.allclose(new, old, atol=1e-12)
        assert 0.3 < t_star < 0.5
    # the other edges (straight, centred already) and the vertices kept
    others = np.ones(x.shape[:2], dtype=bool)
    for k, e in edge:
        others[k, 4 + e] = False
    assert np.allclose(out["x"][others], x[others], atol=1e-12)
    assert np.allclose(out["X"], np.where(others[..., None], X, out["X"]))
    # the offsets: 0 on the straight edges, the slid one's before
    before = edge_offsets(tets, x, faces)
    after = edge_offsets(tets, out["x"], faces)
    assert before.max() == pytest.approx(np.hypot(0.1, 0.15), rel=1e-12)
    assert after.max() < 0.1 and np.sort(after)[-len(edge) - 1] < 1e-12

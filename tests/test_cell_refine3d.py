"""Edge bisection of the cell's tetrahedra (:mod:`.cell_refine3d`): the
refined P2 fields are the old ones, the mesh stays conforming"""
import itertools

import numpy as np
import pytest

from dclab_hyperlut.solver.cell_refine3d import (TET_EDGES, CellRefinement,
                                                 bent_edges, p2_weights)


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


def _quadratic(p):
    """A quadratic vector field (exactly P2)"""
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.stack([x + 0.3 * y * z, y - 0.2 * x * x, z + 0.5 * x * y],
                    axis=-1)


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


def test_p2_weights_reproduce_quadratics():
    rng = np.random.default_rng(1)
    pts, tets = _cube_tets()
    vals = _quadratic(_nodes(pts, tets))[0]
    bary = rng.dirichlet(np.ones(4), size=20)
    points = bary @ pts[tets[0]]
    assert np.allclose(p2_weights(bary) @ vals, _quadratic(points),
                       atol=1e-13)


def test_bisection_is_exact_and_conforming():
    pts, tets = _cube_tets()
    x = _nodes(pts, tets)
    faces = {"boundary": _faces(tets)}
    ref = CellRefinement(tets, {"x": _quadratic(x), "X": x}, faces,
                         {"p": pts[:, 0], "orig": pts}, len(pts))
    for a, b in [(0, 7), (0, 1), (3, 5)]:
        ref.bisect(a, b)
    tets2, fields, faces2, data = ref.arrays()
    assert len(ref.bisections) >= 3
    # each child's nodes: the refined X is the straight geometry, the
    # refined x the same quadratic of it
    assert np.allclose(fields["x"], _quadratic(fields["X"]), atol=1e-13)
    assert np.allclose(fields["X"][:, :4], data["orig"][tets2], atol=1e-14)
    # P1 vertex data linear along the bisected edges
    assert np.allclose(data["p"], data["orig"][:, 0], atol=1e-14)
    # volume kept, orientation kept, conforming (closed boundary of the
    # same area, each interior face shared by exactly two)
    orig = data["orig"]
    vol = np.linalg.det(orig[tets2[:, 1:]] - orig[tets2[:, :1]]) / 6
    assert np.all(vol > 0)
    assert vol.sum() == pytest.approx(1.0, abs=1e-14)
    assert sorted(map(tuple, np.sort(faces2["boundary"], axis=1))) == sorted(
        map(tuple, _faces(tets2)))


def test_bent_edges_finds_the_bent_one():
    pts, tets = _cube_tets()
    x = _nodes(pts, tets)
    bent = x.copy()
    # the midpoint of the cube's edge (0, 1) pushed off by 0.2 of its
    # length, in every element that holds the edge
    for k, t in enumerate(tets):
        for e, (i, j) in enumerate(TET_EDGES):
            if {t[i], t[j]} == {0, 1}:
                bent[k, 4 + e] += (0.2, 0.0, 0.0)
    assert bent_edges(tets, x, _faces(tets)) == []
    assert bent_edges(tets, bent, _faces(tets), threshold=0.1) == [(0, 1)]


def test_centre_midpoints_reparametrises_the_curve():
    """The midpoint node moves along its P2 curve to the point over the
    chord's middle; every field is evaluated there; edges off the faces
    are kept"""
    from dclab_hyperlut.solver.cell_refine3d import _p2_edge, centre_midpoints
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

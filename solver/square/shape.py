"""The deformed cell's shape in the square channel, as RT-DC sees it

The camera looks along z: the projected contour is the cell's section
through the plane z = 0; the diagonal section gives the rotational volume.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.observables import ShapeObservables, shape_observables
from ..core.topology import TRIG_VERTICES, chain_ends, edge_links, walk_chain
from .model import SquareFSI
from .planes import on_plane


@dataclass
class SquareShape:
    """Shape of a cell in the square channel (:func:`measure`)"""
    #: RT-DC's observables of the projected contour (the outline in the
    #: plane z = 0, the camera looking along z), with the true volume
    shape: ShapeObservables
    #: volume from revolving the projected contour, as RT-DC does [µm³]
    volume_rotational: float
    #: half contour (x, rho) in the diagonal plane y = z, rho the
    #: distance from the axis [µm]
    diagonal: np.ndarray


def deformed_section(model: SquareFSI, direction: tuple[float, float],
                     points: int) -> np.ndarray:
    """Deformed cell contour in the plane of the axis and `direction`

    Parameters
    ----------
    direction
        Unit vector (y, z) of the plane's transverse direction: (1, 0)
        for the mirror plane z = 0, (1, 1)/sqrt 2 for the diagonal
    points
        Points from the rear (x = -r) to the front (x = r)

    Returns
    -------
    contour
        (x, rho) of the deformed points, rho along `direction` [µm]
    """
    if getattr(model, "reference_map", None) is not None:
        # a remeshed model: its mesh is no longer the sphere
        return interface_section(model, direction)
    r = model.scene.radius * (1 - 1e-9)
    theta = np.linspace(np.pi, 0, points)
    cy, cz = direction
    X = np.column_stack([r * np.cos(theta), r * np.sin(theta) * cy,
                         r * np.sin(theta) * cz])
    d = model.gf.components[2]
    pts = model.mesh(X[:, 0], X[:, 1], X[:, 2])
    disp = np.asarray(d(pts)).reshape(-1, 3)
    x = X + disp
    rho = x[:, 1] * cy + x[:, 2] * cz
    return np.column_stack([x[:, 0], rho])


def measure(model: SquareFSI, points: int = 2001) -> SquareShape:
    """RT-DC's observables of the current state of a SquareFSI

    The projected outline of a cell that is convex in each cross-section
    and mirror symmetric in z is its section with the plane z = 0; the
    volume is integrated on the deformed cell.
    """
    import ngsolve as ng
    half = deformed_section(model, (1.0, 0.0), points)
    d = model.gf.components[2]
    jac = ng.Det(ng.Id(3) + ng.Grad(d))
    volume = model.multiplicity * ng.Integrate(
        jac, model.mesh, definedon=model.mesh.Materials("cell"), order=6)
    shape = shape_observables(half, model.scene.radius, volume=volume)
    rotational = shape_observables(half, model.scene.radius).volume
    diag = deformed_section(model, (2**-0.5, 2**-0.5), points)
    return SquareShape(shape=shape, volume_rotational=rotational,
                       diagonal=diag)


#: Samples per interface edge of :func:`interface_section`
SECTION_SAMPLES = 64


def interface_section(model, direction: tuple[float, float]) -> np.ndarray:
    """Current contour of the cell in a mirror plane, from its boundary
    edges in that plane (any mesh, curved or remeshed)

    Parameters
    ----------
    direction
        (1, 0): the plane z = 0; (1, 1)/sqrt 2: the diagonal y = z

    Returns
    -------
    contour
        (x, rho) from the rear (smaller x) to the front axis point,
        rho the distance from the axis along `direction` [µm]
    """
    import ngsolve as ng
    cy, cz = direction
    name = "mirror_z" if abs(cz) < 1e-12 else "mirror_d"
    mesh = model.mesh
    orig = np.array([v.point for v in mesh.vertices])
    onp = on_plane(orig, name, model.spec.half_width)
    t = np.linspace(0.0, 1.0, SECTION_SAMPLES + 1)
    rule = []
    pairs = ((0, 1), (1, 2), (2, 0))
    ref = [np.array(p) for p in TRIG_VERTICES]
    for i, j in pairs:
        rule += [tuple((1 - s) * ref[i] + s * ref[j]) for s in t]
    ir = ng.IntegrationRule(rule, [1.0] * len(rule))
    mp = mesh.MapToAllElements(ir, ng.BND)
    d = model.gf.components[2]
    cur = (np.asarray(ng.CF((ng.x, ng.y, ng.z))(mp))
           + np.asarray(d(mp))).reshape(-1, 3, len(t), 3)
    pieces = {}
    for el in mesh.Elements(ng.BND):
        if el.mat != "interface":
            continue
        vs = [v.nr for v in el.vertices]
        for k, (i, j) in enumerate(pairs):
            if onp[vs[i]] and onp[vs[j]]:
                pieces[(vs[i], vs[j])] = cur[el.nr, k]
    links = edge_links(pieces)
    chain = walk_chain(links, min(chain_ends(links),
                                  key=lambda v: orig[v, 0]))
    out = []
    for a, b in zip(chain[:-1], chain[1:]):
        seg = pieces[(a, b)] if (a, b) in pieces else pieces[(b, a)][::-1]
        out.append(seg if not out else seg[1:])
    pts = np.concatenate(out)
    if pts[0, 0] > pts[-1, 0]:
        pts = pts[::-1]
    rho = pts[:, 1] * cy + pts[:, 2] * cz
    rho[[0, -1]] = 0.0
    return np.column_stack([pts[:, 0], np.clip(rho, 0.0, None)])

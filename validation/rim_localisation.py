"""Whether the seed cell's rear rim localises to the mesh's scale, on the
first mesh (docs/validation-square.md, "The rear rim collapses onto one element
edge")

A crease (Hong, Zhao and Suo 2009) is a non-linear surface instability
with no linear precursor: the surface's compression and curvature
concentrate into a fold whose width is set by the discretisation, not by
the flow. A smooth, resolved rim keeps its width as the mesh is refined.

Steps the seed cell (r = 7.82 um, default scene, square channel) from
the stiff start through the given moduli on its first mesh (no
remeshing) and prints, per modulus, along the cell's outline in the
camera's plane (z = 0, material points at 0.999 r, polar angle 60-178
degrees from the flow direction):

- the smallest meridional stretch and its polar angle;
- the compressed zone's width: the polar angles where the meridional
  compression 1 - lambda exceeds half its peak [deg], and the same in
  units of the cell's surface element size (arc length over h);
- the outline's most concave curvature kappa (times r: +1 on the sphere)
  and the arc length of the concave part [um];
- the largest kink: the jump of the outline's tangent across an element
  edge [deg] (the P2 outline is continuous, its tangent is not; a
  resolved smooth surface's kinks shrink with h, a crease's corner
  does not).

Run it at two or more cell sizes (``--resolution``, ``--cell``) and
compare the rows of the same modulus: a width that shrinks with h, and
a curvature that grows as 1/h, is localisation.

``--surface-tension G`` [mN/m] adds a uniform tension of the cell's
surface (a cortex, not in the solver's model), which penalises the
kink's extra surface.

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/rim_localisation.py \\
        --resolution medium --emoduli 5 3 2.2 1.8 1.6 1.5 1.4
"""
from __future__ import annotations

import numpy as np
from rim_stretch import first_mesh_states

from dclab_hyperlut.solver.square.surface_stretch import material_points

#: Polar angles of the outline's material points [degrees]
POLAR = np.linspace(60, 178, 1181)
DEPTH = 0.999


def outline(model, polar=POLAR, depth=DEPTH):
    """Material points on the meridian z = 0 of the first mesh's cell

    Returns
    -------
    theta
        Polar angles [rad]
    position
        Deformed positions (N, 2) in the plane z = 0 [um]
    stretch
        Meridional stretch at the points
    """
    import ngsolve as ng
    if model.reference_map is not None:
        raise ValueError("the first mesh only (the mesh is the sphere)")
    th, _, normal, mp = material_points(model, polar, [0.0], depth)
    X = depth * model.scene.radius * normal
    d = model.gf.components[2]
    disp = np.asarray(d(mp)).reshape(-1, 3)
    F = np.asarray((ng.Id(3) + ng.Grad(d))(mp)).reshape(-1, 3, 3)
    merid = np.column_stack([-np.sin(th), np.cos(th), np.zeros_like(th)])
    stretch = np.linalg.norm(np.einsum("kij,kj->ki", F, merid), axis=1)
    return th, (X + disp)[:, :2], stretch


def curvature(position: np.ndarray) -> np.ndarray:
    """Signed curvature [1/um] of a plane curve (N, 2), positive where it
    bends as the outline of a convex body traversed from front to rear
    at y > 0"""
    x, y = position[:, 0], position[:, 1]
    dx, dy = np.gradient(x), np.gradient(y)
    ddx, ddy = np.gradient(dx), np.gradient(dy)
    # the outline runs from +x to -x over y > 0: counter-clockwise
    return (dx * ddy - dy * ddx) / (dx**2 + dy**2)**1.5


def largest_kink(position: np.ndarray, span: int = 2
                 ) -> tuple[int, float]:
    """Index and size [deg] of the largest turn of the tangent over
    2 `span` samples, less the turn of the samples around it (the smooth
    part)"""
    t = np.diff(position, axis=0)
    phi = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    turn = np.abs(phi[2 * span:] - phi[:-2 * span])
    smooth = np.median(turn)
    k = int(np.argmax(turn))
    return k + span, float(np.degrees(turn[k] - smooth))


def rim_measures(model) -> dict:
    """The rim's stretch, width and curvature on the camera's outline"""
    th, pos, stretch = outline(model)
    k = int(np.argmin(stretch))
    comp = 1 - stretch
    above = comp > comp[k] / 2
    # the connected run of `above` that holds the peak
    lo = k
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = k
    while hi < len(th) - 1 and above[hi + 1]:
        hi += 1
    width = np.degrees(th[hi] - th[lo])
    seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    arc = float(seg[lo:hi].sum())
    kappa = curvature(pos)
    inner = slice(5, len(th) - 5)  # np.gradient's one-sided ends
    kin = kappa[inner]
    j = int(np.argmin(kin))
    concave = kin < 0
    concave_arc = float(seg[inner][concave].sum())  # both N - 10 long
    ik, kink = largest_kink(pos)
    return dict(stretch=float(stretch[k]), polar=float(np.degrees(th[k])),
                kink=kink, kink_polar=float(np.degrees(th[ik])),
                width=float(width), arc=arc,
                kappa_r=float(kin[j] * model.scene.radius),
                kappa_polar=float(np.degrees(th[inner][j])),
                concave_arc=concave_arc)


def main() -> None:
    from dclab_hyperlut.solver.square.shape import measure
    states = first_mesh_states(__doc__.splitlines()[0], [5, 3, 2.2, 1.8],
                               surface_tension=True)
    print("| E [kPa] | D | smallest meridional stretch | polar [deg] | "
          "half-peak width [deg] | width / h | most concave kappa r | "
          "its polar [deg] | concave arc [um] | largest kink [deg] | "
          "its polar [deg] | min fluid J |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for emod, model in states:
        m = rim_measures(model)
        h = model.spec.h_rim or model.spec.h_cell  # at the rim
        print(f"| {emod:g} | {measure(model).shape.deform:.4f} | "
              f"{m['stretch']:.3f} | {m['polar']:.1f} | {m['width']:.1f} | "
              f"{m['arc'] / h:.2f} | {m['kappa_r']:+.2f} | "
              f"{m['kappa_polar']:.1f} | {m['concave_arc']:.2f} | "
              f"{m['kink']:.2f} | {m['kink_polar']:.1f} | "
              f"{model.min_jacobian():.2f} |", flush=True)


if __name__ == "__main__":
    main()

"""Remeshing in the current configuration, the stress-free state carried

The ALE fluid mesh of :mod:`.model` degenerates behind the shoulder of a
strongly deformed cell. :func:`remesh` builds a fresh mesh of the current
configuration (the deformed cell and the fluid around it) and carries the
solid's stress-free state over as a *reference map* ``X(x)``: the
position in the undeformed sphere of every point of the new mesh. The
solid's deformation gradient is then ``F = (I + grad d) F0`` with
``F0 = (grad X)^-1`` (see :class:`.model.AxisymmetricFSI`).

``X(x)`` is sampled forward on the old cell (``x = y + d(y)``,
``X = X_old(y)`` at integration points and on the interface, mirrored at
the axis), interpolated piecewise linearly on a fine grid over the cell,
extrapolated linearly a few grid layers outside, and projected onto P2 on
the new cell alone, with ``X_r = 0`` on the axis. The flow is carried
over through the inverse mesh motion, the solid pressure at the new
cell's vertices; :func:`settle` then removes the transfer residual by a
homotopy (see docs/solver-continuation.md).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import (CloughTocher2DInterpolator, CubicSpline,
                               LinearNDInterpolator, NearestNDInterpolator)

#: Points along the contour that define the new interface curve
CONTOUR_SAMPLES = 401

#: Voxels of the reference-map grid per cell radius
VOXELS_PER_RADIUS = 160

#: Newton iterations of the inverse mesh motion
INVERSE_ITERATIONS = 20

#: First step and smallest step of the homotopy that removes the
#: transfer error after remeshing (fractions of the transfer residual)
SETTLE_FIRST_STEP = 0.3
SETTLE_MIN_STEP = 0.02

#: Largest number of homotopy steps (tried, failed or not) of one settling
SETTLE_MAX_STEPS = 12

#: Order of the integration rule whose points sample the cell
SAMPLE_ORDER = 12

#: Interpolant of the reference map between the samples of the old cell
#: (piecewise cubic C1: its gradient, the solid's deformation, is
#: continuous)
INTERPOLATOR = CloughTocher2DInterpolator

#: Layers of voxels outside the cell filled by extrapolation
EXTRAPOLATION_LAYERS = 3


def interface_reference_points(model, t: np.ndarray) -> np.ndarray:
    """Points (z, r) of the model's mesh interface at curve parameters t
    """
    if model.interface is None:
        r = model.scene.radius
        theta = np.pi * np.asarray(t)
        pts = np.column_stack([-r * np.cos(theta), r * np.sin(theta)])
    else:
        pts = np.asarray(model.interface(np.asarray(t, dtype=float)))
    pts[:, 1] = np.clip(pts[:, 1], 0, None)
    return pts


#: Relative moves towards the cell's centre (negative: away from it)
#: tried in turn for a contour point that netgen's point search misses.
#: Measured: it missed one point 0.006 um from an interface vertex of a
#: remeshed r = 9.61 um cell (coarse, E = 0.951 kPa), at 1e-9 to 1e-3 of
#: its distance inside and to 1e-5 outside; the displacement is
#: continuous across the interface, so either side serves
CONTOUR_NUDGES = (1e-9, -1e-9, 1e-6, -1e-6, 1e-4, -1e-4, 1e-3, -1e-3)


def evaluate(cf, mesh, points: np.ndarray) -> np.ndarray:
    """Values of a (vector) coefficient at points (N, 2) of `mesh`"""
    mp = mesh(points[:, 0].copy(), points[:, 1].copy())
    vals = np.asarray(cf(mp))
    return vals.reshape(len(points), -1)


def located(mesh, points: np.ndarray) -> np.ndarray:
    """Which points (N, 2) netgen's point search finds in `mesh`"""
    mp = np.asarray(mesh(points[:, 0].copy(), points[:, 1].copy()))
    return mp["nr"] >= 0


def towards_centre(points: np.ndarray, fraction: float,
                   outline: np.ndarray | None = None) -> np.ndarray:
    """Points moved towards the centre of a cell outline by `fraction` of
    their distance to it (negative: away from it)

    The centre is the mean of `outline` (default: `points`), put on the
    axis.
    """
    centre = (points if outline is None else outline).mean(axis=0)
    centre[1] = 0.0
    return centre + (points - centre) * (1 - fraction)


def first_accepted(points: np.ndarray, fractions, accept,
                   outline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point moved towards the centre of `outline` by the first of
    `fractions` (:func:`towards_centre`) at which `accept` takes it

    Parameters
    ----------
    accept
        A function of moved points (M, 2) that returns which to take

    Returns
    -------
    probe, found
        The moved points (a point never taken keeps its place) and which
        points were taken
    """
    probe = points.copy()
    todo = np.ones(len(points), dtype=bool)
    for fraction in fractions:
        moved = towards_centre(points[todo], fraction, outline=outline)
        ok = accept(moved)
        idx = np.flatnonzero(todo)[ok]
        probe[idx] = moved[ok]
        todo[idx] = False
        if not todo.any():
            break
    return probe, ~todo


def deformed_contour(model, t: np.ndarray) -> np.ndarray:
    """Current contour (z, r) at the interface parameters t"""
    ref = interface_reference_points(model, t)
    # a hair inside the cell: a point of a remeshed interface's spline can
    # lie just outside the curved (order 3) mesh boundary ("not in mesh");
    # where the search misses it there, a little further in or out
    probe, found = first_accepted(ref, CONTOUR_NUDGES,
                                  lambda x: located(model.mesh, x), ref)
    todo = ~found
    if todo.any():
        raise RuntimeError(f"{todo.sum()} contour points are not found in "
                           f"the mesh, first at {ref[todo][0]} um")
    disp = evaluate(model.gf.components[2], model.mesh, probe)
    cur = ref + disp
    cur[np.isin(t, (0.0, 1.0)), 1] = 0.0  # the axis points stay on it
    return cur


def inverse_motion(model, x: np.ndarray) -> np.ndarray:
    """Points y of the model's mesh with ``y + d(y) = x`` (Newton)

    The fluid part of the mesh motion is strongly sheared near a
    deformed cell (gradients above 1), so a fixed-point iteration does
    not converge there; Newton's method does wherever the motion is
    invertible.
    """
    import ngsolve as ng
    d = model.gf.components[2]
    grad = ng.Grad(d)
    rc = model.scene.channel_radius
    lo, hi = [-model.spec.half_length, 0], [model.spec.half_length, rc]
    y = x.copy()
    for _ in range(INVERSE_ITERATIONS):
        yc = np.clip(y, lo, hi)
        res = yc + evaluate(d, model.mesh, yc) - x
        if np.max(np.abs(res)) < 1e-10 * rc:
            return yc
        g = evaluate(grad, model.mesh, yc).reshape(-1, 2, 2)
        jac = g + np.eye(2)
        y = yc - np.linalg.solve(jac, res[..., None])[..., 0]
    return np.clip(y, lo, hi)


def cell_samples(model) -> dict[str, np.ndarray]:
    """The cell's state at many points of its elements and interface

    Returns
    -------
    samples
        ``x`` current positions (N, 2) [µm], ``X`` positions in the
        stress-free sphere (N, 2) [µm], ``ps`` solid pressure (N,) [Pa]
        (interior points only, NaN on the interface), ``boundary`` (N,)
        True for the interface points; each point twice, mirrored at
        the axis
    """
    import ngsolve as ng
    mesh = model.mesh
    d = model.gf.components[2]
    ref = model.reference_map
    out = []
    for vb, rule, regions, names in (
            (ng.VOL, ng.IntegrationRule(ng.TRIG, SAMPLE_ORDER),
             mesh.GetMaterials(), "cell"),
            (ng.BND, ng.IntegrationRule(ng.SEGM, SAMPLE_ORDER),
             mesh.GetBoundaries(), "interface")):
        mp = mesh.MapToAllElements(rule, vb)
        mask = np.asarray(ng.CF([1.0 if m == names else 0.0
                                 for m in regions])(mp)).ravel() > 0.5
        y = np.column_stack([np.asarray(ng.x(mp)).ravel(),
                             np.asarray(ng.y(mp)).ravel()])[mask]
        disp = np.asarray(d(mp)).reshape(-1, 2)[mask]
        X = (np.asarray(ref(mp)).reshape(-1, 2)[mask] if ref is not None
             else y)
        if vb == ng.VOL:
            ps = np.asarray(model.gf.components[3](mp)).ravel()[mask]
        else:
            ps = np.full(len(y), np.nan)
        out.append({"x": y + disp, "X": X, "ps": ps,
                    "boundary": np.full(len(y), vb == ng.BND)})
    # mirrored at the axis (z, r) -> (z, -r): the map is odd in r, so that
    # interpolation between the samples covers the axis
    mirror = {"x": [1, -1], "X": [1, -1]}
    out += [{k: (v * mirror[k] if k in mirror else v) for k, v in o.items()}
            for o in out]
    return {k: np.concatenate([o[k] for o in out]) for k in out[0]}


def extrapolate_outward(values: np.ndarray, inside: np.ndarray,
                        layers: int = EXTRAPOLATION_LAYERS) -> np.ndarray:
    """Fill grid points outside a region by linear extrapolation

    Parameters
    ----------
    values
        Field on a grid, shape (ny, nx, k)
    inside
        Boolean mask (ny, nx) of the points whose values are valid
    layers
        Number of layers of outside points to fill

    Returns
    -------
    filled
        Copy of `values`; each filled point is the mean over its valid
        grid neighbours n of ``2 v[n] - v[n2]`` (n2 the next point beyond
        n in the same direction, when valid; else ``v[n]``)
    """
    vals = values.copy()
    valid = inside.copy()
    for _ in range(layers):
        acc = np.zeros_like(vals)
        cnt = np.zeros(valid.shape)
        for axis in (0, 1):
            for step in (1, -1):
                n1 = np.roll(valid, step, axis=axis)
                n2 = np.roll(valid, 2 * step, axis=axis)
                v1 = np.roll(vals, step, axis=axis)
                v2 = np.roll(vals, 2 * step, axis=axis)
                # no wrap-around at the grid edges
                edge = [slice(None)] * 2
                edge[axis] = slice(0, 2) if step > 0 else slice(-2, None)
                n1 = n1.copy()
                n1[tuple(edge)] = False
                use = ~valid & n1
                lin = use & n2
                acc[lin] += 2 * v1[lin] - v2[lin]
                acc[use & ~n2] += v1[use & ~n2]
                cnt[use] += 1
        new = cnt > 0
        vals[new] = acc[new] / cnt[new][:, None]
        valid = valid | new
    return vals


def cell_vertices(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Numbers and coordinates (N, 2) of the vertices of the cell"""
    import ngsolve as ng
    cell = mesh.Materials("cell").Mask()
    nrs = sorted({v.nr for el in mesh.Elements(ng.VOL)
                  if cell[el.index] for v in el.vertices})
    pts = np.array([mesh.vertices[n].point for n in nrs])
    return np.array(nrs, dtype=int), pts


def remesh(model):
    """A new model on a mesh of the current configuration of `model`

    Returns
    -------
    new_model
        Same scene and mesh sizes; its displacement is zero, its
        reference map carries the stress-free sphere; flow unknowns are
        reset (Newton restarts from the current shape)
    """
    import ngsolve as ng

    from .model import AxisymmetricFSI
    t = np.linspace(0, 1, CONTOUR_SAMPLES)
    contour = deformed_contour(model, t)
    interface = CubicSpline(t, contour, axis=0)

    # reference map on a grid over the deformed cell (plus a margin)
    r0 = model.scene.radius
    margin = 0.15 * r0
    zmin, zmax = contour[:, 0].min() - margin, contour[:, 0].max() + margin
    rmax = min(contour[:, 1].max() + margin, model.scene.channel_radius)
    h = r0 / VOXELS_PER_RADIUS
    nz = int(np.ceil((zmax - zmin) / h)) + 1
    nr = int(np.ceil(rmax / h)) + 1
    Z, Rg = np.meshgrid(np.linspace(zmin, zmax, nz), np.linspace(0, rmax, nr))
    x = np.column_stack([Z.ravel(), Rg.ravel()])  # z fastest
    # the forward map of the cell alone, interpolated on the grid: no
    # inversion, and no kink where the sheared fluid mesh motion meets the
    # cell; grid points off the cell get it extrapolated linearly, so that
    # the grid field is smooth where the new interface cuts it
    samples = cell_samples(model)
    X = INTERPOLATOR(samples["x"], samples["X"])(x)
    inside = np.all(np.isfinite(X), axis=1)
    X = extrapolate_outward(X.reshape(nr, nz, 2), inside.reshape(nr, nz))
    X = np.where(np.isfinite(X), X, 0.0)
    vz, vr = (ng.VoxelCoefficient((zmin, 0), (zmax, rmax), X[..., k],
                                  linear=True)
              for k in range(2))

    def reference_map(mesh):
        gf = ng.GridFunction(ng.VectorH1(mesh, order=2))
        # on the cell alone: the projection averages the interface
        # degrees of freedom over the elements it is done on
        gf.Set(ng.CF((vz, vr)), bonus_intorder=4,
               definedon=mesh.Materials("cell"))
        # X_r = 0 exactly on the axis, where the hoop stretch R / X_r is
        # 0 / 0: the r-component's axis dofs (the second half of the
        # VectorH1 numbering) are zeroed
        half = gf.space.ndof // 2
        dofs = sorted({d for el in gf.space.Elements(ng.BND)
                       if el.mat == "axis" for d in el.dofs if d >= half})
        gf.vec.FV().NumPy()[dofs] = 0.0
        return gf

    new = AxisymmetricFSI(model.scene, spec=model.spec, interface=interface,
                          reference_map=reference_map)
    new._mu.Set(model._mu.Get())
    new._power.Set(model._power.Get())
    transfer_state(model, new, samples)
    if new.director is not None:  # the director follows the state
        new.set_director()
    # the flow around the new (fixed) shape first, then everything, by a
    # homotopy from the transferred state: the transfer error R0 of the
    # residual is removed in steps, R(x) = (1 - s) R0 for s -> 1
    new.solve_flow()
    settle(new)
    return new


def settle(model, first: float = SETTLE_FIRST_STEP) -> None:
    """Newton homotopy from the current state to the solution

    The residual R0 of the transferred state is removed in steps,
    ``R(x) = (1 - s) R0`` for s from 0 to 1; a step that fails is retried
    at half its length, a step that succeeds lets the next one grow.

    Raises
    ------
    SolverError
        When the step falls below :data:`SETTLE_MIN_STEP` or s = 1 is not
        reached in :data:`SETTLE_MAX_STEPS` steps (the caller keeps the
        old mesh)
    """
    from ..core.newton import SolverError
    vec = model.gf.vec
    r0 = vec.CreateVector()
    model.a.Apply(vec, r0)
    shift = vec.CreateVector()
    done, step = 0.0, first
    for _ in range(SETTLE_MAX_STEPS):
        if done >= 1.0:
            return
        s = min(1.0, done + step)
        shift.data = (1 - s) * r0
        saved = vec.FV().NumPy().copy()
        rep = model.newton(maxit=15, shift=shift if s < 1 else None,
                           patience=6)
        if rep.converged:
            done = s
            step = min(2 * step, 0.5)
            continue
        vec.FV().NumPy()[:] = saved
        step /= 2
        if step < SETTLE_MIN_STEP:
            raise SolverError(f"settling after remeshing failed at "
                              f"s = {s:g}: {rep.reason}")
    if done < 1.0:
        raise SolverError(f"settling after remeshing did not reach s = 1 "
                          f"in {SETTLE_MAX_STEPS} steps (s = {done:g})")


def transfer_state(old, new, samples: dict | None = None) -> None:
    """Initial guess on `new` from the state of `old` (same physics)

    The flow by :func:`transfer_flow`, the solid pressure from `samples`
    (those of :func:`cell_samples` of `old`, computed when not given);
    the displacement of `new` starts at zero.
    """
    import ngsolve as ng
    transfer_flow(old, new)
    # the solid pressure nodally (and, for a discontinuous pressure, the
    # linear function through the nodal values on each element): a voxel
    # field would mix it with the zero outside the cell at the interface,
    # where it balances the fluid pressure, and the first Newton step
    # would diverge
    vert, pts = cell_vertices(new.mesh)
    if samples is None:
        samples = cell_samples(old)
    inner = ~samples["boundary"]
    lin = LinearNDInterpolator(samples["x"][inner], samples["ps"][inner])
    near = NearestNDInterpolator(samples["x"][inner], samples["ps"][inner])
    val = lin(pts)
    val = np.where(np.isfinite(val), val, near(pts))
    ps = new.gf.components[3]
    if isinstance(ps.space, ng.H1):
        ps.vec.FV().NumPy()[vert] = val
    else:
        nodal = ng.GridFunction(ng.H1(new.mesh, order=1, definedon="cell"))
        nodal.vec.FV().NumPy()[vert] = val
        ps.Set(nodal, definedon=new.mesh.Materials("cell"))


def transfer_flow(old, new) -> None:
    """The flow of `old` as initial guess on `new` (same physics)

    Velocity, fluid pressure and cell speed are sampled in the current
    configuration (through the inverse mesh motion of `old`) on a grid
    over the channel; Dirichlet values are set again afterwards.
    """
    import ngsolve as ng
    sp = old.spec
    h = min(0.25, sp.h_cell / 2)
    L, rc = sp.half_length, sp.channel_radius
    nz = int(np.ceil(2 * L / h)) + 1
    nr = int(np.ceil(rc / h)) + 1
    Z, Rg = np.meshgrid(np.linspace(-L, L, nz), np.linspace(0, rc, nr))
    x = np.column_stack([Z.ravel(), Rg.ravel()])
    y = inverse_motion(old, x)
    comp = old.gf.components
    speed = old.gf.components[4].vec[0]
    # the total velocity (the unknown is the part without U * lift)
    fields = {"u": evaluate(comp[0] + speed * old.lift, old.mesh, y),
              "p": evaluate(comp[1], old.mesh, y)}
    # grid points in the old cell: the fluid fields are zero there, which
    # a voxel field would blend into the fluid next to the new interface;
    # the velocity there is the cell's (U e_z, the interface velocity),
    # the pressure is extrapolated from the fluid
    in_cell = evaluate(ng.CF([1.0 if m == "cell" else 0.0
                              for m in old.mesh.GetMaterials()]),
                       old.mesh, y)[:, 0] > 0.5
    fields["u"][in_cell] = (speed, 0.0)
    p_grid = extrapolate_outward(fields["p"].reshape(nr, nz, 1),
                                 ~in_cell.reshape(nr, nz),
                                 layers=EXTRAPOLATION_LAYERS + 2)
    fields["p"] = p_grid.reshape(-1, 1)

    def voxel(values):
        return ng.VoxelCoefficient((-L, 0), (L, rc), values.reshape(nr, nz),
                                   linear=True)
    u = fields["u"]
    new.gf.components[0].Set(ng.CF((voxel(u[:, 0]), voxel(u[:, 1])))
                             - speed * new.lift)
    new.gf.components[1].Set(voxel(fields["p"][:, 0]))
    new.gf.components[4].vec[0] = speed
    # Dirichlet values: zero on the interface and the walls, the inflow
    zero = ng.CF((0, 0))
    for bnd in ("interface", "wall"):
        new.gf.components[0].Set(zero, definedon=new.mesh.Boundaries(bnd))
    new.set_inflow()

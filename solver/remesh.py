"""Remeshing in the current configuration, the stress-free state carried

The ALE fluid mesh of :mod:`.axisym` degenerates behind the shoulder of a
strongly deformed cell. :func:`remesh` builds a fresh mesh of the current
configuration (the deformed cell and the fluid around it) and carries the
solid's stress-free state over as a *reference map* ``X(x)``: the
position in the undeformed sphere of every point of the new mesh. The
solid's deformation gradient is then ``F = (I + grad d) F0`` with
``F0 = (grad X)^-1`` (see :class:`.axisym.AxisymmetricFSI`).

``X(x)`` is found by inverting the old mesh motion ``y + d(y) = x`` with
Newton's method at the nodes of a fine grid over the cell, composed with
the old reference map, and set on the new mesh from that grid (bilinear
voxel interpolation, then an element-wise projection onto P2). Known
defect: the grid smears the kink of the mesh motion at the interface
into the cell's boundary elements (see docs/solver.md).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

#: Points along the contour that define the new interface curve
CONTOUR_SAMPLES = 401

#: Voxels of the reference-map grid per cell radius
VOXELS_PER_RADIUS = 160

#: Newton iterations of the inverse mesh motion
INVERSE_ITERATIONS = 20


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


def evaluate(cf, mesh, points: np.ndarray) -> np.ndarray:
    """Values of a (vector) coefficient at points (N, 2) of `mesh`"""
    mp = mesh(points[:, 0].copy(), points[:, 1].copy())
    vals = np.asarray(cf(mp))
    return vals.reshape(len(points), -1)


def deformed_contour(model, t: np.ndarray) -> np.ndarray:
    """Current contour (z, r) at the interface parameters t"""
    ref = interface_reference_points(model, t)
    disp = evaluate(model.gf.components[2], model.mesh, ref)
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
    from .axisym import AxisymmetricFSI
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
    y = inverse_motion(model, x)
    X = (evaluate(model.reference_map, model.mesh, y)
         if model.reference_map is not None else y)
    vz, vr = (ng.VoxelCoefficient((zmin, 0), (zmax, rmax),
                                  X[:, k].reshape(nr, nz), linear=True)
              for k in range(2))

    def reference_map(mesh):
        gf = ng.GridFunction(ng.VectorH1(mesh, order=2))
        gf.Set(ng.CF((vz, vr)), bonus_intorder=4)
        return gf

    new = AxisymmetricFSI(model.scene, spec=model.spec, interface=interface,
                          reference_map=reference_map)
    new._mu.Set(model._mu.Get())
    new._power.Set(model._power.Get())
    transfer_state(model, new)
    # the flow around the new (fixed) shape first, then everything
    new.newton(maxit=30, freedofs=new.flow_dofs())
    return new


def transfer_state(old, new) -> None:
    """Initial guess on `new` from the state of `old` (same physics)

    Velocity, pressures and cell speed are sampled in the current
    configuration (through the inverse mesh motion of `old`) on a grid
    over the channel; the displacement of `new` starts at zero. Dirichlet
    values are set again afterwards.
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
              "p": evaluate(comp[1], old.mesh, y),
              "ps": evaluate(comp[3], old.mesh, y)}

    def voxel(values):
        return ng.VoxelCoefficient((-L, 0), (L, rc), values.reshape(nr, nz),
                                   linear=True)
    u = fields["u"]
    new.gf.components[0].Set(ng.CF((voxel(u[:, 0]), voxel(u[:, 1])))
                             - speed * new.lift)
    new.gf.components[1].Set(voxel(fields["p"][:, 0]))
    new.gf.components[3].Set(voxel(fields["ps"][:, 0]))
    new.gf.components[4].vec[0] = old.gf.components[4].vec[0]
    # Dirichlet values: zero on the interface and the walls, the inflow
    zero = ng.CF((0, 0))
    for bnd in ("interface", "wall"):
        new.gf.components[0].Set(zero, definedon=new.mesh.Boundaries(bnd))
    new.set_inflow()

"""The softest direction of the seed cell's steady problem on its first
mesh, and where it lives (docs/square.md, "The rear rim")

Steps the seed cell (square channel, default scene) through the given
moduli on its first mesh, as ``rim_stretch.py`` does, and at each
converged state runs inverse iteration on the coupled Jacobian (one
factorisation, then back substitutions): the eigenvalue of smallest
modulus, relative to the stiff start's, and where its eigenvector's
displacement is largest on the cell's surface (polar angle from the flow
direction and azimuth), with the share of that displacement within 15
degrees of polar angle of that place.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/rim_mode.py \\
        --resolution coarse --emoduli 5 3 2.2 2 1.8
"""
from __future__ import annotations

import numpy as np

from rim_stretch import AZIMUTH, POLAR, first_mesh_states, material_points

#: Inverse iterations per state
ITERATIONS = 40


def softest_mode(model, iterations: int = ITERATIONS, seed: int = 0):
    """Eigenvalue of smallest modulus of the coupled Jacobian at the
    current state, by inverse iteration, and its eigenvector (a vector
    of the model's space)"""
    from dclab_hyperlut.solver.core.linear_algebra import (
        bit_mask, sparse_inverse)
    vec = model.gf.vec
    model.a.AssembleLinearization(vec)
    free = model.free_dofs()
    inv = sparse_inverse(model.a.mat, free, model.inverses)
    mask = bit_mask(free)
    x = vec.CreateVector()
    y = vec.CreateVector()
    rng = np.random.default_rng(seed)
    arr = np.where(mask, rng.standard_normal(len(vec)), 0.0)
    x.FV().NumPy()[:] = arr / np.linalg.norm(arr)
    value = np.nan
    for _ in range(iterations):
        y.data = inv * x
        a = y.FV().NumPy()
        a[~mask] = 0.0
        # Rayleigh quotient of the inverse: x . J^-1 x
        value = 1.0 / float(np.dot(x.FV().NumPy(), a))
        x.FV().NumPy()[:] = a / np.linalg.norm(a)
    return value, x


def mode_on_surface(model, mode, polar=POLAR, azimuth=AZIMUTH):
    """The mode's displacement magnitude at material points just inside
    the sphere: (polar, azimuth [degrees], magnitude), flattened"""
    import ngsolve as ng
    gf = ng.GridFunction(model.X)
    gf.vec.data = mode
    th, az, _, mp = material_points(model, polar, azimuth)
    d = np.asarray(gf.components[2](mp)).reshape(-1, 3)
    return np.degrees(th), np.degrees(az), np.linalg.norm(d, axis=1)


def main() -> None:
    from dclab_hyperlut.solver.square.shape import measure
    states = first_mesh_states(__doc__.splitlines()[0],
                               [5, 3, 2.5, 2.2, 2, 1.8, 1.7])
    print("| E [kPa] | D | smallest eigenvalue / first | mode's largest "
          "displacement: polar [deg] | azimuth [deg] | share within 15 "
          "deg |")
    print("|---|---|---|---|---|---|")
    first = None
    for emod, model in states:
        value, mode = softest_mode(model)
        first = first or value
        polar, az, mag = mode_on_surface(model, mode)
        k = int(np.argmax(mag))
        near = np.abs(polar - polar[k]) <= 15
        share = float(np.sum(mag[near]**2) / np.sum(mag**2))
        print(f"| {emod:g} | {measure(model).shape.deform:.4f} | "
              f"{value / first:.3g} | {polar[k]:.0f} | {az[k]:.0f} | "
              f"{share:.2f} |", flush=True)


if __name__ == "__main__":
    main()

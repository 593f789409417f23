"""The sign of the coupled Jacobian's determinant along the seed cell's
path on its first mesh (docs/square.md, "The soft end")

A real eigenvalue of the steady problem's Jacobian that crosses zero
(a limit point or a bifurcation of the steady branch) flips the sign of
its determinant; nothing else does, and a positive scaling of rows or
columns does not change it. At each converged state of the seed cell
(square channel, default scene, stepped through the moduli on its
first mesh, as ``rim_stretch.py`` does) this factorises the Jacobian on
the free degrees of freedom with SuperLU (scipy) and prints the sign
and log10 |det| (the latter only up to the row scaling, so only its
changes mean anything), and the real eigenvalues nearest zero by
shift-invert Arnoldi, relative to the first state's nearest, with the
smallest Jacobian of the fluid mesh's motion (an element that inverts
flips the sign too).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/jacobian_sign.py \\
        --resolution coarse --emoduli 5 3 2.5 2.2 2 1.9 1.8 1.7
"""
from __future__ import annotations

import numpy as np

from rim_stretch import first_mesh_states


def permutation_parity(perm: np.ndarray) -> int:
    """+1 for an even permutation, -1 for an odd one"""
    seen = np.zeros(len(perm), dtype=bool)
    sign = 1
    for start in range(len(perm)):
        if seen[start]:
            continue
        length, i = 0, start
        while not seen[i]:
            seen[i] = True
            i = perm[i]
            length += 1
        if length % 2 == 0:
            sign = -sign
    return sign


def free_mask(model) -> np.ndarray:
    """The model's free dofs as a boolean array"""
    from dclab_hyperlut.solver.core.linear_algebra import bit_mask
    return bit_mask(model.free_dofs())


def free_jacobian(model):
    """The coupled Jacobian at the current state on the free dofs, as a
    scipy CSC matrix"""
    import scipy.sparse as sp
    model.a.AssembleLinearization(model.gf.vec)
    rows, cols, vals = model.a.mat.COO()
    n = model.a.mat.height
    mat = sp.csr_matrix((np.asarray(vals), (np.asarray(rows),
                                             np.asarray(cols))), shape=(n, n))
    free = free_mask(model)
    return mat[free][:, free].tocsc()


def determinant_sign(mat) -> tuple[int, float]:
    """sign(det) and log10 |det| of a sparse matrix (SuperLU)"""
    from scipy.sparse.linalg import splu
    lu = splu(mat, permc_spec="COLAMD")
    diag = lu.U.diagonal()
    sign = int(np.prod(np.sign(diag)))
    sign *= permutation_parity(lu.perm_r) * permutation_parity(lu.perm_c)
    return sign, float(np.sum(np.log10(np.abs(diag))))


def nearest_eigenvalues(mat, k: int = 4):
    """The k eigenvalues nearest zero (shift-invert Arnoldi), nearest
    first, and their eigenvectors (columns)"""
    from scipy.sparse.linalg import eigs
    vals, vecs = eigs(mat, k=k, sigma=0.0, which="LM")
    order = np.argsort(np.abs(vals))
    return vals[order], vecs[:, order]


def where_on_surface(model, free: np.ndarray, vec: np.ndarray) -> str:
    """Polar angle and azimuth [degrees] where an eigenvector's cell
    displacement is largest on the surface, and its share within 15
    degrees of polar angle of there"""
    from rim_mode import mode_on_surface
    mode = model.gf.vec.CreateVector()
    full = np.zeros(len(mode))
    full[free] = np.real(vec)
    mode.FV().NumPy()[:] = full
    polar, az, mag = mode_on_surface(model, mode)
    k = int(np.argmax(mag))
    near = np.abs(polar - polar[k]) <= 15
    share = float(np.sum(mag[near]**2) / np.sum(mag**2))
    return f"{polar[k]:.0f} / {az[k]:.0f} ({share:.2f})"


def main() -> None:
    from dclab_hyperlut.solver.square.shape import measure
    states = first_mesh_states(__doc__.splitlines()[0],
                               [5, 3, 2.5, 2.2, 2, 1.9, 1.8, 1.7])
    print("| E [kPa] | D | smallest fluid J | sign det J | log10 abs det J "
          "- first | eigenvalues nearest 0, relative to the first state's "
          "nearest | nearest's mode on the cell: polar / azimuth [deg] "
          "(share within 15 deg) |")
    print("|---|---|---|---|---|---|---|")
    first = None
    for emod, model in states:
        mat = free_jacobian(model)
        sign, logdet = determinant_sign(mat)
        near, vecs = nearest_eigenvalues(mat)
        where = where_on_surface(model, free_mask(model), vecs[:, 0])
        if first is None:
            first = (logdet, abs(near[0]))
        vals = ", ".join(f"{v.real / first[1]:+.3g}"
                         + (f"{v.imag / first[1]:+.2g}i" if abs(v.imag)
                            > 1e-9 * abs(v) else "") for v in near)
        print(f"| {emod:g} | {measure(model).shape.deform:.4f} | "
              f"{model.min_jacobian():.3f} | {sign:+d} | "
              f"{logdet - first[0]:+.2f} | {vals} | {where} |", flush=True)


if __name__ == "__main__":
    main()

"""A declared curvature regulariser of the cell's surface: a bending stiffness

The neo-Hookean cell's rear rim is compressed in its surface beyond the
creasing threshold (docs/validation-square.md, "The soft end"), and the
compression collapses onto one element edge. :class:`SurfaceBending`
gives the cell's surface a bending stiffness ``B = strength mu length^3``
(mu the cell's shear modulus), with the stress-free sphere's curvature
as its spontaneous curvature, so that a fold narrower than about
``length`` costs energy; it is part of the model (a
:class:`~.scene.Scene` field, in every run's key, the store and the
table's metadata), off (None) by default.

The surface's curvature is carried by an auxiliary field, the director
``a`` on the cell's surface (continuous, the displacement's order), tied
to the deformed surface's normal ``n(d)`` by a penalty of stiffness
``B / length^2``. The energy per area of the stress-free surface::

    B / 2 |sym(P A^T grad a P) - grad N|^2 + B / (2 length^2) |a - n(d)|^2

with ``A = I + grad_s d`` the surface's deformation gradient (tangents
of the stress-free surface to the deformed ones), ``grad`` the surface
gradient on the stress-free surface, ``N`` its outward normal and ``P``
the projection on its tangent plane. ``P A^T grad a P`` is the deformed
surface's second fundamental form pulled back to the stress-free one
(Koiter's change of curvature): the energy is objective and zero on the
stress-free sphere. The director's length is free. Over wavelengths much
longer than ``length`` the director follows the normal and the first
term is a bending energy; at a kink, where the elementwise normal jumps,
the continuous director cannot follow, and the kink costs the penalty.

Alternatives considered: a surface tension (it changes D at every
deformation, -3.2 gamma / (mu r)); a C0 interior penalty on the jump of
the normal across the surface's element edges (no extra unknowns, but a
strength that depends on the mesh and vanishes with it).
"""
from __future__ import annotations

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class SurfaceBending:
    """Bending stiffness of the cell's surface (a declared regulariser)

    Parameters
    ----------
    strength
        beta [-]: the bending stiffness is ``B = beta mu length^3``, mu
        the cell's shear modulus (E / 3); its effect on the global shape
        is about ``beta (length / r)^3``
    length
        l [µm]: the director's penalty length, below which a fold costs
        the penalty rather than following the normal; of the order of
        the rim's element size
    """
    strength: float
    length: float

    def __post_init__(self):
        for key in ("strength", "length"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value)
                    and value > 0):
                raise ValueError(f"SurfaceBending: `{key}` must be a "
                                 f"positive number, got {value!r}!")

    def stiffness(self, mu):
        """B [Pa µm^3] for the shear modulus `mu` [Pa] (a number or an
        NGSolve Parameter)"""
        return self.strength * self.length**3 * mu


def surface_maps(d, reference, dim: int = 3):
    """The stress-free surface's normal N, the map M^-1 of its tangents
    to the current mesh's, and the deformation gradient A of its tangents
    to the deformed surface's, on the current mesh's surface (in the
    meridian plane with `dim` 2)

    ``reference`` is the stress-free position X of each mesh point (a
    VectorH1 GridFunction; the identity on the first mesh), the
    stress-free surface a sphere centred at the origin, so that
    ``N = X / |X|``. With the mesh's unit normal nu (turned outward),
    ``M = grad_s X + N nu^T`` maps the mesh's tangents to the stress-free
    ones and nu to N; ``A = (I + grad_s d) M^-1``.
    """
    import ngsolve as ng
    X = reference
    N = X / ng.Norm(X)
    nu = ng.specialcf.normal(dim)
    nu = ng.IfPos(ng.InnerProduct(nu, N), nu, -nu)
    M = ng.Grad(X).Trace() + ng.OuterProduct(N, nu)
    Minv = ng.Inv(M)
    A = (ng.Id(dim) + ng.Grad(d).Trace()) * Minv
    return N, nu, M, Minv, A


def _unit_normal(A, N):
    """``cof(A) N / |cof(A) N|``: the unit normal of the surface whose
    tangents A maps from those of the surface with normal N"""
    import ngsolve as ng
    n = ng.Cof(A) * N
    return n / ng.Norm(n)


def deformed_normal(d, reference, dim: int = 3):
    """The deformed surface's unit normal ``n = cof(A) N / |cof(A) N|``
    (see :func:`surface_maps`)"""
    N, _, _, _, A = surface_maps(d, reference, dim)
    return _unit_normal(A, N)


def surface_bending_energy(bending: SurfaceBending, mu, d, director,
                           reference, axisymmetric: bool = False):
    """The regulariser's energy per area of the current mesh's surface
    [Pa µm] (per radian and length of the meridian, axisymmetric)

    Parameters
    ----------
    bending
        The regulariser
    mu
        The cell's shear modulus [Pa] (number or NGSolve Parameter)
    d
        The displacement from the mesh (trial function or GridFunction)
    director
        The director ``a`` (trial function or GridFunction of a VectorH1
        on the surface)
    reference
        The stress-free position of the mesh's points (VectorH1
        GridFunction, see :func:`surface_maps`)
    axisymmetric
        The meridian plane (x, r) of an axisymmetric surface (the
        cylinder): the hoop curvature's change ``lambda_t a_r / X_r -
        N_r / X_r`` (``lambda_t`` the hoop stretch) joins the meridian's,
        and the energy is weighted with the stress-free radius X_r

    Returns
    -------
    energy
        CoefficientFunction, to be integrated with ``ng.Variation`` over
        the surface
    """
    import ngsolve as ng
    dim = 2 if axisymmetric else 3
    N, nu, M, Minv, A = surface_maps(d, reference, dim)
    B = bending.stiffness(mu)
    n = _unit_normal(A, N)
    P = ng.Id(dim) - ng.OuterProduct(N, N)
    radius = ng.Norm(reference)
    curvature = P * A.trans * ng.Grad(director).Trace() * Minv * P
    change = 0.5 * (curvature + curvature.trans) - P / radius
    square = ng.InnerProduct(change, change)
    gap = director - n
    area = ng.Norm(ng.Cof(M) * nu)  # stress-free over mesh area
    if axisymmetric:
        X_r = reference[1]
        hoop = (ng.y + d[1]) / X_r * director[1] / X_r - N[1] / X_r
        square = square + hoop * hoop
        area = area * X_r
    return 0.5 * B * area * (square
                             + ng.InnerProduct(gap, gap) / bending.length**2)


def identity_map(mesh, order: int = 2):
    """The position of each mesh point as a VectorH1 GridFunction (exact
    on a mesh curved to `order`): the reference of the first mesh, whose
    points are where they are stress-free"""
    import ngsolve as ng
    X = ng.GridFunction(ng.VectorH1(mesh, order=order))
    X.Set(ng.CF((ng.x, ng.y, ng.z)[:mesh.dim]))
    return X

"""The cell's elastic laws: first Piola-Kirchhoff stress of the elastic part

All three are isotropic and incompressible (the pressure multiplier of
the solid adds ``p J F^-T``), with the shear modulus mu = E / 3, and all
three are Hooke's law to first order in the strain; they differ at
finite strain:

- ``"neo-hookean"``: ``P = mu (F - F^-T)`` (Cauchy ``mu B``), the law of
  the hyperelastic tables (Wittwer et al. 2023, HE-2D-FEM-22,
  HE-3D-FEM-22).
- ``"linear-elastic"``: Hooke's law in the Euler-Almansi strain
  ``e = (I - B^-1) / 2`` of the current configuration, Cauchy
  ``sigma = 2 mu e = mu (I - B^-1)``, ``P = J sigma F^-T``. The law that
  reproduces LE-2D-FEM-19 (Mokbel et al. 2017, "linear elastic" in a
  moving-mesh code, stresses on the current configuration): within
  0.3-0.5 % in E at D = 0.01-0.03 for cells of 3.4-9.2 µm, where the
  Green-Lagrange form below is 6-14 % off
  (docs/validation-linear-elastic.md, section 3).
  It is also the incompressible hyperelastic law ``W = mu/2 (I2 - 3)``.
- ``"saint-venant-kirchhoff"``: Hooke's law in the Green-Lagrange strain
  ``E = (F^T F - I) / 2``, ``P = 2 mu F E``.

A geometrically linear solid (stress linear in the displacement
gradient of the reference configuration) is not offered: the ambient
fluid pressure (an arbitrary level, several kPa before the outlet
gauge) deformed it spuriously 14-fold; with the pressure term ``p J
F^-T`` every law here carries it exactly.

In the axisymmetric model the meridian block of F and its hoop entry
are passed separately: the laws act on each (F is block diagonal), with
the full Jacobian J.
"""
from __future__ import annotations

from typing import Literal

#: The solid laws of a :class:`~.scene.Scene`
SolidLaw = Literal["neo-hookean", "linear-elastic", "saint-venant-kirchhoff"]

SOLID_LAWS: tuple[str, ...] = ("neo-hookean", "linear-elastic",
                               "saint-venant-kirchhoff")


def elastic_stress(law: SolidLaw, mu, F, Finv, J, identity):
    """The elastic part of the first Piola-Kirchhoff stress [Pa]

    Parameters
    ----------
    law
        One of :data:`SOLID_LAWS`
    mu
        Shear modulus [Pa] (CoefficientFunction or number)
    F, Finv
        Deformation gradient from the stress-free state and its inverse
        (matrix CoefficientFunctions), or the hoop entry ``F_tt`` and
        ``1 / F_tt`` of an axisymmetric one (scalars)
    J
        The full Jacobian det F (with the hoop entry in 2D)
    identity
        The identity of F's shape (``ngsolve.Id(d)``, or 1 for a scalar)

    Returns
    -------
    P
        The stress of F's shape
    """
    def tr(M):
        return M if getattr(M, "dim", 1) == 1 else M.trans

    if law == "neo-hookean":
        return mu * (F - tr(Finv))
    if law == "linear-elastic":
        return J * mu * (identity - tr(Finv) * Finv) * tr(Finv)
    if law == "saint-venant-kirchhoff":
        return mu * F * (tr(F) * F - identity)
    raise ValueError(f"Unknown solid law {law!r}; expected one of "
                     f"{', '.join(SOLID_LAWS)}!")

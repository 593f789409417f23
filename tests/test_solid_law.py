"""The cell's elastic laws against their closed forms in simple stretch"""
import math

import numpy as np
import pytest

ng = pytest.importorskip("ngsolve")

from dclab_hyperlut.solver.core.solid_law import SOLID_LAWS  # noqa: E402
from dclab_hyperlut.solver.core.solid_law import elastic_stress

MU = 1.7


_MESH = []


def _point():
    """A point to evaluate constant coefficient functions at (the mesh
    must outlive it)"""
    if not _MESH:
        from netgen.geom2d import unit_square
        _MESH.append(ng.Mesh(unit_square.GenerateMesh(maxh=1.0)))
    return _MESH[0](0.3, 0.3)


def _cauchy(law, stretches):
    """Cauchy stress (elastic part) of F = diag(stretches), 3D"""
    F = ng.CF(tuple(np.diag(stretches).ravel()), dims=(3, 3))
    J = float(np.prod(stretches))
    P = elastic_stress(law, MU, F, ng.Inv(F), ng.Det(F), ng.Id(3))
    P = np.array(P(_point())).reshape(3, 3)
    return P @ np.diag(stretches) / J  # sigma = P F^T / J


@pytest.mark.parametrize("lam", [0.8, 1.0, 1.25])
def test_uniaxial_isochoric_stretch(lam):
    """sigma_11 - sigma_22 for F = diag(l, l^-1/2, l^-1/2): neo-Hookean
    mu (l^2 - 1/l), Euler-Almansi mu (l - l^-2), Saint Venant-Kirchhoff
    mu (l^4 - l^2 - l^-2 + l^-1); all 3 mu e to first order"""
    closed = {"neo-hookean": MU * (lam**2 - 1 / lam),
              "linear-elastic": MU * (lam - lam**-2),
              "saint-venant-kirchhoff": MU * (lam**4 - lam**2 - lam**-2
                                              + 1 / lam)}
    for law in SOLID_LAWS:
        sig = _cauchy(law, [lam, lam**-0.5, lam**-0.5])
        assert sig[0, 0] - sig[1, 1] == pytest.approx(closed[law], abs=1e-12)
        assert sig[1, 1] == pytest.approx(sig[2, 2], abs=1e-12)
        assert abs(sig - np.diag(np.diag(sig))).max() < 1e-12


def test_laws_agree_to_first_order():
    """Hooke's law for small strain: 3 mu e, the three laws within
    O(e^2)"""
    e = 1e-4
    for law in SOLID_LAWS:
        sig = _cauchy(law, [1 + e, (1 + e)**-0.5, (1 + e)**-0.5])
        assert (sig[0, 0] - sig[1, 1]) / (3 * MU * e) == pytest.approx(
            1, abs=3e-4)


def test_hoop_entry_is_the_diagonal_law():
    """The axisymmetric model passes the meridian block and the hoop
    entry separately: together they equal the 3D law of the block
    diagonal F"""
    block = np.array([[1.1, 0.2], [-0.05, 0.9]])
    hoop = 1.07
    full = np.zeros((3, 3))
    full[:2, :2], full[2, 2] = block, hoop
    J = float(np.linalg.det(full))
    pt = _point()
    for law in SOLID_LAWS:
        F3 = ng.CF(tuple(full.ravel()), dims=(3, 3))
        P3 = np.array(elastic_stress(law, MU, F3, ng.Inv(F3), ng.Det(F3),
                                     ng.Id(3))(pt)).reshape(3, 3)
        F2 = ng.CF(tuple(block.ravel()), dims=(2, 2))
        P2 = np.array(elastic_stress(law, MU, F2, ng.Inv(F2), J,
                                     ng.Id(2))(pt)).reshape(2, 2)
        Ptt = elastic_stress(law, MU, ng.CF(hoop), 1 / ng.CF(hoop), J, 1)
        Ptt = Ptt(pt) if isinstance(Ptt, ng.CoefficientFunction) else Ptt
        np.testing.assert_allclose(P2, P3[:2, :2], atol=1e-12)
        assert float(np.ravel(Ptt)[0]) == pytest.approx(P3[2, 2], abs=1e-12)
        assert math.isclose(P3[0, 2], 0, abs_tol=1e-12)


def test_unknown_law():
    with pytest.raises(ValueError, match="Unknown solid law 'hooke'"):
        elastic_stress("hooke", MU, ng.Id(3), ng.Id(3), 1, ng.Id(3))

"""The square channel's spaces: velocity with its mirror planes, pressure, the wall's sliding

The mirror conditions of the axis-aligned planes are Dirichlet conditions
on one component (``u_y = 0`` on "mirror_y", ``u_z = 0`` on "mirror_z");
the diagonal mirror "mirror_d" (``u . n = 0``), which no component is
normal to, is a penalty ``MIRROR_PENALTY eta / h (u.n)(v.n)``.
"""
from __future__ import annotations

import numpy as np

from .mesh import INTERFACE_MIRRORS, MIRROR_NORMALS

#: Penalty of the diagonal mirror, relative to eta / h (or mu / h for
#: the displacement). The penalty is not consistent: the mirror leaks
#: ``u.n = p h / (MIRROR_PENALTY eta)``, and the pressure varies by G L
#: along the channel (1e4 Pa): at 1e6 the leak was 6e-4 of the flow rate
#: and moved a rigid sphere's speed by 5e-4; at 1e8 the speed is 5e-6
#: from its limit (1e10, UMFPACK). At 1e10 MKL Pardiso loses the
#: accuracy Newton needs (the FSI residual stalls at 7e-3); at 1e8 both
#: solvers converge (measured)
MIRROR_PENALTY = 1e8


def velocity_space(mesh, order: int = 2, moving: str = "interface"):
    """P2 velocity with no slip on the walls, the inlet and `moving`

    The axis-aligned mirrors fix one component each.
    """
    import ngsolve as ng
    names = set(mesh.GetBoundaries())
    fixed = [n for n in ("inlet", "wall", moving) if n in names]

    def with_mirror(name: str) -> str:
        return "|".join(fixed + ([name] if name in names else []))

    return ng.VectorH1(mesh, order=order, dirichletx="|".join(fixed),
                       dirichlety=with_mirror("mirror_y"),
                       dirichletz=with_mirror("mirror_z"))


def pressure_freedofs(X, velocity: int = 0, pressure: int = 1):
    """Free dofs of X without the isolated pressure dofs

    A pressure node all of whose elements have only fixed velocity dofs
    (the inlet corner of the quarter, where the inlet meets two walls)
    has an empty row: its value does not enter the equations and is
    fixed at zero.
    """
    import ngsolve as ng
    mesh = X.mesh
    V, P = X.components[velocity], X.components[pressure]
    offset = sum(X.components[i].ndof for i in range(pressure))
    free = ng.BitArray(X.FreeDofs())
    vfree = V.FreeDofs()
    coupled = np.zeros(P.ndof, dtype=bool)
    for el in mesh.Elements(ng.VOL):
        if any(vfree[d] for d in V.GetDofNrs(el) if d >= 0):
            coupled[[d for d in P.GetDofNrs(el) if d >= 0]] = True
    for d in np.flatnonzero(~coupled):
        free[offset + int(d)] = False
    return free


def wall_slide_space(mesh, order: int = 2):
    """The axial displacement of the fluid mesh's wall nodes: a VectorH1
    space on the fluid compressed to the x dofs on the wall (not on the
    inlet or outlet, where the mesh is held)"""
    import ngsolve as ng
    full = ng.VectorH1(mesh, order=order, definedon="fluid")
    held = ng.VectorH1(mesh, order=order, definedon="fluid",
                       dirichletx="inlet|outlet")
    on_wall = ng.VectorH1(mesh, order=order, definedon="fluid",
                          dirichletx="wall")
    # the x dofs on the wall, not on the inlet or outlet (unused dofs are
    # in neither space's free dofs)
    active = ~on_wall.FreeDofs() & held.FreeDofs()
    return ng.Compress(full, active_dofs=active)


def director_space(mesh, order: int = 2):
    """The cell surface's director (:mod:`..core.surface_bending`): a
    VectorH1 on the interface, its component normal to an axis-aligned
    mirror zero on the surface's edge in that mirror (the diagonal
    mirror's is a penalty, in the model)"""
    import ngsolve as ng
    edges = set(mesh.GetBBoundaries())
    fixed = {c: INTERFACE_MIRRORS["mirror_" + c] for c in "yz"
             if INTERFACE_MIRRORS["mirror_" + c] in edges}
    return ng.VectorH1(mesh, order=order,
                       definedon=mesh.Boundaries("interface"),
                       **{f"dirichlet{c}_bbnd": name
                          for c, name in fixed.items()})


def mirror_penalty(u, v, mesh, viscosity):
    """Penalty form of ``u . n = 0`` on the diagonal mirror (if any)"""
    import ngsolve as ng
    if "mirror_d" not in set(mesh.GetBoundaries()):
        return None
    n = ng.CF(MIRROR_NORMALS["mirror_d"])
    h = ng.specialcf.mesh_size
    return (MIRROR_PENALTY * viscosity / h * (u * n) * (v * n)
            * ng.ds(definedon=mesh.Boundaries("mirror_d")))

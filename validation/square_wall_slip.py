"""The square channel's fluid mesh held at the wall or sliding along it

One model per setting of :data:`dclab_hyperlut.solver.square.model.WALL_SLIP`:
the stiff start, then one Newton solve per modulus from the previous
state, no remeshing, until the first solve that fails. Prints D, the
fluid mesh's smallest Jacobian, and where it is, per modulus; with
``--figure`` the mirror plane z = 0 near the cell's rear at the last
converged state of each setting.

    OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python \\
        validation/square_wall_slip.py --resolution medium \\
        --emoduli 5 3 2.5 2.2 2 1.8 1.7 1.6 1.5 1.4
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def worst_point(model) -> tuple[float, np.ndarray]:
    """Smallest Jacobian of the fluid mesh motion and its point [µm]"""
    import ngsolve as ng
    pts = model._points()
    J = np.asarray(ng.Det(ng.Id(3) + model.mesh_motion()[1])(pts)).ravel()
    mats = model.mesh.GetMaterials()
    fluid = np.asarray(ng.CF([1.0 if m == "fluid" else 0.0
                              for m in mats])(pts)).ravel() > 0.5
    J = np.where(fluid, J, np.inf)
    i = int(np.argmin(J))
    xyz = np.asarray(ng.CF((ng.x, ng.y, ng.z))(pts)).reshape(-1, 3)
    return float(J[i]), xyz[i]


def plane_lines(model) -> list[np.ndarray]:
    """Edges (current positions, P2) of the mirror plane z = 0's triangles"""
    import ngsolve as ng

    from dclab_hyperlut.solver.core.topology import TRIG_VERTICES
    t = np.linspace(0.0, 1.0, 9)
    rule = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        a, b = np.array(TRIG_VERTICES[i]), np.array(TRIG_VERTICES[j])
        rule += [tuple((1 - s) * a + s * b) for s in t]
    ir = ng.IntegrationRule(rule, [1.0] * len(rule))
    mp = model.mesh.MapToAllElements(ir, ng.BND)
    cf = ng.CF((ng.x, ng.y, ng.z)) + model.mesh_motion()[0]
    cur = np.asarray(cf(mp)).reshape(-1, len(rule), 3)
    return [cur[el.nr] for el in model.mesh.Elements(ng.BND)
            if el.mat == "mirror_z"]


def run(resolution: str, emoduli: list[float], slip: bool):
    from dclab_hyperlut.solver.core.scene import Scene
    from dclab_hyperlut.solver.square import model as square
    from dclab_hyperlut.solver.square import shape
    square.WALL_SLIP = slip
    model = square.SquareFSI(Scene(geometry="square", resolution=resolution,
                                   emodulus=emoduli[0]))
    assert model.stiff_start().converged
    name = "slides" if slip else "held"
    print(f"\n{resolution}, mesh {name} at the wall, {model.X.ndof} dofs")
    print("| E [kPa] | converged | D | min J | at (x, y, z) [um] "
          "| Newton | s |")
    print("|---|---|---|---|---|---|---|")
    lines = None
    for emod in emoduli:
        model.set_emodulus(emod)
        t0 = time.perf_counter()
        rep = model.newton()
        sec = time.perf_counter() - t0
        jmin, at = worst_point(model)
        dform = (shape.measure(model).shape.deform if rep.converged
                 else float("nan"))
        print(f"| {emod:g} | {rep.converged} | {dform:.5f} | {jmin:.3f} "
              f"| {np.round(at, 2).tolist()} | {rep.iterations} "
              f"| {sec:.0f} |", flush=True)
        if not rep.converged:
            break
        lines = plane_lines(model)
    return name, lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--emoduli", type=float, nargs="+",
                    default=[5, 3, 2.5, 2.2, 2.0, 1.8, 1.7, 1.6])
    ap.add_argument("--figure", help="PNG of the plane z = 0 near the "
                    "cell's rear at the last converged state")
    args = ap.parse_args()
    panels = [run(args.resolution, args.emoduli, slip)
              for slip in (False, True)]
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(1, 2, figsize=(12, 5))
        for ax, (name, lines) in zip(axs, panels):
            for p in lines or []:
                ax.plot(p[:, 0], p[:, 1], "k-", lw=0.4)
            ax.set(xlim=(-8, 2), ylim=(4, 10.1), aspect="equal",
                   xlabel="x [um] (flow ->)", ylabel="y [um] (wall at 10)",
                   title=f"fluid mesh {name} at the wall")
        fig.savefig(args.figure, dpi=120, bbox_inches="tight")


if __name__ == "__main__":
    main()

"""Square channel (3D): rigid-sphere speeds and the seed cell per preset

``rigid``: force-free rigid spheres (Newtonian 15 mPa s, W = 20 um,
Q = 0.04 uL/s) on the eighth and the quarter, per preset, against
Faxen's law ``U = w_max - r^2 G / (6 eta)``.

``seed``: the seed cell (r = 7.82 um, power law of the seed scene) per
preset: stiff start, power law, then the given moduli; D, area, volume,
rotational volume, and E against HE-3D-FEM-22 at the same (area, D).

Usage::

    OPENBLAS_NUM_THREADS=1 python validation/square_validation.py rigid
    OPENBLAS_NUM_THREADS=1 python validation/square_validation.py seed \\
        --resolution coarse medium --emoduli 5 3 2
    OPENBLAS_NUM_THREADS=1 python validation/square_validation.py refine \
        --resolution coarse --scales 1 0.8 0.64 --sizes cell far
    OPENBLAS_NUM_THREADS=1 python validation/square_validation.py seed \
        --resolution medium --wall band graded --emoduli 5 3 2

``--wall``: the wall band's element size graded with the local gap (the
default, ``MeshSpec3D.wall_grading``) or the gap's size on all of it.

``refine``: the seed cell on one preset's mesh with element sizes
scaled (one size at a time, or together), for the observed order.
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import dclab_hyperlut as dh
from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver.square import duct_flow as duct
from dclab_hyperlut.solver.square import mesh
from dclab_hyperlut.solver.square import model as square
from dclab_hyperlut.solver.square import rigid_speed, shape


def rigid(resolutions: list[str], radii: list[float]) -> None:
    print("| r [um] | Faxen U/w_max | preset | domain | U/w_max | dofs | s |")
    print("|---|---|---|---|---|---|---|")
    for r in radii:
        scene = Scene(geometry="square", radius=r,
                      fluid=Fluid("newtonian", viscosity=15.0))
        flow = duct.developed_flow(scene)
        faxen = 1 - r**2 * flow.pressure_gradient / (6 * 15.0) \
            / flow.max_speed
        for res in resolutions:
            for domain in ("eighth", "quarter"):
                out = rigid_speed.rigid_cell_speed(scene.with_(resolution=res),
                                              domain)
                print(f"| {r} | {faxen:.5f} | {res} | {domain} | "
                      f"{out.cell_speed / out.max_speed:.5f} | {out.ndof} | "
                      f"{out.seconds:.1f} |", flush=True)


def seed(runs: list[tuple[str, "mesh.MeshSpec3D"]],
         emoduli: list[float]) -> None:
    """One continuation per mesh of `runs` (label, sizes), a table row
    per modulus"""
    table = dh.load_table("HE-3D-FEM-22")
    print("| mesh | dofs | E [kPa] | D | area [um^2] | volume [um^3] | "
          "rotational volume error | E_ref HE-3D-FEM-22 | E / E_ref | "
          "Newton steps | s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, spec in runs:
        t0 = time.perf_counter()
        scene = Scene(geometry="square", emodulus=1000.0)
        model = square.SquareFSI(scene, spec)
        rep = model.stiff_start()
        print(f"<!-- {label}: model and stiff start "
              f"{time.perf_counter() - t0:.0f} s, {rep} -->", flush=True)
        for e in emoduli:
            t0 = time.perf_counter()
            model.set_emodulus(e)
            rep = model.newton(maxit=30)
            if not rep.converged:
                print(f"| {label} | {model.X.ndof} | {e} | not converged: "
                      f"{rep.reason}, smallest mesh Jacobian "
                      f"{model.min_jacobian():.2f} | | | | | | | |")
                break
            sh = shape.measure(model)
            ref = float(dh.get_emodulus(
                sh.shape.deform, sh.shape.area_um,
                medium=table.reference_viscosity, channel_width=20,
                flow_rate=0.04, px_um=0, temperature=None, visc_model=None,
                lut_data=table))
            print(f"| {label} | {model.X.ndof} | {e} | "
                  f"{sh.shape.deform:.5f} | "
                  f"{sh.shape.area_um:.2f} | {sh.shape.volume:.2f} | "
                  f"{sh.volume_rotational / sh.shape.volume - 1:+.2%} | "
                  f"{ref:.4f} | {e / ref:.4f} | {rep.iterations} | "
                  f"{time.perf_counter() - t0:.0f} |", flush=True)


def seed_spec(resolution: str, wall: str) -> "mesh.MeshSpec3D":
    """The seed cell's mesh sizes of a preset with a wall sizing"""
    return dataclasses.replace(
        mesh.MeshSpec3D.from_preset(10.0, 7.82, resolution),
        wall_grading=wall == "graded")


def preset_runs(resolutions: list[str], walls: list[str]
                ) -> list[tuple[str, "mesh.MeshSpec3D"]]:
    """The seed cell's mesh of each preset with each wall sizing"""
    return [(f"{res}, wall {wall}", seed_spec(res, wall))
            for res in resolutions for wall in walls]


def refined(resolution: str, scales: list[float], sizes: list[str],
            wall: str = "graded") -> list[tuple[str, "mesh.MeshSpec3D"]]:
    """The preset's mesh with the element `sizes` ("cell": on and in the
    cell, with the wall band; "far"; "gap": the wall band alone)
    multiplied by each of `scales`"""
    base = seed_spec(resolution, wall)
    runs = []
    for f in scales:
        change = {}
        if "cell" in sizes:
            change.update(h_cell=base.h_cell * f, h_wall=base.h_wall * f)
        if "far" in sizes:
            change["h_far"] = base.h_far * f
        if "gap" in sizes:  # the wall band alone
            change["h_wall"] = base.h_wall * f
        runs.append((f"{resolution}, wall {wall}, {'+'.join(sizes)} "
                     f"x {f:g}",
                     dataclasses.replace(base, **change)))
    return runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["rigid", "seed", "refine"])
    ap.add_argument("--resolution", nargs="+",
                    default=["coarse", "medium", "fine"])
    ap.add_argument("--radii", nargs="+", type=float, default=[2.0, 4.0, 6.0])
    ap.add_argument("--emoduli", nargs="+", type=float, default=[5.0, 3.0, 2.0])
    ap.add_argument("--scales", nargs="+", type=float, default=[1, 0.8, 0.64],
                    help="refine: factors of the element sizes")
    ap.add_argument("--sizes", nargs="+", choices=["cell", "far", "gap"],
                    default=["cell", "far"], help="refine: sizes scaled")
    ap.add_argument("--wall", nargs="+", choices=["graded", "band"],
                    default=["graded"],
                    help="the wall band's sizing (refine: the first)")
    args = ap.parse_args()
    if args.what == "rigid":
        rigid(args.resolution, args.radii)
    elif args.what == "seed":
        seed(preset_runs(args.resolution, args.wall), args.emoduli)
    else:
        seed(refined(args.resolution[0], args.scales, args.sizes,
                     args.wall[0]), args.emoduli)


if __name__ == "__main__":
    main()

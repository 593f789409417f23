"""Square channel (3D): rigid-sphere speeds and the seed cell per preset

``rigid``: force-free rigid spheres (Newtonian 15 mPa s, W = 20 um,
Q = 0.04 uL/s) on the eighth and the quarter, per preset, against
Faxen's law ``U = w_max - r^2 G / (6 eta)``.

``seed``: the seed cell (r = 7.82 um, power law of the seed scene) per
preset: stiff start, power law, then the given moduli; D, area, volume,
rotational volume, and E against HE-3D-FEM-22 at the same (area, D).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/square_validation.py rigid
    OPENBLAS_NUM_THREADS=1 python benchmarks/square_validation.py seed \\
        --resolution coarse medium --emoduli 5 3 2
"""
from __future__ import annotations

import argparse
import time

import dclab_hyperlut as dh
from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver import duct, square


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
                out = square.rigid_cell_speed(scene.with_(resolution=res),
                                              domain)
                print(f"| {r} | {faxen:.5f} | {res} | {domain} | "
                      f"{out.cell_speed / out.max_speed:.5f} | {out.ndof} | "
                      f"{out.seconds:.1f} |", flush=True)


def seed(resolutions: list[str], emoduli: list[float]) -> None:
    table = dh.load_table("HE-3D-FEM-22")
    print("| preset | dofs | E [kPa] | D | area [um^2] | volume [um^3] | "
          "rotational volume error | E_ref HE-3D-FEM-22 | E / E_ref | "
          "Newton steps | s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for res in resolutions:
        t0 = time.perf_counter()
        model = square.SquareFSI(Scene(geometry="square", emodulus=1000.0,
                                       resolution=res))
        model._power.Set(0.0)
        model.set_inflow()
        model.newton()
        model._power.Set(1.0)
        model.set_inflow()
        rep = model.newton(maxit=40)
        print(f"<!-- {res}: model and stiff start {time.perf_counter() - t0:.0f} s, "
              f"{rep} -->", flush=True)
        for e in emoduli:
            t0 = time.perf_counter()
            model.set_emodulus(e)
            rep = model.newton(maxit=30)
            if not rep.converged:
                print(f"| {res} | {model.X.ndof} | {e} | not converged: "
                      f"{rep.reason}, smallest mesh Jacobian "
                      f"{model.min_jacobian():.2f} | | | | | | | |")
                break
            sh = square.measure(model)
            ref = float(dh.get_emodulus(
                sh.shape.deform, sh.shape.area_um,
                medium=table.reference_viscosity, channel_width=20,
                flow_rate=0.04, px_um=0, temperature=None, visc_model=None,
                lut_data=table))
            print(f"| {res} | {model.X.ndof} | {e} | {sh.shape.deform:.5f} | "
                  f"{sh.shape.area_um:.2f} | {sh.shape.volume:.2f} | "
                  f"{sh.volume_rotational / sh.shape.volume - 1:+.2%} | "
                  f"{ref:.4f} | {e / ref:.4f} | {rep.iterations} | "
                  f"{time.perf_counter() - t0:.0f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["rigid", "seed"])
    ap.add_argument("--resolution", nargs="+",
                    default=["coarse", "medium", "fine"])
    ap.add_argument("--radii", nargs="+", type=float, default=[2.0, 4.0, 6.0])
    ap.add_argument("--emoduli", nargs="+", type=float, default=[5.0, 3.0, 2.0])
    args = ap.parse_args()
    if args.what == "rigid":
        rigid(args.resolution, args.radii)
    else:
        seed(args.resolution, args.emoduli)


if __name__ == "__main__":
    main()

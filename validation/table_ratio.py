"""Two tables of the same scene compared: E ratio over (area, D) (docs/tables.md)

The square-versus-cylinder comparison of Wittwer et al. 2022 (HE-3D-FEM-22
against HE-2D-FEM-22: the square channel needs 4-27 % higher E for the
same area and deformation, growing with cell size), for any two tables
of one scene (same channel, flow rate and fluid; each is evaluated at
its own reference conditions, so Mietke scaling is the identity, and
without pixelation correction). On a grid in area and log D inside both
tables' supports the ratio E_a / E_b is printed by band of area and D
(median per cell of the bands) and, with ``--figure``, drawn next to
both tables' isoelasticity lines.

Usage::

    python validation/table_ratio.py HE-3D-FEM-22 HE-2D-FEM-22
    python validation/table_ratio.py HE-3D-FEM-22 HE-2D-FEM-22 \\
        --figure docs/figures/square_vs_cylinder_dclab.png
"""
from __future__ import annotations

import argparse
import warnings

import numpy as np

from dclab_hyperlut import get_emodulus
from dclab_hyperlut.catalog import load_table

AREA_BANDS = (28, 60, 120, 180, 240, 340)
DEFORM_BANDS = (0.002, 0.01, 0.03, 0.06, 0.12)


def modulus(lut: str, area: np.ndarray, deform: np.ndarray) -> np.ndarray:
    """E [kPa] of a table at its own reference conditions (NaN outside)"""
    table = load_table(lut)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return get_emodulus(deform, area_um=area,
                            medium=table.reference_viscosity,
                            channel_width=table.channel_width,
                            flow_rate=table.flow_rate, px_um=0,
                            temperature=None, lut_data=table,
                            method="exact")


def ratio_grid(lut_a: str, lut_b: str, n: int = 160):
    """Area [µm²], D and E_a / E_b on an n x n grid (NaN outside either)"""
    area = np.linspace(AREA_BANDS[0], AREA_BANDS[-1], n)
    deform = np.geomspace(DEFORM_BANDS[0], DEFORM_BANDS[-1], n)
    aa, dd = np.meshgrid(area, deform)
    ea = modulus(lut_a, aa.ravel(), dd.ravel()).reshape(aa.shape)
    eb = modulus(lut_b, aa.ravel(), dd.ravel()).reshape(aa.shape)
    return aa, dd, ea / eb


def band_table(aa, dd, ratio) -> str:
    """Markdown table of the median ratio per area and D band"""
    head = " | ".join(f"D {lo:g}-{hi:g}"
                      for lo, hi in zip(DEFORM_BANDS[:-1], DEFORM_BANDS[1:]))
    lines = [f"| area [um^2] | {head} |",
             "|---|" + "---|" * (len(DEFORM_BANDS) - 1)]
    for alo, ahi in zip(AREA_BANDS[:-1], AREA_BANDS[1:]):
        cells = []
        for dlo, dhi in zip(DEFORM_BANDS[:-1], DEFORM_BANDS[1:]):
            m = ((aa >= alo) & (aa < ahi) & (dd >= dlo) & (dd < dhi)
                 & np.isfinite(ratio))
            cells.append(f"{np.median(ratio[m]):.3f}" if m.sum() >= 5
                         else "-")
        lines.append(f"| {alo}-{ahi} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(lut_a: str, lut_b: str, aa, dd, ratio, output: str) -> None:
    """Isoelasticity lines of both tables, and the ratio map"""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dclab_hyperlut.plot import DEFAULT_LEVELS, isoelastics
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for lut, style in ((lut_a, "-"), (lut_b, "--")):
        area, deform, emod = isoelastics(lut)
        cs = ax1.contour(area, deform, emod, levels=DEFAULT_LEVELS,
                         colors="k" if style == "-" else "tab:red",
                         linestyles=style, linewidths=0.8)
        ax1.clabel(cs, fontsize=6, fmt="%g")
        ax1.plot([], [], style, color="k" if style == "-" else "tab:red",
                 label=lut)
    ax1.set(xlabel="area [um^2]", ylabel="deformation", xlim=(0, 340),
            ylim=(0, 0.12), title="isoelasticity lines [kPa]")
    ax1.legend(loc="upper left", fontsize=8)
    mesh = ax2.pcolormesh(aa, dd, ratio, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax2, label=f"E({lut_a}) / E({lut_b})")
    ax2.set(xlabel="area [um^2]", ylabel="deformation", yscale="log",
            title="ratio of the moduli at the same (area, D)")
    fig.tight_layout()
    fig.savefig(output, dpi=130)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("lut_a")
    ap.add_argument("lut_b")
    ap.add_argument("--figure", metavar="PNG")
    args = ap.parse_args()
    aa, dd, ratio = ratio_grid(args.lut_a, args.lut_b)
    ok = np.isfinite(ratio)
    print(f"E({args.lut_a}) / E({args.lut_b}) on {ok.sum()} grid points "
          f"inside both: median {np.median(ratio[ok]):.3f}, range "
          f"{np.percentile(ratio[ok], 1):.3f}-"
          f"{np.percentile(ratio[ok], 99):.3f} (1st-99th percentile)\n")
    print(band_table(aa, dd, ratio))
    if args.figure:
        figure(args.lut_a, args.lut_b, aa, dd, ratio, args.figure)
        print(f"\nfigure: {args.figure}")


if __name__ == "__main__":
    main()

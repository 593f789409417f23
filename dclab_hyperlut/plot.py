"""Isoelasticity lines of a table, over measurements (matplotlib)

The lines are contours of the table's modulus on its regular grid (the
bilinear function the lookup uses), scaled with Mietke's rules to the
conditions of each measurement (channel width, flow rate, viscosity) or
drawn at the table's reference conditions. Measurements are shown as
area against pixelation-corrected deformation, the coordinates the
lookup uses.
"""
from __future__ import annotations

import os
import pathlib
import warnings

import numpy as np

from . import pxcorr, scale
from .catalog import default_lut, load_table
from .compute import get_viscosity_for
from .dataset import resolve_settings

#: Default isoelasticity levels [kPa]
DEFAULT_LEVELS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0)


def _pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the installation
        raise ImportError("Plotting needs matplotlib: pip install "
                          "'dclab-hyperlut[plot]'") from None
    return plt


def isoelastics(lut_data=None, channel_width: float | None = None,
                flow_rate: float | None = None,
                viscosity: float | None = None):
    """Grid coordinates and moduli of a table at given conditions

    Parameters
    ----------
    lut_data
        Table (default :func:`dclab_hyperlut.default_lut`)
    channel_width, flow_rate, viscosity
        Conditions [µm, µL/s, mPa s] (default: the table's reference)

    Returns
    -------
    area, deform, emodulus
        Node coordinates [µm²], [-] and moduli [kPa] (2D, NaN outside)
    """
    table = load_table(lut_data or default_lut())
    grid = table.grid("area_um")
    width = channel_width or table.channel_width
    x, y = grid.nodes()
    area = x * scale.length_factor("area_um", table.channel_width, width)
    factor = scale.emodulus_factor(
        channel_width_in=table.channel_width, channel_width_out=width,
        flow_rate_in=table.flow_rate,
        flow_rate_out=flow_rate or table.flow_rate,
        viscosity_in=table.reference_viscosity,
        viscosity_out=viscosity or table.reference_viscosity)
    return area, y, grid.padded[1:-1, 1:-1].T * factor


def plot(paths: list[str | os.PathLike] = (),
         output: str | os.PathLike = "isoelastics.png",
         lut_data: str | None = None,
         levels: list[float] | None = None,
         temperature: float | None = None,
         visc_model: str | None = None) -> pathlib.Path:
    """Write a PNG of a table's isoelasticity lines over measurements

    Parameters
    ----------
    paths
        .rtdc measurements to show (one panel each; none: one panel at
        the table's reference conditions)
    output
        PNG file
    lut_data
        Table (default :func:`dclab_hyperlut.default_lut`)
    levels
        Young's moduli of the lines [kPa]
    temperature
        Temperature [°C] for the viscosity (default: from each file)
    visc_model
        Viscosity model (default: buyukurganci-2022)

    Returns
    -------
    output
        The written file
    """
    import dclab
    plt = _pyplot()
    lut_data = lut_data or default_lut()
    table = load_table(lut_data)
    levels = sorted(levels or [e for e in DEFAULT_LEVELS])
    panels = []
    for path in paths:
        with dclab.new_dataset(path) as ds:
            kw = resolve_settings(ds, lut_data=lut_data,
                                  temperature=temperature,
                                  visc_model=visc_model)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                visc = float(np.nanmedian(get_viscosity_for(
                    kw["medium"], kw["channel_width"], kw["flow_rate"],
                    kw["temperature"], kw["visc_model"])))
            area = np.asarray(ds["area_um"], dtype=float)
            deform = np.asarray(ds["deform"], dtype=float)
            if kw["px_um"]:
                deform = deform - pxcorr.corr_deform_with_area_um(
                    area, kw["px_um"])
            panels.append({
                "title": pathlib.Path(path).name, "area": area,
                "deform": deform, "channel_width": kw["channel_width"],
                "flow_rate": kw["flow_rate"], "viscosity": visc})
    if not panels:
        panels.append({"title": f"{table.identifier} (reference)",
                       "area": None, "deform": None,
                       "channel_width": table.channel_width,
                       "flow_rate": table.flow_rate,
                       "viscosity": table.reference_viscosity})
    ncol = min(3, len(panels))
    nrow = -(-len(panels) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol + 1.4,
                                                  4.2 * nrow),
                             squeeze=False)
    cmap = plt.get_cmap("viridis")
    colors = [cmap(i / max(1, len(levels) - 1)) for i in range(len(levels))]
    for ax, panel in zip(axes.flat, panels):
        area, deform, emod = isoelastics(
            lut_data, panel["channel_width"], panel["flow_rate"],
            panel["viscosity"])
        if panel["area"] is not None:
            ok = np.isfinite(panel["area"]) & np.isfinite(panel["deform"])
            a, d = panel["area"][ok], panel["deform"][ok]
            if a.size > 3000:
                ax.hexbin(a, d, gridsize=80, bins="log", mincnt=1,
                          cmap="Greys", extent=(area.min(), area.max(),
                                                0, deform.max() * 1.1))
            else:
                ax.plot(a, d, ".", color="0.4", ms=2, alpha=0.6,
                        label=f"events ({a.size})")
        cs = ax.contour(area, deform, emod, levels=levels, colors=colors,
                        linewidths=1.2)
        ax.clabel(cs, fmt="%g", fontsize=7)
        ax.set_xlim(area.min(), area.max())
        ax.set_ylim(0, deform.max() * 1.1)
        ax.set_xlabel("Area [µm²]")
        ax.set_ylabel("Deformation, pixelation-corrected [-]"
                      if panel["area"] is not None else "Deformation [-]")
        ax.set_title(f"{panel['title']}\n{table.identifier}, "
                     f"{panel['channel_width']:g} µm, "
                     f"{panel['flow_rate']:g} µL/s, "
                     f"{panel['viscosity']:.2f} mPa s", fontsize=9)
        if panel["area"] is not None and panel["area"].size <= 3000:
            ax.legend(fontsize=7, loc="upper left")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    handles = [plt.Line2D([], [], color=col, label=f"E = {lev:g} kPa")
               for lev, col in zip(levels, colors)]
    fig.legend(handles=handles, loc="center right", fontsize=8,
               title="isoelastics", title_fontsize=8)
    fig.tight_layout(rect=(0, 0, 1 - 1.3 / fig.get_figwidth(), 1))
    output = pathlib.Path(output)
    fig.savefig(output, dpi=150)
    plt.close(fig)
    return output

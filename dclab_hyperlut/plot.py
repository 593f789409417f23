"""Isoelasticity lines of a table, over measurements (matplotlib)

The lines are contours of the table's modulus on its regular grid (the
bilinear function the lookup uses), scaled with Mietke's rules to the
conditions of each measurement (channel width, flow rate, viscosity) or
drawn at the table's reference conditions. Measurements are shown as
area against pixelation-corrected deformation, the coordinates the
lookup uses, or against the inertia ratio (``y="inert_ratio"``): the
lines are then the images of the same contours, each point mapped to
the table's inertia ratio there (an invariant of Mietke's scaling), and
the events show their ``inert_ratio_raw`` (the table's definition: the
moments of the contour, not of its convex hull).
"""
from __future__ import annotations

import os
import pathlib
from typing import Literal
import warnings

import numpy as np

from . import pxcorr, scale
from .catalog import default_lut, load_table
from .compute import get_viscosity_for
from .dataset import require_features, resolve_settings
from .errors import LUTError
from .lookup import bilinear_lookup

#: Default isoelasticity levels [kPa]
DEFAULT_LEVELS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0)

#: Events above which a panel shows their density (hexbin), not points
DENSITY_ABOVE = 3000

#: Zoomed axes: the events' 0.5th to 99.5th percentiles, widened by this
#: fraction of their span on each side
ZOOM_MARGIN = 0.08

#: Contour labels closer than this fraction of the axes' size to an
#: axis are removed (they would sit on the frame)
LABEL_CLEARANCE = 0.04

Zoom = Literal["data", "table"]
Ordinate = Literal["deform", "inert_ratio"]

#: The events' feature and the axis label of each ordinate
ORDINATES = {"deform": ("deform", "Deformation [-]"),
             "inert_ratio": ("inert_ratio_raw", "Inertia ratio [-]")}


def data_limits(area: np.ndarray, deform: np.ndarray,
                table_area: tuple[float, float], zero: bool = True
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits that show a measurement's events

    The events' 0.5th to 99.5th percentiles (all of them for fewer than
    200 events), widened by :const:`ZOOM_MARGIN`, the area kept within
    the table's range where the events are; the deformation axis starts at
    0 when no event is negative and the events come within their span
    of it.

    Parameters
    ----------
    area, deform
        The finite events [µm²], [-]
    table_area
        The table's area range at the panel's conditions [µm²]
    zero
        Let the ordinate start at 0 (the deformation; not the inertia
        ratio)

    Returns
    -------
    xlim, ylim
    """
    q = (0, 100) if area.size < 200 else (0.5, 99.5)
    lo_a, hi_a = np.percentile(area, q)
    lo_d, hi_d = np.percentile(deform, q)
    span_a = max(hi_a - lo_a, 0.05 * max(abs(hi_a), 1.0))
    span_d = max(hi_d - lo_d, 0.05 * max(abs(hi_d), 1e-3))
    xlim = (max(lo_a - ZOOM_MARGIN * span_a, min(table_area[0], lo_a)),
            min(hi_a + ZOOM_MARGIN * span_a, max(table_area[1], hi_a)))
    y0 = lo_d - ZOOM_MARGIN * span_d
    at_zero = zero and (0 <= lo_d <= span_d or y0 >= 0 and lo_d >= 0)
    ylim = (0.0 if at_zero else y0, hi_d + ZOOM_MARGIN * span_d)
    return xlim, ylim


def _outside(a: np.ndarray, d: np.ndarray, xlim, ylim) -> int:
    return int(np.count_nonzero((a < xlim[0]) | (a > xlim[1])
                                | (d < ylim[0]) | (d > ylim[1])))


def _drop_labels_at_the_frame(ax, texts) -> None:
    """Remove contour labels that sit on (or beyond) the axes' frame"""
    inv = ax.transAxes.inverted()
    for text in texts:
        x, y = inv.transform(ax.transData.transform(text.get_position()))
        if min(x, y, 1 - x, 1 - y) < LABEL_CLEARANCE:
            text.remove()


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


def _contour_lines(area, deform, emod, levels) -> dict:
    """Level -> the isoline's pieces, (n, 2) arrays of (area, D)"""
    import contourpy
    gen = contourpy.contour_generator(area, deform, emod)
    return {lev: [np.asarray(seg) for seg in gen.lines(lev)]
            for lev in levels}


def _mapped_lines(table, lines: dict, quantity: str, channel_width: float
                  ) -> tuple[dict, tuple[float, float]]:
    """The lines with each point's D replaced by the table's `quantity`
    there (an invariant of the scaling), and the quantity's range"""
    grid = table.grid("area_um", quantity=quantity)
    x_factor = scale.length_factor("area_um", channel_width,
                                   table.channel_width)
    out = {}
    for lev, segs in lines.items():
        out[lev] = []
        for seg in segs:
            x = np.ascontiguousarray(seg[:, 0])
            q = bilinear_lookup(grid, x, np.ascontiguousarray(seg[:, 1]),
                                x_factor=x_factor)
            ok = np.isfinite(q)
            if ok.sum() > 1:
                out[lev].append(np.column_stack([x[ok], q[ok]]))
    values = grid.padded[np.isfinite(grid.padded)]
    span = values.max() - values.min()
    return out, (values.min() - 0.05 * span, values.max() + 0.05 * span)


def _label(ax, seg, level, xlim, ylim):
    """A line's label on a white ground at three quarters of its points
    within the axes, where the lines fan out (None if none is within
    them)"""
    ok = ((seg[:, 0] >= xlim[0]) & (seg[:, 0] <= xlim[1])
          & (seg[:, 1] >= ylim[0]) & (seg[:, 1] <= ylim[1]))
    if not ok.any():
        return None
    x, y = seg[ok][(3 * (ok.sum() - 1)) // 4]
    return ax.text(x, y, f"{level:g}", fontsize=7, ha="center",
                   va="center", zorder=4,
                   bbox={"facecolor": "white", "edgecolor": "none",
                         "pad": 0.6, "alpha": 0.85})


def figure(paths: list[str | os.PathLike] = (),
           lut_data: str | None = None,
           levels: list[float] | None = None,
           temperature: float | None = None,
           visc_model: str | None = None,
           zoom: Zoom = "data", y: Ordinate = "deform"):
    """A matplotlib figure of a table's isoelasticity lines over
    measurements

    Parameters
    ----------
    paths
        .rtdc measurements to show (one panel each; none: one panel at
        the table's reference conditions)
    lut_data
        Table (default :func:`dclab_hyperlut.default_lut`)
    levels
        Young's moduli of the lines [kPa]
    temperature
        Temperature [°C] for the viscosity (default: from each file)
    visc_model
        Viscosity model (default: buyukurganci-2022)
    zoom
        "data": each measurement's panel shows its events
        (:func:`data_limits`; the legend says how many fall outside);
        "table": the table's extent. A panel without events shows the
        table's extent.
    y
        The ordinate: "deform" (pixelation-corrected) or "inert_ratio"
        (the table's own inertia ratio, which it must carry)

    Returns
    -------
    figure
        One panel per measurement; the legend lists the lines drawn
    """
    import dclab
    plt = _pyplot()
    lut_data = lut_data or default_lut()
    table = load_table(lut_data)
    if y not in ORDINATES:
        raise ValueError(f"`y` must be one of {', '.join(ORDINATES)}, got "
                         f"{y!r}!")
    if y != "deform" and y not in table.quantities():
        raise LUTError(f"Table '{table.identifier}' has no '{y}' records "
                       "(dclab's tables carry the modulus alone)")
    feature = ORDINATES[y][0]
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
            require_features(ds, ("area_um", feature))
            area = np.asarray(ds["area_um"], dtype=float)
            deform = np.asarray(ds[feature], dtype=float)
            if kw["px_um"] and y == "deform":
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
    drawn = set()
    for ax, panel in zip(axes.flat, panels):
        area, deform, emod = isoelastics(
            lut_data, panel["channel_width"], panel["flow_rate"],
            panel["viscosity"])
        inside = np.isfinite(emod)
        lines = _contour_lines(area, deform, emod, levels)
        table_area = (area.min(), area.max())
        if y == "deform":
            table_y = (0.0, deform[inside.any(axis=1)].max() * 1.1)
        else:
            lines, table_y = _mapped_lines(table, lines, y,
                                           panel["channel_width"])
        xlim, ylim = table_area, table_y
        if panel["area"] is not None:
            ok = np.isfinite(panel["area"]) & np.isfinite(panel["deform"])
            a, d = panel["area"][ok], panel["deform"][ok]
            if zoom == "data" and a.size:
                xlim, ylim = data_limits(a, d, table_area,
                                         zero=y == "deform")
            outside = _outside(a, d, xlim, ylim)
            label = f"events ({a.size}" + (
                f", {outside} outside the axes)" if outside else ")")
            if a.size > DENSITY_ABOVE:
                ax.hexbin(a, d, gridsize=80, bins="log", mincnt=1,
                          cmap="Greys", extent=(*xlim, *ylim))
                ax.plot([], [], "s", color="0.3", label=label)
            else:
                size = 5 if a.size <= 300 else 3
                ax.plot(a, d, "o", color="0.15", ms=size, alpha=0.75,
                        mec="none", label=label, zorder=3)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        texts = []
        for lev, col in zip(levels, colors):
            shown = [seg for seg in lines[lev] if len(seg) > 1 and
                     _outside(seg[:, 0], seg[:, 1], xlim, ylim) < len(seg)]
            for seg in shown:
                ax.plot(seg[:, 0], seg[:, 1], color=col, lw=1.2)
            if shown:
                drawn.add(lev)
                texts.append(_label(ax, max(shown, key=len), lev, xlim,
                                    ylim))
        _drop_labels_at_the_frame(ax, [t for t in texts if t is not None])
        ax.set_xlabel("Area [µm²]")
        if y == "deform" and panel["area"] is not None:
            ax.set_ylabel("Deformation, pixelation-corrected [-]")
        else:
            ax.set_ylabel(ORDINATES[y][1])
        ax.set_title(f"{panel['title']}\n{table.identifier}, "
                     f"{panel['channel_width']:g} µm, "
                     f"{panel['flow_rate']:g} µL/s, "
                     f"{panel['viscosity']:.2f} mPa s", fontsize=9)
        if panel["area"] is not None:
            ax.legend(fontsize=7, loc="upper left")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    # the lines drawn in some panel (a level outside the table has none)
    handles = [plt.Line2D([], [], color=col, label=f"E = {lev:g} kPa")
               for lev, col in zip(levels, colors) if lev in drawn]
    fig.legend(handles=handles, loc="center right", fontsize=8,
               title="isoelastics", title_fontsize=8)
    fig.tight_layout(rect=(0, 0, 1 - 1.3 / fig.get_figwidth(), 1))
    return fig


def plot(paths: list[str | os.PathLike] = (),
         output: str | os.PathLike = "isoelastics.png",
         lut_data: str | None = None,
         levels: list[float] | None = None,
         temperature: float | None = None,
         visc_model: str | None = None,
         zoom: Zoom = "data", y: Ordinate = "deform") -> pathlib.Path:
    """Write a PNG of a table's isoelasticity lines over measurements

    Parameters are those of :func:`figure`, and `output`, the PNG file.

    Returns
    -------
    output
        The written file
    """
    fig = figure(paths, lut_data=lut_data, levels=levels,
                 temperature=temperature, visc_model=visc_model, zoom=zoom,
                 y=y)
    output = pathlib.Path(output)
    fig.savefig(output, dpi=150)
    _pyplot().close(fig)
    return output

"""A synthetic RT-DC measurement, for examples, tests and benchmarks

Cells with log-normal sizes and Young's moduli are placed on the
isoelasticity lines of a table (HE-3D-FEM-22 by default): their
deformation is the table's deformation for their area and modulus, plus
the pixelation error of the camera and measurement noise. A few per cent
of debris events lie outside every table. The file is written with
dclab's RTDCWriter, with the metadata a real measurement carries.
"""
from __future__ import annotations

import pathlib

import numpy as np
from scipy.interpolate import LinearNDInterpolator

from . import pxcorr
from .catalog import load_table
from .viscosity import get_viscosity

#: Settings of the example measurement
EXAMPLE_SETUP = {"channel width": 20.0, "flow rate": 0.04,
                 "medium": "0.59% MC-PBS", "chip region": "channel",
                 "temperature": 24.0}
EXAMPLE_PIXEL_SIZE = 0.34


def example_events(size: int = 5000, seed: int = 42,
                   lut_data: str = "HE-3D-FEM-22") -> dict[str, np.ndarray]:
    """Features of a synthetic measurement (see the module docstring)

    Parameters
    ----------
    size
        Number of events
    seed
        Random seed
    lut_data
        Table whose isoelasticity lines the cells follow (its reference
        channel, flow rate and viscosity are those of the example)

    Returns
    -------
    features
        area_um [µm²], deform [-], temp [°C], emodulus_true [kPa]; the
        true modulus is the one the table gives at the example's
        viscosity (0.59 % MC-PBS, buyukurganci-2022, 24 °C)
    """
    rng = np.random.default_rng(seed)
    table = load_table(lut_data)
    rec = table.records
    # deform as a function of (area, E) on the table's own records
    lut_deform = LinearNDInterpolator(
        np.column_stack([rec.area_um / rec.area_um.max(),
                         np.log(rec.emodulus)]), rec.deform)
    area = np.empty(0)
    emod = np.empty(0)
    deform = np.empty(0)
    while area.size < size:
        a = rng.lognormal(np.log(110), 0.3, 2 * size)
        e = rng.lognormal(np.log(1.6), 0.35, 2 * size)
        d = lut_deform(a / rec.area_um.max(), np.log(e))
        ok = np.isfinite(d)
        area = np.concatenate([area, a[ok]])
        emod = np.concatenate([emod, e[ok]])
        deform = np.concatenate([deform, d[ok]])
    area, emod, deform = area[:size], emod[:size], deform[:size]
    deform = deform + pxcorr.corr_deform_with_area_um(
        area, EXAMPLE_PIXEL_SIZE) + rng.normal(0, 2e-4, size)
    # 3 % debris: small and round or very deformed
    debris = rng.random(size) < 0.03
    area[debris] = rng.uniform(5, 25, debris.sum())
    deform[debris] = rng.uniform(0.0, 0.3, debris.sum())
    emod[debris] = np.nan
    temp = rng.normal(EXAMPLE_SETUP["temperature"], 0.1, size)
    # the table's moduli hold at its reference viscosity
    visc = get_viscosity(EXAMPLE_SETUP["medium"],
                         EXAMPLE_SETUP["channel width"],
                         EXAMPLE_SETUP["flow rate"],
                         EXAMPLE_SETUP["temperature"], "buyukurganci-2022")
    emod *= visc / table.reference_viscosity
    return {"area_um": area, "deform": np.clip(deform, 0, None),
            "temp": temp, "emodulus_true": emod}


def write_example_rtdc(path: str | pathlib.Path, size: int = 5000,
                       seed: int = 42) -> pathlib.Path:
    """Write :func:`example_events` as an .rtdc file

    Parameters
    ----------
    path
        Output file (.rtdc)
    size
        Number of events
    seed
        Random seed

    Returns
    -------
    path
        The written file
    """
    from dclab.rtdc_dataset import RTDCWriter
    path = pathlib.Path(path)
    feats = example_events(size=size, seed=seed)
    meta = {
        "experiment": {"date": "2026-12-12", "time": "12:00:00",
                       "event count": size, "run index": 1,
                       "sample": "dclab-hyperlut example (synthetic)"},
        "setup": {**EXAMPLE_SETUP, "flow rate sample": 0.01,
                  "flow rate sheath": 0.03, "identifier": "example",
                  "module composition": "AcCellerator",
                  "software version": "dclab-hyperlut example"},
        "imaging": {"pixel size": EXAMPLE_PIXEL_SIZE, "frame rate": 2000,
                    "roi size x": 250, "roi size y": 80,
                    "roi position x": 0, "roi position y": 0,
                    "flash device": "LED", "flash duration": 2.0},
        "online_contour": {"no absdiff": True},
    }
    tmp = path.with_name(path.name + "~")
    with RTDCWriter(tmp, mode="reset") as hw:
        hw.store_metadata(meta)
        for name in ("area_um", "deform", "temp"):
            hw.store_feature(name, feats[name])
        hw.store_log("dclab-hyperlut-example",
                     ["synthetic measurement: cells on the isoelasticity",
                      "lines of HE-3D-FEM-22 with pixelation and noise,",
                      f"seed {seed}, {size} events"])
    tmp.replace(path)
    return path

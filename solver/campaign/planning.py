"""Which runs a campaign still has to do: the store's runs against the sampling
"""
from __future__ import annotations

import math
import os
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from ..core.scene import Scene
from .store import family_key, read_runs, run_key, scene_from_dict

#: Young's moduli [kPa] of every radius, or radius [µm] -> its moduli
Moduli = Sequence[float] | Mapping[float, Sequence[float]]


def moduli_of(emoduli: Moduli, radius: float) -> Sequence[float]:
    """The moduli of `radius` in a sampling (:data:`Moduli`)"""
    if not isinstance(emoduli, Mapping):
        return emoduli
    for key, values in emoduli.items():
        if math.isclose(float(key), radius, rel_tol=1e-9, abs_tol=0):
            return values
    raise ValueError(f"no Young's moduli given for the radius {radius} um")


def moduli_reached(store_path: str | os.PathLike, scene: Scene,
                   lacking: str | None = None
                   ) -> dict[float, list[float]]:
    """The radii and moduli of another campaign's converged runs

    To run a table again at another resolution preset on the same
    sampling and only as far as it reached (the campaign of a coarse
    preset knows where each radius stalls: a finer one then spends no
    time searching for that edge). Softest states of stalled radii
    (:data:`dclab_hyperlut.solver.core.continuation.SOFTEST_REASON`) count as converged runs.

    Parameters
    ----------
    store_path
        The other campaign's run store
    scene
        The new campaign's scene: the stored runs must have the same
        scene up to radius, modulus and resolution preset
    lacking
        A stored quantity (a column of
        :func:`~dclab_hyperlut.solver.campaign.store.read_runs`, e.g.
        ``peak_surface_pressure``): only the radii with a converged run
        that lacks it (NaN), all of their moduli (a continuation
        reaches the soft ones only through the stiff ones)

    Returns
    -------
    moduli
        Radius [µm] -> Young's moduli [kPa], stiff to soft
    """
    frame = read_runs(store_path)
    want = family_key(scene.with_(resolution="coarse"))
    same = np.array([family_key(scene_from_dict(sc).with_(
        resolution="coarse")) == want for sc in frame["scene"]], dtype=bool)
    frame = frame[same & frame["converged"].astype(bool).to_numpy()]
    if frame.empty:
        raise ValueError(f"{store_path} holds no converged run of this "
                         "scene (up to the resolution preset)")
    if lacking is not None:
        if lacking not in frame:
            raise ValueError(f"{store_path} stores no quantity '{lacking}'"
                             f"; it stores: {', '.join(sorted(frame))}")
        values = pd.to_numeric(frame[lacking], errors="coerce")
        radii = frame["radius"].astype(float)[values.isna()]
        frame = frame[frame["radius"].astype(float).isin(set(radii))]
    out: dict[float, list[float]] = {}
    for radius, emod in zip(frame["radius"].astype(float),
                            frame["emodulus"].astype(float)):
        out.setdefault(radius, []).append(emod)
    return {r: sorted(set(e), reverse=True) for r, e in sorted(out.items())}


def only_radii(radii: Sequence[float], emoduli: Moduli,
               wanted: Sequence[float], rel_tol: float = 5e-3
               ) -> tuple[list[float], Moduli]:
    """The part of a sampling at some of its radii

    Parameters
    ----------
    radii
        The sampling's radii [µm]
    emoduli
        Its Young's moduli [kPa] (:data:`Moduli`)
    wanted
        Radii [µm] to keep, as printed (e.g. ``4.33`` for 4.3295...)
    rel_tol
        A wanted radius matches a sampled one within this relative
        difference

    Returns
    -------
    radii, emoduli
        The matched radii and their moduli

    Raises
    ------
    ValueError
        If a wanted radius matches none of the sampling's, or several
    """
    keep = []
    for want in wanted:
        match = [r for r in radii
                 if math.isclose(r, want, rel_tol=rel_tol, abs_tol=0)]
        if len(match) != 1:
            listed = ", ".join(f"{r:.4g}" for r in radii)
            raise ValueError(f"the radius {want:g} um matches "
                             f"{len(match)} of the sampling's radii "
                             f"({listed} um)")
        keep.append(match[0])
    keep = sorted(set(keep), key=list(radii).index)
    if isinstance(emoduli, Mapping):
        emoduli = {r: moduli_of(emoduli, r) for r in keep}
    return keep, emoduli


def plan_tasks(store_path: str | os.PathLike, scene: Scene,
               radii: Sequence[float], emoduli: Moduli,
               retry_failed: bool = False
               ) -> tuple[dict[float, list[float]], int, int]:
    """The moduli each radius still needs

    Parameters
    ----------
    store_path
        The run store
    scene
        The campaign's scene (its radius and modulus are ignored)
    radii
        Radii [µm]
    emoduli
        Young's moduli [kPa] of every radius, or radius -> its moduli
        (:func:`moduli_reached`)
    retry_failed
        Run the not-converged runs again, and the moduli below them

    Returns
    -------
    todo
        Radius -> moduli to run, stiff to soft (radii without any left
        out)
    skipped_done
        Runs already in the store
    skipped_stalled
        Runs skipped at or below a stored stall of their radius
    """
    frame = read_runs(store_path)
    frame = frame[frame["family"] == family_key(scene)]
    converged = dict(zip(frame["key"], frame["converged"].astype(bool)))
    todo, done, stalled = {}, 0, 0
    for radius in sorted({float(r) for r in radii}):
        here = frame[np.isclose(frame["radius"].astype(float), radius,
                                rtol=1e-9, atol=0)]
        failed = here["emodulus"][~here["converged"].astype(bool)]
        stall = float(failed.max()) if len(failed) else 0.0
        left = []
        for emod in sorted({float(e) for e in moduli_of(emoduli, radius)},
                           reverse=True):
            key = run_key(scene.with_(radius=radius, emodulus=emod))
            if key in converged and (converged[key] or not retry_failed):
                done += 1
            elif emod <= stall and not retry_failed:
                stalled += 1
            else:
                left.append(emod)
        if left:
            todo[radius] = left
    return todo, done, stalled

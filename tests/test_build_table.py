"""From a run store to a table"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dclab_hyperlut.solver import Fluid, Scene
from dclab_hyperlut.solver.campaign.sampling import sample_emoduli
from dclab_hyperlut.solver.campaign.store import read_runs
from dclab_hyperlut.solver.tables.build import (build_table,
                                                default_identifier,
                                                reference_viscosity)
from dclab_hyperlut.table import LookupTable

from campaign_fakes import (EMODULI, RADII, SCENE, FakeRunner, deform_of,
                            run_fake)


def test_build_table_round_trip(tmp_path):
    store = tmp_path / "runs.h5"
    r_stall = round(float(RADII[3]), 6)
    emoduli = sample_emoduli(10)
    outlier = (round(float(RADII[2]), 6), round(float(emoduli[2]), 6))
    run_fake(store, FakeRunner(stall_below={r_stall: 1.0},
                               outliers=(outlier,)), RADII, emoduli,
             scene=Scene(resolution="coarse"))  # power law
    built = build_table(store, output=tmp_path / "lut.h5", min_runs=10,
                        densify=1)
    table = LookupTable.from_hdf5(built.path)
    assert table.identifier == "HE-2D-NGS-26" == default_identifier(SCENE)
    assert table.geometry == "cylinder" and table.material == "neo-hookean"
    assert table.fluid.model == "power-law" and table.fluid.m == 0.4057
    # dclab's apparent viscosity of the seed fluid (HE-2D-FEM-22: 6.0)
    assert table.reference_viscosity == pytest.approx(6.056, abs=1e-3)
    runs = read_runs(store)
    valid = runs[runs["converged"] & (runs["deform"] > 5e-4)]
    valid = valid[~(np.isclose(valid["radius"], outlier[0])
                    & np.isclose(valid["emodulus"], outlier[1]))]
    assert len(table.records) == len(valid) == built.counts["valid"]
    # the fake runs carry no stresses: those columns are left out; the
    # cylinder's rotational volume is its volume
    assert set(table.records.columns) == {
        "area_um", "deform", "emodulus", "volume", "inert_ratio",
        "cell_speed", "radius", "strain_along", "strain_across",
        "volume_rotational"}
    np.testing.assert_allclose(table.records["volume_rotational"],
                               4 / 3 * np.pi * table.records["radius"]**3,
                               rtol=1e-12)
    expect = valid.sort_values(["emodulus", "radius"])
    for col in table.records.columns.drop("volume_rotational"):
        np.testing.assert_array_equal(table.records[col].to_numpy(),
                                      expect[col].to_numpy())
    # not-converged runs are stored, never table points
    failed = runs[~runs["converged"]]
    assert len(failed) == sum(e < 1.0 for e in emoduli)
    assert not (np.isclose(table.records["radius"], RADII[3])
                & (table.records["emodulus"] < 1.0)).any()
    prov = table.provenance
    assert prov["runs_stored"] == 40 and prov["runs_converged"] == 40 - len(
        failed) and prov["runs_valid"] == len(valid)
    assert prov["cleaning"]["removed_outliers"] == 1
    assert prov["resolution"] == "coarse" and prov["ngsolve_version"] == \
        "none" and prov["software"] == "dclab-hyperlut"
    assert table.grid().shape  # usable for lookups
    assert prov["densify"] == "none: the runs alone"

    # densified (the default): the runs stay, the rest lies between them
    dense = LookupTable.from_hdf5(build_table(
        store, output=tmp_path / "dense.h5", min_runs=10).path)
    rec = dense.records
    assert len(rec) > 10 * len(valid)
    mine = rec.merge(expect, on=["radius", "emodulus"], suffixes=("", "_run"))
    assert len(mine) == len(valid)
    for col in ("area_um", "deform", "volume", "inert_ratio"):
        np.testing.assert_array_equal(mine[col], mine[col + "_run"])
    # nothing below the stalled radius's softest run; beyond the ends
    # only the hull's complement, within one radius step
    stalled = np.isclose(rec["radius"], RADII[3])
    assert rec["emodulus"][stalled].min() >= 1.0
    beyond = ~rec["radius"].between(RADII[0], RADII[-1])
    assert 0 < beyond.sum() < 0.1 * len(rec)
    assert rec["radius"].between(RADII[0]**2 / RADII[1],
                                 RADII[-1]**2 / RADII[-2]).all()
    # the analytical D(E, r) of the fake runs between the runs (4 radii,
    # 10 moduli over 0.3-30 kPa) and on the hull: 1 %
    np.testing.assert_allclose(
        rec["deform"], deform_of(rec["emodulus"], rec["radius"]), rtol=0.01)
    assert "interpolated between the" in dense.provenance["densify"]
    assert dense.provenance["hull_complement"].startswith(
        f"{beyond.sum()} records on the convex hull")
    # the stiff edge on the line D = 5e-4: one record on each dense
    # radius whose runs cross it, none below (the fake law's E there
    # within 1 % in D, above)
    edge = rec[rec["deform"] == 5e-4]
    assert rec["deform"].min() == 5e-4 and edge["radius"].is_unique
    crossing = [r for r in RADII
                if deform_of(30.0, r) < 5e-4 < deform_of(0.3, r)]
    assert len(crossing) >= 2 and all(
        np.isclose(edge["radius"], r).sum() == 1 for r in crossing)


def test_build_table_refuses(tmp_path):
    store = tmp_path / "runs.h5"
    run_fake(store, FakeRunner(), RADII, EMODULI)
    with pytest.raises(ValueError, match="at least 100"):
        build_table(store, output=tmp_path / "a.h5", min_runs=100)
    with pytest.raises(ValueError, match="built-in"):
        build_table(store, identifier="HE-2D-FEM-22",
                    output=tmp_path / "a.h5", min_runs=5)
    with pytest.raises(ValueError, match="pattern"):
        build_table(store, identifier="mytable", output=tmp_path / "a.h5")
    with pytest.raises(ValueError, match="geometry"):
        build_table(store, identifier="HE-3D-NGS-26",
                    output=tmp_path / "a.h5", min_runs=5)
    built = build_table(store, output=tmp_path / "a.h5", min_runs=5)
    assert built.table.reference_viscosity == 6.0  # Newtonian
    run_fake(store, FakeRunner(), RADII, EMODULI,
             scene=SCENE.with_(resolution="medium"))
    with pytest.raises(ValueError, match="several scenes"):
        build_table(store, output=tmp_path / "b.h5", min_runs=5)
    built = build_table(store, output=tmp_path / "b.h5", min_runs=5,
                        scene=SCENE.with_(resolution="medium"))
    assert built.table.provenance["resolution"] == "medium"
    assert reference_viscosity(Fluid(), 20, 0.04) == pytest.approx(
        6.056, abs=1e-3)


def test_build_table_from_a_rerun_and_its_store(tmp_path):
    """Several stores: each (radius, modulus) from the first store whose
    run converged there; the rerun's stall is filled from the store it
    reran, and the table equals the one of that store alone"""
    emoduli = sample_emoduli(10)
    r_stall = round(float(RADII[1]), 6)
    first, rerun = tmp_path / "first.h5", tmp_path / "rerun.h5"
    run_fake(first, FakeRunner(), RADII, emoduli)
    run_fake(rerun, FakeRunner(stall_below={r_stall: 1.0}), RADII, emoduli)
    alone = build_table(first, output=tmp_path / "a.h5", min_runs=10,
                        densify=1)
    both = build_table([rerun, first], output=tmp_path / "b.h5",
                       min_runs=10, densify=1)
    pd.testing.assert_frame_equal(both.table.records, alone.table.records)
    below = sum(e < 1.0 for e in emoduli)
    assert both.counts == {"stored": 40, "converged": 40,
                           "valid": alone.counts["valid"]}
    assert both.table.provenance["run_stores"] == [
        f"rerun.h5: {alone.counts['valid'] - below} valid runs",
        f"first.h5: {below} valid runs"]
    # --stored-before limits the last store alone: the rerun stays whole
    late = build_table([rerun, first], output=tmp_path / "l.h5", min_runs=10,
                       densify=1, stored_before="2000-01-01")
    assert late.table.provenance["run_stores"] == [
        f"rerun.h5: {alone.counts['valid'] - below} valid runs",
        "first.h5: 0 valid runs"]
    # a store of another scene is refused, naming both
    other = tmp_path / "other.h5"
    run_fake(other, FakeRunner(), RADII, emoduli,
             scene=SCENE.with_(resolution="medium"))
    with pytest.raises(ValueError, match="several scenes"):
        build_table([first, other], output=tmp_path / "c.h5", min_runs=10)

"""dclab-hyperlut campaign and build-table"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from dclab_hyperlut import cli
from dclab_hyperlut.solver import Fluid, Scene, SurfaceBending
from dclab_hyperlut.solver.campaign import planning
from dclab_hyperlut.solver.campaign import runner as campaign_mod
from dclab_hyperlut.table import LookupTable

from campaign_fakes import NEWTONIAN, FakeRunner


def test_cli_campaign_and_build_table(tmp_path, monkeypatch, capsys):
    real = campaign_mod.run_campaign
    seen = {}

    def fake_campaign(store, scene, radii, emoduli, **kw):
        seen.update(kw, scene=scene, radii=radii, emoduli=emoduli)
        kw.pop("executor")
        with ThreadPoolExecutor(2) as pool:
            return real(store, scene, radii, emoduli, executor=pool,
                        runner=FakeRunner(), **kw)
    monkeypatch.setattr(campaign_mod, "run_campaign", fake_campaign)
    store = str(tmp_path / "runs.h5")
    code = cli.main(["campaign", store, "--radii", "4", "--emoduli", "6",
                     "--e-min", "0.5", "--r-max", "9", "--viscosity", "6",
                     "--resolution", "coarse", "-j", "2", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0 and "24 of 24 runs stored" in out
    assert seen["scene"].fluid == NEWTONIAN and seen["jobs"] == 2
    assert seen["executor"] is None and seen["progress"] is False
    assert seen["radii"][-1] == 9 and seen["emoduli"][0] == 0.5
    assert cli.main(["campaign", store, "--radii", "4", "--emoduli", "6",
                     "--e-min", "0.5", "--r-max", "9", "--viscosity", "6",
                     "--resolution", "coarse", "--no-progress"]) == 0
    assert "0 of 0 runs stored" in capsys.readouterr().out
    output = tmp_path / "HE-2D-NGS-26.h5"
    code = cli.main(["build-table", store, "-o", str(output),
                     "--min-runs", "5"])
    out = capsys.readouterr().out
    assert code == 0 and "cleaning (per-radius" in out
    assert f"written to {output}" in out
    assert len(LookupTable.from_hdf5(output).records) == \
        int(out.split("table HE-2D-NGS-26: ")[1].split()[0])
    assert cli.main(["build-table", store, "-o", str(output),
                     "--min-runs", "1000"]) == 1
    assert "a table needs at least 1000" in capsys.readouterr().err
    # the same runs at the medium preset, with a shorter stall search
    code = cli.main(["campaign", str(tmp_path / "medium.h5"), "--like",
                     store, "--viscosity", "6", "--resolution", "medium",
                     "--min-step", "0.05", "--chord-contraction", "0.25",
                     "--no-progress"])
    assert code == 0 and "24 of 24 runs stored" in capsys.readouterr().out
    assert seen["min_step"] == 0.05 and seen["chord_contraction"] == 0.25
    assert seen["scene"].resolution == "medium"
    assert seen["emoduli"] == planning.moduli_reached(store,
                                                          seen["scene"])
    for bad, error in ((["--min-step", "1.5"], "min_step must lie"),
                       (["--chord-contraction", "1"],
                        "chord_contraction must lie"),
                       (["--like", str(tmp_path / "none.h5")],
                        "no converged run"),
                       (["--lacking", "peak_surface_pressure"],
                        "--lacking needs --like OTHER"),
                       (["--radii", "3", "--only-radii", "4.5"],
                        "the radius 4.5 um matches 0 of the sampling's")):
        assert cli.main(["campaign", str(tmp_path / "m2.h5"),
                         "--no-progress", *bad]) == 1
        assert error in capsys.readouterr().err


def test_scene_options_shared_with_simulate():
    from dclab_hyperlut.cli.scene_options import scene_from_args
    args = cli.parser().parse_args(
        ["simulate", "--radius", "4", "--emodulus", "5", "--viscosity", "6",
         "--resolution", "coarse", "--geometry", "square"])
    assert scene_from_args(args) == Scene(
        geometry="square", radius=4.0, emodulus=5.0, fluid=NEWTONIAN,
        resolution="coarse")
    args = cli.parser().parse_args(["campaign", "s.h5", "--power-law",
                                    "0.3", "0.7", "--inertia"])
    assert scene_from_args(args) == Scene(
        fluid=Fluid("power-law", m=0.3, n=0.7), inertia=True)
    assert not hasattr(args, "radius")
    args = cli.parser().parse_args(["campaign", "s.h5", "--geometry",
                                    "square", "--bending", "0.05", "0.87"])
    assert scene_from_args(args) == Scene(
        geometry="square", bending=SurfaceBending(0.05, 0.87))


def test_cli_campaign_bad_bending(tmp_path, capsys):
    code = cli.main(["campaign", str(tmp_path / "s.h5"), "--bending", "0",
                     "1", "--no-progress"])
    assert code == 1 and "SurfaceBending" in capsys.readouterr().err


def test_cli_campaign_bad_scene(tmp_path, capsys):
    code = cli.main(["campaign", str(tmp_path / "s.h5"), "--r-max", "12",
                     "--no-progress"])
    assert code == 1 and "does not fit" in capsys.readouterr().err


def test_cli_table_for_a_scene_of_ones_own(tmp_path, monkeypatch, capsys):
    """`table`: the medium's power law at its temperature, the campaign
    into OUTPUT's run store (resumed), the table built and installed in
    the user's tables folder, usable by identifier at once and in a new
    process; a shipped identifier or a medium without temperature is
    refused"""
    import subprocess
    import sys

    import numpy as np

    import dclab_hyperlut as dh
    from dclab_hyperlut.viscosity import PowerLaw
    real = campaign_mod.run_campaign
    seen = {}

    def fake_campaign(store, scene, radii, emoduli, **kw):
        seen.update(kw, scene=scene, store=store)
        kw.pop("executor")
        with ThreadPoolExecutor(2) as pool:
            return real(store, scene, radii, emoduli, executor=pool,
                        runner=FakeRunner(), **kw)
    monkeypatch.setattr(campaign_mod, "run_campaign", fake_campaign)
    folder = tmp_path / "tables"
    monkeypatch.setenv("DCLAB_HYPERLUT_TABLES", str(folder))
    out = tmp_path / "my-scene.h5"
    args = ["table", "--geometry", "cylinder", "--channel-width", "30",
            "--flow-rate", "0.16", "--medium", "0.49% MC-PBS",
            "--temperature", "25", "--resolution", "coarse", "-o", str(out),
            "--radii", "4", "--emoduli", "6", "--e-min", "0.5",
            "--min-runs", "5", "--no-progress"]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    law = PowerLaw.from_medium("0.49% MC-PBS", 25)
    assert seen["scene"].fluid == Fluid("power-law", m=law.m, n=law.n)
    assert seen["scene"].channel_width == 30
    assert str(seen["store"]).endswith("my-scene.runs.h5")
    ident = text.split("installed as ")[1].split()[0]
    assert ident.startswith("HE-2D-Myscene-")
    assert (folder / f"{ident}.h5").exists()
    table = dh.load_table(ident)
    assert table.source == "user" and table.channel_width == 30
    rec = table.records.iloc[len(table.records) // 2]
    e = dh.get_emodulus(rec["deform"], rec["area_um"], lut_data=ident,
                        channel_width=30, flow_rate=0.16, px_um=0,
                        medium=table.reference_viscosity, temperature=None,
                        visc_model=None)
    # the interpolant passes through its records (grid tolerance 3e-4)
    assert np.isclose(e, rec["emodulus"], rtol=3e-4)
    assert cli.main(args) == 0  # resumed: nothing to run again
    assert "0 of 0 runs stored" in capsys.readouterr().out
    # a new process finds it by identifier, and so does dclab
    code = ("import dclab_hyperlut, dclab\n"
            "from dclab.features.emodulus.load import EXTERNAL_LUTS\n"
            f"print({ident!r} in EXTERNAL_LUTS)")
    res = subprocess.run([sys.executable, "-c", code], text=True,
                         capture_output=True, timeout=120)
    assert res.stdout.strip() == "True", res.stderr
    for bad, error in ((["--identifier", "HE-2D-NGS-26"], "shipped table"),
                       (["--temperature", "nan"], "Temperature nan")):
        assert cli.main(args + bad) == 1
        assert error in capsys.readouterr().err
    no_temp = [a for a in args if a not in ("--temperature", "25")]
    assert cli.main(no_temp) == 1
    assert "--medium needs --temperature" in capsys.readouterr().err

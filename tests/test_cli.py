"""Command line: dclab-hyperlut --version, luts"""
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from dclab_hyperlut import __version__, cli, default_lut


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"dclab-hyperlut {__version__}"


def test_luts_json(capsys):
    assert cli.main(["luts", "--json"]) == 0
    infos = json.loads(capsys.readouterr().out)
    by_id = {i["identifier"]: i for i in infos}
    for ident in ("HE-2D-FEM-22", "HE-3D-FEM-22", "LE-2D-FEM-19"):
        assert by_id[ident]["source"] == "dclab"
    assert by_id["HE-3D-FEM-22"]["geometry"] == "square"
    assert by_id["HE-2D-FEM-22"]["geometry"] == "cylinder"
    assert by_id["HE-3D-FEM-22"]["area_um_range"] == pytest.approx(
        [29.1587, 281.455], abs=1e-3)
    for info in infos:
        assert info["geometry"] in ("cylinder", "square")
        assert info["source"] in ("lut_data", "dclab")


def test_luts_lists_the_regenerated_tables(capsys):
    """lut_data/ ships the cylinder's and the square channel's tables,
    in the scene of dclab's HE-2D/3D-FEM-22"""
    assert cli.main(["luts", "--json"]) == 0
    by_id = {i["identifier"]: i
             for i in json.loads(capsys.readouterr().out)}
    for ident, geometry in (("HE-2D-NGS-26", "cylinder"),
                            ("HE-3D-NGS-26", "square")):
        info = by_id[ident]
        assert info["source"] == "lut_data"
        assert info["geometry"] == geometry
        assert info["material"] == by_id["HE-3D-FEM-22"]["material"]


def test_default_gives_no_more_nan_than_dclab():
    """The default square table is ours only once it gives a modulus to
    at least 99.5 % of the example's events; never more NaN than dclab's
    HE-3D-FEM-22"""
    from dclab_hyperlut import example, get_emodulus
    feats = example.example_events(size=20000, seed=1)
    kwargs = dict(medium=example.EXAMPLE_SETUP["medium"],
                  channel_width=20, flow_rate=0.04,
                  px_um=example.EXAMPLE_PIXEL_SIZE, temperature=24.0,
                  visc_model="buyukurganci-2022")
    cells = np.isfinite(feats["emodulus_true"])  # not the debris
    finite = {}
    for lut in ("HE-3D-NGS-26", "HE-3D-FEM-22", default_lut()):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            emod = get_emodulus(feats["deform"][cells],
                                feats["area_um"][cells], lut_data=lut,
                                **kwargs)
        finite[lut] = np.isfinite(emod).mean()
    assert finite["HE-3D-FEM-22"] > 0.995
    assert finite[default_lut()] >= finite["HE-3D-FEM-22"]
    ours_covers = finite["HE-3D-NGS-26"] >= 0.995
    assert default_lut() == ("HE-3D-NGS-26" if ours_covers
                             else "HE-3D-FEM-22")


def test_luts_text(capsys):
    assert cli.main(["luts"]) == 0
    out = capsys.readouterr().out
    assert "HE-3D-FEM-22  [dclab]" in out
    assert "geometry square, material neo-hookean" in out


def test_console_script():
    """The installed entry point runs in a fresh process"""
    proc = subprocess.run([sys.executable, "-m", "dclab_hyperlut", "luts",
                           "--json"], capture_output=True, text=True,
                          check=True)
    assert len(json.loads(proc.stdout)) >= 3


def test_no_command(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([])
    assert exc.value.code == 2


def test_closed_pipe_ends_quietly():
    """`dclab-hyperlut luts | head`: the reader is gone before the
    output is written; no traceback, exit code 141 (128 + SIGPIPE)"""
    proc = subprocess.Popen([sys.executable, "-m", "dclab_hyperlut", "luts",
                             "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before the interpreter has started
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and "BrokenPipe" not in err

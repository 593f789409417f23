"""`dclab-hyperlut table` end to end: a small cylinder table for a scene
of one's own, with the real solver at the coarse preset"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("ngsolve")

import dclab_hyperlut as dh  # noqa: E402
from dclab_hyperlut import cli  # noqa: E402


def test_user_scene_table_end_to_end(tmp_path, monkeypatch, capsys):
    """2 radii x 4 moduli in a 30 um channel at 0.16 uL/s of 0.49 %
    MC-PBS at 25 degC: the table is built, installed and used by
    identifier; at its own scene it agrees with HE-2D-NGS-26 (medium
    preset) scaled by Mietke's laws, within the coarse preset's error
    and the scaling's (the two media's flow indices differ: 0.66
    against 0.60)"""
    monkeypatch.setenv("DCLAB_HYPERLUT_TABLES", str(tmp_path / "tables"))
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    out = tmp_path / "ci-scene.h5"
    code = cli.main([
        "table", "--geometry", "cylinder", "--channel-width", "30",
        "--flow-rate", "0.16", "--medium", "0.49% MC-PBS", "--temperature",
        "25", "--resolution", "coarse", "-o", str(out), "--radii", "2",
        "--emoduli", "4", "--r-min", "8", "--r-max", "10", "--e-min", "1.5",
        "--e-max", "6", "--min-runs", "6", "--min-step", "0.05", "-j", "1",
        "--no-progress"])
    text = capsys.readouterr()
    assert code == 0, text.err
    ident = text.out.split("installed as ")[1].split()[0]
    table = dh.load_table(ident)
    rec = table.records
    # the user table at its own scene, against the reference table
    # scaled to it (the same medium at the same temperature)
    kw = dict(channel_width=30, flow_rate=0.16, px_um=0,
              medium="0.49% MC-PBS", temperature=25.0,
              visc_model="buyukurganci-2022")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own = dh.get_emodulus(rec["deform"], rec["area_um"], lut_data=ident,
                              **kw)
        ref = dh.get_emodulus(rec["deform"], rec["area_um"],
                              lut_data="HE-2D-NGS-26", **kw)
    ok = np.isfinite(own) & np.isfinite(ref)
    assert ok.sum() >= 10
    # the records themselves: the user table passes through them
    np.testing.assert_allclose(own[ok], rec["emodulus"][ok], rtol=1e-3)
    # measured: median |own / ref - 1| 1.1 %, 95th percentile 1.7 %, the
    # coarse preset against the medium one and Mietke's scaling between
    # flow indices 0.66 and 0.60 together
    ratio = own[ok] / ref[ok]
    assert np.median(np.abs(ratio - 1)) < 0.03, np.median(ratio)

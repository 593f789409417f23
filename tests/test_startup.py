"""Start-up: the command line imports only what a command needs, and
``import dclab_hyperlut`` still registers the tables with dclab"""
import json
import os
import subprocess
import sys

import pytest

from dclab_hyperlut import cli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: Modules that --help, --version and the light commands must not import
HEAVY = ("dclab", "scipy", "pandas", "h5py", "numpy", "tqdm",
         "dclab_hyperlut.catalog", "dclab_hyperlut.compute")


def run_python(code: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [ROOT] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                  if p])
    proc = subprocess.run([sys.executable, "-c", code], env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


MAIN = """
import contextlib, io, json, sys
from dclab_hyperlut.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        main({argv!r})
    except SystemExit:
        pass
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


@pytest.mark.parametrize("argv", [["--version"], ["--help"],
                                  ["luts", "--help"], ["example", "--help"],
                                  ["plot", "--help"],
                                  ["convert", "--help"],
                                  ["build-table", "--help"]])
def test_light_commands_import_nothing_heavy(argv):
    assert run_python(MAIN.format(argv=argv, heavy=HEAVY)) == []


def test_python_m_version_imports_nothing_heavy():
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m",
                           "dclab_hyperlut", "--version"], env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    imported = {line.rsplit("|", 1)[-1].strip()
                for line in proc.stderr.splitlines() if "|" in line}
    assert not imported & set(HEAVY)


def test_help_lines_agree_with_the_commands():
    """cli.TASKS repeats each command's help line for --help"""
    ap = cli.parser()
    sub = next(a for a in ap._actions if a.dest == "command")
    helps = {a.dest: a.help for a in sub._choices_actions}
    assert helps == {name: line for name, (_, line) in cli.TASKS.items()}


def test_light_parser_has_the_placeholders():
    ap = cli.parser("luts")
    sub = next(a for a in ap._actions if a.dest == "command")
    assert list(sub.choices) == list(cli.TASKS)


REGISTERED = """
import json, sys
{first}
from dclab.features.emodulus import load
print(json.dumps({{"dclab_before": {dclab_before},
                  "external": sorted(load.EXTERNAL_LUTS)}}))
"""


@pytest.mark.parametrize("first", [
    "import dclab_hyperlut; b = 'dclab' in sys.modules; import dclab",
    "import dclab; import dclab_hyperlut; b = False",
    "import dclab_hyperlut.errors; b = False",
    "from dclab_hyperlut import LUTError; b = False",
    "import dclab_hyperlut.convert; b = False",
    "import dclab_hyperlut as dh; b = 'dclab' in sys.modules; dh.load_table",
])
def test_import_registers_tables_with_dclab(first):
    from dclab_hyperlut.catalog import lut_data_files
    out = run_python(REGISTERED.format(first=first, dclab_before="b"))
    assert out["dclab_before"] is False
    assert set(lut_data_files()) <= set(out["external"])


def test_registered_tables_work_in_dclab():
    """The documented use: dclab's own ds['emodulus'] with our table"""
    out = run_python("""
import json, warnings
import numpy as np
import dclab_hyperlut, dclab
from dclab.features.emodulus import get_emodulus
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    e = get_emodulus(area_um=np.array([100.0]), deform=np.array([0.05]),
                     medium=6.0, channel_width=20, flow_rate=0.04,
                     px_um=0, temperature=None, lut_data="HE-2D-NGS-26")
print(json.dumps({"e": float(e[0])}))
""")
    assert 0 < out["e"] < 100


def test_lazy_names_are_the_documented_ones():
    import dclab_hyperlut as dh
    for name in dh.__all__:
        assert getattr(dh, name) is not None
    assert "get_emodulus" in dir(dh)
    with pytest.raises(AttributeError):
        dh.no_such_name


def test_convert_default_viscosity_model_is_the_packages():
    from dclab_hyperlut.cli import task_convert
    from dclab_hyperlut.dataset import DEFAULT_VISC_MODEL
    assert task_convert.DEFAULT_VISC_MODEL == DEFAULT_VISC_MODEL

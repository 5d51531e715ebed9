"""The command surface: help, version, what is (and is not) offered."""

from __future__ import annotations

import subprocess
import sys

from interfacelab import __version__


def test_version(cli):
    assert cli("--version").stdout.strip() == f"interfacelab {__version__}"


def test_help_lists_exactly_the_built_commands(cli):
    out = cli("--help").stdout
    for name in ("simulate", "extract", "export", "spectrum", "fit", "info"):
        assert f"  {name}" in out
    sim = cli("simulate", "--help").stdout
    assert "bridge" in sim and "voronoi" in sim and "vertex" in sim
    fit = cli("fit", "--help").stdout
    assert "cwt" in fit and "bridge" in fit


def test_help_imports_neither_numba_nor_cv2():
    code = (
        "import sys; from interfacelab.cli.main import run; sys.argv=['interfacelab','--help'];\n"
        "try:\n    run()\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('numba', 'cv2', 'h5py', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_python_dash_m_reports_errors_in_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "interfacelab", "info", str(tmp_path / "nope.h5")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.strip() == f"interfacelab: error: {tmp_path / 'nope.h5'}: no such file"
    assert out.stdout == ""


def test_unknown_option_is_one_line(cli):
    cli.fails("spectrum", "a.h5", "-o", "b.h5", "--bogus", match="No such option")

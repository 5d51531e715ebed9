"""The command surface: help, version, what is (and is not) offered."""

from __future__ import annotations

import subprocess
import sys

from interfacelab import __version__


def test_version(cli):
    assert cli("--version").stdout.strip() == f"interfacelab {__version__}"


def _listed_commands(help_text: str) -> set[str]:
    """The command names of a --help text's "Commands:" section."""
    section = help_text.split("Commands:", 1)[1]
    return {line.split()[0] for line in section.splitlines() if line.startswith("  ")}


def test_help_lists_exactly_the_built_commands(cli):
    assert _listed_commands(cli("--help").stdout) == {
        "simulate", "extract", "export", "spectrum", "fit", "info", "pipeline", "sweep",
    }
    assert _listed_commands(cli("simulate", "--help").stdout) == {"bridge", "voronoi", "vertex"}
    assert _listed_commands(cli("fit", "--help").stdout) == {"cwt", "bridge", "xi", "sharpening"}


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

"""Load a script of the repository (benchmarks/, docs/) as a module, for tests of its
functions: the scripts are run by hand, not installed with the package."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]


def load_script(relative: str, name: str | None = None) -> ModuleType:
    """The script at ``ROOT / relative`` (e.g. ``benchmarks/paper_scale.py``), executed as a
    fresh module named ``name`` (default: its file name)."""
    path = ROOT / relative
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module

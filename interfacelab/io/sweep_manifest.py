"""The files of a sweep folder that its readers share: the manifest and the done markers.

Kept in io, apart from :mod:`interfacelab.sweep.runner` (which runs the use cases of
:mod:`interfacelab.workflows`) so that reading a finished sweep
(:mod:`interfacelab.sweep.aggregate`, used by ``fit cwt DIR``) imports no runner.
"""

from __future__ import annotations

import json
from pathlib import Path

from interfacelab.errors import InputError

__all__ = ["DONE", "MANIFEST", "read_manifest"]

#: The sweep's manifest: the spec, and per run its parameters, seed, status, files, error.
MANIFEST = "manifest.json"
#: Written last in a run's folder: the run's result; its presence means the run is done.
DONE = "done.json"


def read_manifest(folder) -> dict:
    """The manifest of a sweep folder."""
    p = Path(folder) / MANIFEST
    if not p.is_file():
        raise InputError(f"{folder}: not a sweep folder (no {MANIFEST})")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise InputError(f"{p}: not valid JSON ({e})") from None

"""Atomic output files: write to a temporary file beside the target, then rename.

A crash, an exception or Ctrl-C while writing leaves no partial output: only the
temporary file, which is removed.  Existing outputs are refused unless
``force`` is set, and this is checked before any work is done (:func:`check_output`).
Missing parent folders of an output are created.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from interfacelab.errors import InputError


def check_output(path: str | os.PathLike, *, force: bool = False, option: str = "output") -> Path:
    """Check that ``path`` may be written; return it as a Path.

    Raises
    ------
    InputError
        If the file exists and ``force`` is False, or its folder does not exist.
    """
    p = Path(path)
    if p.exists() and not force:
        raise InputError(f"{p}: output exists; pass --force to overwrite it", option=option)
    if p.exists() and p.is_dir():
        raise InputError(f"{p}: output is a directory", option=option)
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{p}: {parent} is not a folder", option=option)
            break
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary path; on success rename it onto ``path``, else delete it."""
    target = check_output(path, force=force)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        if target.exists() and not force:  # appeared while we worked
            raise InputError(f"{target}: output exists; pass --force to overwrite it")
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()

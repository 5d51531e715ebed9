"""Atomic output files: write to a temporary file beside the target, then rename.

A crash, an exception or Ctrl-C while writing leaves no partial output: only the
temporary file, which is removed.  Existing outputs are refused unless
``force`` is set, and this is checked before any work is done (:func:`check_output`).
Missing parent folders of an output are created.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.signals import note_written


def check_output(path: str | os.PathLike, *, force: bool = False, option: str = "output") -> Path:
    """Check that ``path`` may be written; return it as a Path.

    Raises
    ------
    InputError
        If the file exists and ``force`` is False, a folder on its path is a file, or the
        nearest existing folder on its path may not be written.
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
            _probe_folder(p, parent, option)
            break
    return p


def _probe_folder(p: Path, folder: Path, option: str) -> None:
    """Refuse ``p`` now, before any work is done, when ``folder`` (the nearest existing
    folder on its path) takes no new files: a trial file is created there and removed."""
    what = f"write in {folder}" if folder == p.parent else f"create the folder {p.parent}"
    probe = folder / f".{p.name}.probe-{os.getpid()}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return
    except PermissionError:
        raise InputError(f"{p}: cannot {what} (permission denied)", option=option) from None
    except OSError as e:
        raise InputError(f"{p}: cannot {what} ({e.strerror})", option=option) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary path; on success rename it onto ``path``, else delete it.

    The output is held (:class:`~interfacelab.io.lock.OutputLock`) while it is written,
    so a second process writing the same output is refused with the first one's PID.  A
    write that fails for lack of space, or of permission, ends in one clean line
    (:class:`~interfacelab.errors.InputError`), with nothing left behind.
    """
    from interfacelab.io.lock import OutputLock

    target = check_output(path, force=force)
    make_folder(target)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    with OutputLock(target):
        remove_stale_temporaries(target)  # left by a process that was killed
        try:
            yield tmp
            if target.exists() and not force:  # appeared while we worked
                raise InputError(f"{target}: output exists; pass --force to overwrite it")
            os.replace(tmp, target)
            note_written(target)
        except OSError as e:
            raise_write_error(e, target, written=tmp)
            raise
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()


def write_json(path: str | os.PathLike, data, *, force: bool = False) -> Path:
    """Write ``data`` as indented JSON (NaN and infinities as null) to ``path`` atomically.

    A full disk, a killed process or a refused output leaves the previous file intact and
    no temporary file behind (:func:`atomic_path`).
    """
    import json

    from interfacelab._json import jsonable

    with atomic_path(path, force=force) as tmp:
        tmp.write_text(json.dumps(jsonable(data), indent=1, sort_keys=True) + "\n")
    return Path(path)


def make_folder(p: Path) -> None:
    """Create the folder of output ``p``; one clean line if that, or writing in it, fails."""
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except PermissionError:
        raise InputError(
            f"{p}: cannot create the folder {p.parent} (permission denied)", option="output"
        ) from None
    except OSError as e:
        raise InputError(f"{p}: cannot create the folder {p.parent} ({e.strerror})") from None
    if not os.access(p.parent, os.W_OK):
        raise InputError(f"{p}: cannot write in {p.parent} (permission denied)", option="output")


def raise_write_error(e: BaseException, p: Path, written: Path | None = None) -> None:
    """Raise a failed write of ``p`` again as one clean line where it is the user's to fix
    (a full disk, a file-size limit, no permission); return for anything else."""
    from interfacelab.errors import DiskFullError
    from interfacelab.limits import disk_full_message, is_disk_full

    if isinstance(e, InputError | KeyboardInterrupt):
        return
    if is_disk_full(e):
        raise DiskFullError(disk_full_message(p, written=written)) from None
    if isinstance(e, PermissionError) or "Permission denied" in str(e) or "errno = 13" in str(e):
        raise InputError(f"{p}: cannot write it (permission denied)", option="output") from None


def remove_stale_temporaries(target: str | os.PathLike) -> list[Path]:
    """Delete the temporary files of ``target`` that processes no longer running left behind.

    A process killed while writing (SIGKILL, a crash, power loss) cannot remove its
    temporary file ``.NAME.tmp-PID`` (or ``.STEM.tmp-PID.SUFFIX``); the next run writing
    ``target`` removes those whose PID is not a running process.  Temporaries of running
    processes are kept.

    Returns
    -------
    list of Path
        The files removed.
    """
    t = Path(target)
    name, stem, suffix = (re.escape(v) for v in (t.name, t.stem, t.suffix))
    pattern = re.compile(rf"\.(?:{name}\.tmp-(\d+)|{stem}\.tmp-(\d+){suffix})")
    removed = []
    try:
        names = [e.name for e in os.scandir(t.parent) if e.name.startswith(".")]
    except OSError:
        return removed
    for entry in names:
        m = pattern.fullmatch(entry)
        if m is None:
            continue
        pid = int(m.group(1) or m.group(2))
        if pid == os.getpid() or _running(pid):
            continue
        with contextlib.suppress(OSError):
            (t.parent / entry).unlink()
            removed.append(t.parent / entry)
    return removed


def _running(pid: int) -> bool:
    """Whether a process ``pid`` exists (one of another user counts)."""
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError, ValueError):
        return False
    except PermissionError:
        return True
    return True

"""Bounds checked before any work: memory and disk space.

Every size-like option of a command (samples, points, frames, grid points, a smoothing
width) is checked against a sane range (:mod:`interfacelab.validation`) and here against
the memory and disk the work would need, so that an absurd value ends in one line naming
the option and the limit instead of a hang, a runaway allocation or a file that fills
the disk.
"""

from __future__ import annotations

import os
import resource
import shutil
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.validation import flag

#: Fraction of the available memory one command may plan to allocate.
MEMORY_FRACTION = 0.5
#: Disk space kept free beyond what a file is estimated to need (bytes).
DISK_MARGIN = 64 << 10


def available_memory() -> int:
    """Bytes of memory this process may use: the smaller of free RAM and RLIMIT_AS."""
    avail = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            avail = 8 << 30
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        avail = min(avail, int(soft))
    return int(avail)


def check_memory(nbytes: float, what: str, option: str | None = None) -> None:
    """Raise if ``nbytes`` exceeds the share of the available memory one command may use.

    ``what`` says what would be allocated ("1e12 samples of 1000 points"), ``option``
    which option to lower.
    """
    limit = MEMORY_FRACTION * available_memory()
    if nbytes > limit:
        hint = f"; lower --{flag(option)}" if option else ""
        raise InputError(
            f"{what} would need {human_bytes(nbytes)} of memory, more than the "
            f"{human_bytes(limit)} this command may use{hint}",
            option=option,
        )


def human_bytes(n: float) -> str:
    """``n`` bytes as "12.3 MB" (decimal units)."""
    n = float(n)
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} PB"  # pragma: no cover


def file_size_limit() -> int | None:
    """The process's file-size limit (RLIMIT_FSIZE) in bytes, or None if unlimited."""
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    return None if soft == resource.RLIM_INFINITY else int(soft)


def free_space(path) -> int:
    """Bytes that may still be written to a file at ``path``.

    The smaller of the free space of its file system and what RLIMIT_FSIZE still allows
    the file to grow (its current size counted).
    """
    p = Path(path)
    folder = p.parent if not p.is_dir() else p
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        free = 1 << 62
    limit = file_size_limit()
    if limit is not None:
        size = p.stat().st_size if p.is_file() else 0
        free = min(free, max(limit - size, 0))
    return int(free)


def disk_full_message(path, need: float | None = None, *, written=None) -> str:
    """One line for a write of ``path`` that failed for lack of space (ENOSPC, EFBIG,
    quota); ``written``: the file actually being written (a temporary one), if another."""
    p = Path(path)
    have = free_space(written if written is not None else p)
    limit = file_size_limit()
    folder = p.parent if str(p.parent) else Path(".")
    try:
        disk = shutil.disk_usage(folder if folder.exists() else ".").free
    except OSError:
        disk = have
    if limit is not None and have < disk:
        text = f"{p}: the file-size limit (ulimit -f, {human_bytes(limit)}) is reached"
        text += f" ({human_bytes(have)} left)"
    else:
        text = f"{p}: the disk is full ({human_bytes(have)} free)"
    if need is not None:
        text += f"; about {human_bytes(need)} more is needed"
    return text


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` (an OSError or an HDF5 error) reports a full disk or a size limit."""
    import errno

    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
        return True
    text = str(exc)
    return any(
        s in text
        for s in ("No space left", "File too large", "Disk quota", "errno = 28", "errno = 27")
    )

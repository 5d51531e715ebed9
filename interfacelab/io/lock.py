"""One writer per output: a lock file beside it, holding the writer's PID.

``.NAME.lock`` next to output ``NAME`` is locked with ``flock`` for as long as a process
writes the output; a second writer is refused with the first one's PID, and a reader can
tell a file being written from a damaged one (:func:`writer_pid`).  The kernel releases
the lock when the process dies, however it dies, so a stale lock file never blocks
anyone.

A streaming writer can also ask the lock file to hold a small *reserve* of disk space:
when the disk fills up during a run, the reserve is given back so that the file can
still be closed cleanly around its last complete frame (:meth:`OutputLock.free_reserve`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.limits import free_space, human_bytes

#: Disk space a streaming writer keeps in reserve (bytes).
RESERVE = 2 << 20


def lock_path(path) -> Path:
    """The lock file of output ``path``."""
    p = Path(path)
    return p.with_name(f".{p.name}.lock")


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).split(b"\n", 1)[0]
        return int(text) if text.strip() else None
    except (OSError, ValueError):
        return None


def writer_pid(path) -> int | None:
    """PID of the process writing ``path`` now, or None if no process is writing it."""
    lock = lock_path(path)
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                return _read_pid(fd) or -1
            return None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def busy_message(path, pid: int | None) -> str:
    who = f"PID {pid}" if pid and pid > 0 else "another process"
    return (
        f"{path}: being written by another interfacelab process ({who}); "
        "wait for it to finish or stop it"
    )


class OutputLock:
    """Exclusive right to write ``path``: ``with OutputLock(path): ...``.

    Parameters
    ----------
    path : path-like
        The output file.
    reserve : int
        Bytes of disk space to hold in the lock file until :meth:`free_reserve` (0: none).
    """

    def __init__(self, path, *, reserve: int = 0):
        self.path = Path(path)
        self.lock = lock_path(self.path)
        self.reserve = int(reserve)
        self.fd: int | None = None
        self._head = 0

    def acquire(self) -> OutputLock:
        """Take the lock; raise :class:`InputError` naming the other writer's PID if held."""
        while True:
            try:
                fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o644)
            except PermissionError:
                raise InputError(
                    f"{self.path}: cannot write in {self.path.parent} (permission denied)",
                    option="output",
                ) from None
            except OSError as e:
                raise InputError(
                    f"{self.path}: cannot write in {self.path.parent} ({e.strerror})",
                    option="output",
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                pid = _read_pid(fd)
                os.close(fd)
                if e.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise InputError(busy_message(self.path, pid), option="output") from None
                raise
            # The previous holder may have removed the lock file while we opened it.
            try:
                same = os.stat(self.lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self.fd = fd
        head = f"{os.getpid()}\n".encode()
        os.ftruncate(fd, 0)
        os.pwrite(fd, head, 0)
        self._head = len(head)
        if self.reserve:
            self._hold_reserve()
        return self

    def _hold_reserve(self) -> None:
        # at most an eighth of what may still be written: a small disk keeps a small reserve
        size = min(self.reserve, free_space(self.lock) // 8)
        if size <= 0:
            return
        try:
            os.posix_fallocate(self.fd, self._head, size)
        except OSError as e:
            if e.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
                self.release()
                raise InputError(
                    f"{self.path}: the disk is full (less than {human_bytes(size)} free)",
                    option="output",
                ) from None
            # a file system without fallocate: write the reserve
            with contextlib.suppress(OSError):
                os.pwrite(self.fd, bytes(size), self._head)

    def free_reserve(self) -> None:
        """Give the reserved disk space back (when the disk is full)."""
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(self.fd, self._head)

    def release(self) -> None:
        """Remove the lock file and drop the lock."""
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.lock)
        os.close(self.fd)
        self.fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()

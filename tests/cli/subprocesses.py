"""The command in a subprocess, optionally under a file-size limit; none left behind."""

from __future__ import annotations

import resource
import signal
import subprocess
import sys


def file_size_limit(nbytes: int):
    """preexec_fn: ``ulimit -f`` of ``nbytes`` with SIGXFSZ ignored (no root needed)."""

    def set_limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return set_limit


def run_cli(*args, limit: int | None = None, timeout: float = 120.0):
    """Run ``interfacelab ARGS`` in a subprocess and wait for it: (code, stdout, stderr)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "interfacelab", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=file_size_limit(limit) if limit else None,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, out, err

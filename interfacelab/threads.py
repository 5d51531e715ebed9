"""How many Numba threads a run uses, and how idle threads wait (no model code).

Every command and API call that runs parallel kernels takes its thread count from here
(docs/performance.md has the measurements behind the policy):

* **An explicit count** (``--threads N``, ``threads=N``) is used as given; it must lie in
  1 .. :func:`thread_limit`.
* **The default** (:func:`default_threads`) is the number of cores this process may use,
  less the cores that other processes keep busy when the run starts, and at least 1.
  "May use" is the smallest of this process's CPU affinity (``os.sched_getaffinity``;
  SLURM and taskset restrict it), ``NUMBA_NUM_THREADS``, ``SLURM_CPUS_PER_TASK`` and
  ``OMP_NUM_THREADS`` (each when set).  "Busy" is the number of other processes running
  right now (``/proc/loadavg``'s runnable count, less this process), no more than the
  one-minute load average: a parallel step waits at every barrier for its slowest
  thread, so a thread that shares its core with another process makes the whole step
  several times slower than one thread alone (measured 0.1x to 0.6x).  Results do not
  depend on the thread count, bit for bit, so the default changes speed only.
* **Idle threads sleep** (:func:`configure_threading`): unless the environment says
  otherwise, OpenMP threads wait passively (``OMP_WAIT_POLICY=PASSIVE``), so a run's
  threads between two parallel regions do not spin on cores other processes need.

The functions read the environment and ``/proc`` and nothing else; none changes Numba's
state except :func:`configure_threading` and :func:`using_threads`.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator, Mapping

from interfacelab.errors import InputError

#: Environment variables that cap the default thread count when set to a positive integer.
CAP_VARIABLES = ("NUMBA_NUM_THREADS", "SLURM_CPUS_PER_TASK", "OMP_NUM_THREADS")

#: Wait policy given to OpenMP threads unless ``OMP_WAIT_POLICY`` is set.
DEFAULT_WAIT_POLICY = "PASSIVE"


def _positive_int(text: str | None) -> int | None:
    """``text`` as an integer >= 1, or None (unset, empty or not a positive integer).

    ``SLURM_CPUS_PER_TASK`` and ``OMP_NUM_THREADS`` may hold lists ("4,2": nested levels);
    the first entry counts.
    """
    if text is None:
        return None
    head = text.strip().split(",")[0].strip()
    try:
        value = int(head)
    except ValueError:
        return None
    return value if value >= 1 else None


def affinity_cores() -> int:
    """Cores this process may run on: ``len(os.sched_getaffinity(0))``, else ``os.cpu_count()``."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def allowed_threads(environ: Mapping[str, str] | None = None, cores: int | None = None) -> int:
    """Most threads a run may use by default: ``cores`` (the CPU affinity when None),
    capped by each of :data:`CAP_VARIABLES` that ``environ`` (``os.environ`` when None)
    sets to a positive integer."""
    env = os.environ if environ is None else environ
    n = affinity_cores() if cores is None else max(1, int(cores))
    for name in CAP_VARIABLES:
        cap = _positive_int(env.get(name))
        if cap is not None:
            n = min(n, cap)
    return n


def busy_cores(loadavg: str | None = None) -> int:
    """Cores other processes keep busy now, from a ``/proc/loadavg`` line.

    The line reads ``"L1 L5 L15 R/T PID"``: R tasks runnable this instant (this process
    among them) and the one-minute load average L1.  Busy cores are ``R - 1`` (the
    others running now), at most ``round(L1)`` (so a burst of short tasks does not count
    fully); 0 when the line cannot be read (no ``/proc``: nothing is assumed busy).
    """
    if loadavg is None:
        try:
            with open("/proc/loadavg") as fh:
                loadavg = fh.read()
        except OSError:
            return 0
    try:
        fields = loadavg.split()
        load1 = float(fields[0])
        running = int(fields[3].split("/")[0])
    except (IndexError, ValueError):
        return 0
    if not math.isfinite(load1):
        return 0
    return max(0, min(running - 1, int(round(load1))))


def default_threads(
    environ: Mapping[str, str] | None = None,
    cores: int | None = None,
    loadavg: str | None = None,
) -> int:
    """Threads a run uses when none are asked for: allowed less busy, at least 1.

    Parameters
    ----------
    environ : mapping, optional
        The environment (``os.environ``); see :func:`allowed_threads`.
    cores : int, optional
        Cores of the CPU affinity (read when None).
    loadavg : str, optional
        A ``/proc/loadavg`` line (read when None); see :func:`busy_cores`.
    """
    allowed = allowed_threads(environ, cores)
    return max(1, min(allowed, allowed - busy_cores(loadavg)))


def thread_limit() -> int:
    """Largest thread count Numba can use in this process (its pool, ``NUMBA_NUM_THREADS``)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def resolve_threads(threads: int | None, option: str = "threads") -> int:
    """``threads`` checked against 1 .. :func:`thread_limit`, or the default when None.

    Raises
    ------
    InputError
        Naming ``option`` when ``threads`` is not an integer in that range.
    """
    top = thread_limit()
    if threads is None:
        return min(default_threads(), top)
    integral = isinstance(threads, int) and not isinstance(threads, bool)
    if isinstance(threads, float) and math.isfinite(threads) and threads == int(threads):
        integral = True
    if not integral:
        raise InputError(
            f"--{option} must be an integer in 1..{top}; got {threads!r}", option=option
        )
    n = int(threads)
    if not 1 <= n <= top:
        raise InputError(f"--{option} must lie in 1..{top}; got {n}", option=option)
    return n


def configure_threading(environ: dict | None = None) -> None:
    """Let idle OpenMP threads sleep: set ``OMP_WAIT_POLICY`` to :data:`DEFAULT_WAIT_POLICY`
    in ``environ`` (``os.environ``) unless it is set.  It takes effect when the OpenMP
    runtime starts, at the first parallel kernel of the process; later calls change
    nothing."""
    env = os.environ if environ is None else environ
    env.setdefault("OMP_WAIT_POLICY", DEFAULT_WAIT_POLICY)


@contextlib.contextmanager
def using_threads(threads: int | None, option: str = "threads") -> Iterator[int]:
    """Run the block with :func:`resolve_threads` (``threads``) Numba threads; restore the
    previous count afterwards.  Yields the count used."""
    n = resolve_threads(threads, option)
    configure_threading()  # before the thread pool starts
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield n
    finally:
        numba.set_num_threads(old)


@contextlib.contextmanager
def using_default_threads() -> Iterator[int]:
    """For an API call: :func:`using_threads` (None) when the caller has not chosen a
    thread count, else the caller's count, untouched.

    "Not chosen" is Numba's start-up state, ``numba.get_num_threads()`` equal to its pool
    size; after ``numba.set_num_threads(n)`` with a smaller ``n`` the call runs on ``n``.
    Yields the count used.
    """
    import numba

    configure_threading()  # before numba.get_num_threads() starts the thread pool
    if numba.get_num_threads() != thread_limit():
        yield numba.get_num_threads()
        return
    with using_threads(None) as n:
        yield n

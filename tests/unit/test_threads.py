"""The thread-count policy of ``interfacelab.threads``: explicit counts, the default from
CPU affinity, environment caps and busy cores, and the OpenMP wait policy."""

import numba
import pytest

from interfacelab import threads as th
from interfacelab.errors import InputError

IDLE = "0.00 0.01 0.05 1/300 4242"  # only this process runnable


def test_allowed_threads_caps():
    assert th.allowed_threads({}, cores=16) == 16
    assert th.allowed_threads({"SLURM_CPUS_PER_TASK": "4"}, cores=16) == 4
    assert th.allowed_threads({"OMP_NUM_THREADS": "2,1"}, cores=16) == 2  # nested: first
    assert th.allowed_threads({"NUMBA_NUM_THREADS": "3", "OMP_NUM_THREADS": "8"}, cores=16) == 3
    # a cap above the cores does not raise the count; unusable values are ignored
    assert th.allowed_threads({"SLURM_CPUS_PER_TASK": "64"}, cores=16) == 16
    for bad in ("", "0", "-2", "four", " "):
        assert th.allowed_threads({"OMP_NUM_THREADS": bad}, cores=8) == 8
    assert th.allowed_threads({}, cores=0) == 1


def test_busy_cores_from_loadavg():
    assert th.busy_cores(IDLE) == 0
    # two others running now, load 2.1: 2 busy
    assert th.busy_cores("2.10 1.50 0.80 3/310 99") == 2
    # a burst of runnable tasks with a low load average counts as the average
    assert th.busy_cores("0.40 0.30 0.20 6/310 99") == 0
    assert th.busy_cores("1.60 0.30 0.20 6/310 99") == 2
    # a high average from a run that has ended: nothing is running now
    assert th.busy_cores("5.00 4.00 3.00 1/310 99") == 0
    for bad in ("", "garbage", "nan nan nan 3/4 1", "1.0 1.0 1.0 x/4 1"):
        assert th.busy_cores(bad) == 0


def test_default_threads():
    assert th.default_threads({}, cores=2, loadavg=IDLE) == 2
    # the other core busy: one thread, never zero
    assert th.default_threads({}, cores=2, loadavg="1.00 1.00 1.00 2/300 1") == 1
    assert th.default_threads({}, cores=2, loadavg="7.00 6.00 5.00 8/300 1") == 1
    assert th.default_threads({}, cores=16, loadavg="3.20 3.00 3.00 4/300 1") == 13
    assert th.default_threads({"SLURM_CPUS_PER_TASK": "4"}, cores=16, loadavg=IDLE) == 4
    assert th.default_threads({"SLURM_CPUS_PER_TASK": "4"}, cores=16, loadavg="2 2 2 3/9 1") == 2


def test_resolve_threads_explicit_and_errors():
    top = th.thread_limit()
    assert top == numba.config.NUMBA_NUM_THREADS
    assert th.resolve_threads(1) == 1
    assert th.resolve_threads(top) == top
    assert 1 <= th.resolve_threads(None) <= top
    with pytest.raises(InputError, match=rf"^--threads must lie in 1\.\.{top}; got 0$") as exc:
        th.resolve_threads(0)
    assert exc.value.option == "threads"
    with pytest.raises(InputError, match=rf"got {top + 1}$"):
        th.resolve_threads(top + 1)
    with pytest.raises(InputError, match=r"^--jobs must be an integer"):
        th.resolve_threads(1.5, option="jobs")
    with pytest.raises(InputError, match="must be an integer"):
        th.resolve_threads(True)


def test_configure_threading_keeps_a_set_policy():
    env = {}
    th.configure_threading(env)
    assert env == {"OMP_WAIT_POLICY": "PASSIVE"}
    env = {"OMP_WAIT_POLICY": "ACTIVE"}
    th.configure_threading(env)
    assert env == {"OMP_WAIT_POLICY": "ACTIVE"}


def test_using_threads_sets_and_restores():
    old = numba.get_num_threads()
    with th.using_threads(1) as n:
        assert n == 1 and numba.get_num_threads() == 1
    assert numba.get_num_threads() == old
    with pytest.raises(InputError):
        with th.using_threads(0):
            pass
    assert numba.get_num_threads() == old


def test_using_default_threads_respects_a_chosen_count():
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(th.thread_limit())
        with th.using_default_threads() as n:  # nothing chosen: the policy's default
            assert 1 <= n <= th.thread_limit() and numba.get_num_threads() == n
        assert numba.get_num_threads() == th.thread_limit()
        if th.thread_limit() > 1:
            numba.set_num_threads(1)  # chosen by the caller: kept
            with th.using_default_threads() as n:
                assert n == 1 and numba.get_num_threads() == 1
    finally:
        numba.set_num_threads(old)

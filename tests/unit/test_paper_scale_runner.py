"""benchmarks/paper_scale.py's runner: a failed run or a stop signal ends the other workers
at once, instead of waiting hours for the runs in flight, and leaves no process behind."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from tests.scripts import load_script

#: How long a "long" job sleeps: far longer than the tests wait, so a runner that waited
#: for it would be caught by the bound below.
LONG = 120.0


@pytest.fixture()
def ps(monkeypatch):
    mod = load_script("benchmarks/paper_scale.py", "paper_scale")
    monkeypatch.setattr(mod, "run_job", fake_job)
    yield mod
    for child in multiprocessing.active_children():  # never leave one behind
        child.kill()


def fake_job(job: dict) -> dict:
    if job["name"] == "bad":
        time.sleep(0.5)
        raise RuntimeError("the run failed")
    time.sleep(job["sleep"])
    return dict(name=job["name"], t=1.0, hmc_dt=0.01, acceptance=0.9, core_hours=0.0)


def run_timed(ps, jobs, after=None):
    """run_all on 2 workers: whether every job finished, and the wall time; ``after`` =
    (delay, function, *args) is called from a timer while it runs."""
    timer = None
    if after is not None:
        timer = threading.Timer(after[0], after[1], after[2:])
        timer.start()
    t0 = time.perf_counter()
    try:
        ok = ps.run_all(jobs, 2, Path("WORK"))
    finally:
        if timer is not None:
            timer.cancel()
    return ok, time.perf_counter() - t0


def test_every_job_finishes(ps, capsys):
    jobs = [dict(name=f"j{i}", sleep=0.1) for i in range(4)]
    ok, _ = run_timed(ps, jobs)
    assert ok
    out = capsys.readouterr().out
    assert all(f"j{i}: t = 1" in out for i in range(4))
    assert multiprocessing.active_children() == []


def test_a_failed_run_ends_the_others(ps, capsys):
    jobs = [dict(name="long", sleep=LONG), dict(name="bad"), dict(name="queued", sleep=LONG)]
    ok, wall = run_timed(ps, jobs)
    assert not ok
    assert wall < LONG / 4  # the running job was not waited for
    err = capsys.readouterr().err
    assert "bad: failed: RuntimeError: the run failed (the other runs were stopped" in err
    assert multiprocessing.active_children() == []


def test_sigterm_ends_the_workers_and_the_handler_is_restored(ps, capsys):
    before = signal.getsignal(signal.SIGTERM)
    jobs = [dict(name="a", sleep=0.1), dict(name="long", sleep=LONG), dict(name="l2", sleep=LONG)]
    ok, wall = run_timed(ps, jobs, after=(2.0, os.kill, os.getpid(), signal.SIGTERM))
    assert not ok
    assert wall < LONG / 4
    captured = capsys.readouterr()
    assert "a: t = 1" in captured.out
    assert "stopped (SIGTERM): the unfinished runs' files are in WORK" in captured.err
    assert multiprocessing.active_children() == []
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_worker_killed_from_outside_ends_the_run(ps, capsys):
    jobs = [dict(name="long", sleep=LONG), dict(name="l2", sleep=LONG)]

    def kill_a_worker():
        children = multiprocessing.active_children()
        if children:
            os.kill(children[0].pid, signal.SIGTERM)

    ok, wall = run_timed(ps, jobs, after=(2.0, kill_a_worker))
    assert not ok
    assert wall < LONG / 4
    assert "failed: BrokenProcessPool" in capsys.readouterr().err
    assert multiprocessing.active_children() == []

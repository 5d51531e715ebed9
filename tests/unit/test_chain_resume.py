"""The chain's ``keep_done`` (a sweep's retried task, benchmarks/paper_scale.py's rerun):
a simulation file with frames is resumed, and when the resume fails the file is kept as it
was.  Before, any error of the resume (an interrupt, other parameters, another writer) made
the chain delete the file and start the run again from step 0."""

from __future__ import annotations

import h5py
import pytest

from interfacelab.errors import InputError
from interfacelab.workflows.chain import run_chain

RUN = dict(length=6.0, kt=0.005, gamma0=0.02, dt=0.01, steps=400, save_every=100, seed=3)


def frames(path) -> int:
    with h5py.File(path, "r") as f:
        return int(f["snapshots/time"].shape[0])


def chain(path, **simulate):
    return run_chain(
        "voronoi",
        {"simulation": path},
        simulate=dict(RUN, **simulate),
        extract=False,
        keep_done=True,
        progress=False,
    )


def test_a_finished_run_is_extended_by_resume(tmp_path):
    path = tmp_path / "run.h5"
    chain(path)
    before = frames(path)
    chain(path, steps=800)
    assert frames(path) == before + 4


def test_a_failed_resume_keeps_the_file(tmp_path):
    path = tmp_path / "run.h5"
    chain(path)
    before = path.read_bytes()
    with pytest.raises(InputError, match="seed"):
        chain(path, seed=4, steps=800)  # other parameters: the resume refuses
    assert path.read_bytes() == before  # not deleted and run again with seed 4


def test_a_file_without_a_checkpoint_is_started_again(tmp_path):
    path = tmp_path / "run.h5"
    path.write_bytes(b"")  # killed before its HDF5 file was complete
    chain(path)
    assert frames(path) == 5

"""Use cases of ``interfacelab export`` and ``interfacelab info``."""

from __future__ import annotations

from interfacelab.errors import InputError
from interfacelab.extract.points import points_from_interfaces
from interfacelab.io.atomic import check_output
from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum, summarize
from interfacelab.io.points import write_points_csv, write_spectrum_csv


def export_file(input, output, *, force: bool = False) -> dict:
    """Interfaces, or the mean spectrum, of a file as CSV (``interfacelab export``)."""

    check_output(output, force=force)
    meta = read_meta(input)
    if "interfaces" in meta.groups:
        data, _ = read_interfaces(input)
        write_points_csv(output, points_from_interfaces(data), force=force)
        return {"output": str(output), "kind": "interfaces", "rows": data.n_points}
    if "spectrum" in meta.groups:
        s = read_spectrum(input)
        write_spectrum_csv(output, s.q, s.hk2_mean, s.hk2_err, force=force)
        return {"output": str(output), "kind": "spectrum", "rows": int(s.q.size)}
    raise InputError(f"{input}: has neither /interfaces nor /spectrum; nothing to export")


def info_file(input) -> dict:
    """Summary of any interfacelab file (``interfacelab info``)."""

    return summarize(input)

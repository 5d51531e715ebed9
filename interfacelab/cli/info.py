"""``interfacelab info``: summarise any interfacelab file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import JSON_HELP, emit, warn


def info(
    file: Annotated[Path, typer.Argument(metavar="FILE", help="Any interfacelab HDF5 file.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Format version, groups, frames, parameters and provenance of FILE."""
    from interfacelab.workflows.files import info_file

    res = info_file(file)
    lines = [
        f"{res['file']}: interfacelab format {res['format_version']}, "
        f"groups {', '.join(res['groups'])}, {res['frames']} frames",
        f"  created {res.get('created')} by {res.get('software_version')}",
    ]
    if "interfaces" in res:
        i = res["interfaces"]
        lines.append(
            f"  interfaces: {i['polylines']} polylines, {i['points']} points "
            f"({i['periodic']} periodic, {i['open']} open), units {i.get('units')}, "
            f"source {i.get('source')}"
        )
        if "frames_found" in i:
            miss = i["missing_frames"]
            lines.append(
                f"  frames with an interface: {i['frames_found']} of {res['frames']}"
                + (f"; missing: {', '.join(str(m) for m in miss[:20])}" if miss else "")
            )
    if "snapshots" in res:
        s = res["snapshots"]
        lines.append(
            f"  snapshots: {s['frames']} frames of {s['n_cells']} cells ({s.get('model')}, "
            f"{s.get('dynamics')}, tension {s.get('tension_convention')}), steps {s['steps']}"
            + (
                f"; start re-typed {s['start_retypings']} time(s): its relaxation had left "
                f"{s.get('start_islands')} cell(s) cut off from their strip"
                if s.get("start_retypings")
                else ""
            )
        )
    if "spectrum" in res:
        s = res["spectrum"]
        lines.append(
            f"  spectrum: {s['modes']} modes from {s['rows']} interfaces, n = {s.get('n_points')}, "
            f"L = {s.get('length')}, detrend {s.get('detrend')}"
        )
    if res["parameters"]:
        lines.append(
            "  parameters: " + ", ".join(f"{k}={v}" for k, v in sorted(res["parameters"].items()))
        )
    cl = res["provenance"].get("command_line")
    if cl:
        lines.append(f"  command: {cl}")
    emit(res, as_json, lines)
    warn(res.get("warnings", []), as_json)

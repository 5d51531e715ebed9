"""HOOMD-blue GSD trajectories (the ``gsd`` package): cell snapshots in and out.

GSD's HOOMD schema stores per frame ``configuration/step``, ``configuration/box``
``[Lx, Ly, Lz, xy, xz, yz]``, ``configuration/dimensions``, and per particle
``particles/position`` (float32, in a box centred on the origin, ``[-L/2, L/2)``),
``particles/typeid`` and the type names ``particles/types``.  interfacelab reads 2-D
square boxes without tilt (``dimensions = 2``, ``Lx = Ly``, ``xy = xz = yz = 0``) and
shifts the positions by ``+L/2`` into its own ``[0, L)`` convention, so that the same
seeds give the same Voronoi tessellation.

Files written by :func:`write_gsd` (``interfacelab export SIM.h5 -o traj.gsd``) hold,
besides the schema's chunks, HOOMD-style logged quantities under ``log/``:

``log/particles/interfacelab/area`` (N,) float64
    Each cell's area [cell units squared].
``log/particles/interfacelab/position`` (N, 2) float64
    The cell centres as the simulation file holds them ([0, L) convention), because
    ``particles/position`` is float32 and would lose the last digits.
``log/interfacelab/time`` (1,) float64
    The simulation time of the frame [tau].
``log/interfacelab/vertices`` (V, 2) float64, ``log/interfacelab/cell_vertices`` (N, K)
int32, ``log/interfacelab/cell_counts`` (N,) int32
    Vertex model only: the network (vertices as the simulation file holds them, each
    cell's counter-clockwise vertex loop padded with -1), from which the interface is
    traced as for the simulation file.
``log/interfacelab/parameters`` (n,) uint8, first frame only
    The simulation's ``/parameters`` record as UTF-8 JSON.

:func:`read_gsd` uses these when present (the float64 positions only where they agree
with ``particles/position`` to float32 precision), so ``export -> GSD -> extract`` gives
exactly the interfaces of the simulation file.  ``particles/diameter`` is set to the
diameter of the disc of the cell's area, for viewers such as OVITO.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

#: The chunk names (without ``log/``) of the quantities interfacelab writes.
AREA = "particles/interfacelab/area"
POSITION = "particles/interfacelab/position"
TIME = "interfacelab/time"
VERTICES = "interfacelab/vertices"
CELL_VERTICES = "interfacelab/cell_vertices"
CELL_COUNTS = "interfacelab/cell_counts"
PARAMETERS = "interfacelab/parameters"
#: Type names written for cell types 0 and 1.
TYPE_NAMES = ("A", "B")
#: A mean area per particle within this relative distance of 1 is taken as unit density
#: (lengths are then not rescaled).
UNIT_AREA_RTOL = 1e-9


@dataclass(frozen=True)
class GsdFrames:
    """Frames of a GSD file as two-type cell snapshots, in interfacelab's conventions.

    Attributes
    ----------
    positions : (F, N, 2) float64 ndarray
        Particle positions in ``[0, L)`` (``+L/2`` from GSD's centred box), in cell units.
    types : (F, N) int64 ndarray
        0 for the first chosen type, 1 for the second.
    box : float
        Side L of the square box, in cell units.
    scale : float
        GSD length units per cell unit, ``sqrt(box area / N)``; 1.0 when the file's mean
        area per particle is 1 (within :data:`UNIT_AREA_RTOL`), and then nothing is scaled.
    step : (F,) int64 ndarray
        ``configuration/step``.
    time : (F,) float64 ndarray
        ``log/interfacelab/time`` when every frame has it, else the step.
    time_units : str
        ``"tau"`` (interfacelab's time) or ``"step"``.
    index : (F,) int64 ndarray
        Frame numbers in the file of the frames read.
    type_names : tuple of str
        The names of the two chosen types (typeids 0 and 1 here).
    type_ids : tuple of int
        Their typeids in the file.
    network : dict or None
        Vertex-model files written by interfacelab: ``vertices`` (F, V, 2) float64,
        ``cell_vertices`` (F, N, K) int64, ``cell_counts`` (F, N) int64, in cell units.
    parameters : dict
        The simulation's parameters when the file records them, else empty.
    exact_positions : bool
        True when the float64 positions of ``log/particles/interfacelab/position`` were used.
    warnings : tuple of str
    """

    positions: np.ndarray
    types: np.ndarray
    box: float
    scale: float
    step: np.ndarray
    time: np.ndarray
    time_units: str
    index: np.ndarray
    type_names: tuple
    type_ids: tuple
    network: dict | None
    parameters: dict
    exact_positions: bool
    warnings: tuple = field(default=())


def _open(p: Path):
    import gsd.hoomd

    if not p.exists():
        raise InputError(f"{p}: no such file")
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    try:
        return gsd.hoomd.open(str(p), "r")
    except (RuntimeError, OSError, ValueError, KeyError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{p}: not a readable HOOMD GSD file ({msg})") from None


def _check_box(p: Path, f: int, frame) -> float:
    """The side L of frame ``f``'s box, or one line naming what is not supported."""
    dims = int(frame.configuration.dimensions)
    lx, ly, lz, xy, xz, yz = (float(v) for v in frame.configuration.box)
    if dims != 2:
        raise InputError(
            f"{p}: frame {f} has a {dims}-D box (configuration/dimensions = {dims}); "
            "extract reads 2-D trajectories"
        )
    if xy != 0 or xz != 0 or yz != 0:
        raise InputError(
            f"{p}: frame {f} has a tilted box (xy = {xy:g}, xz = {xz:g}, yz = {yz:g}); "
            "extract reads square boxes without tilt"
        )
    if lx != ly:
        raise InputError(
            f"{p}: frame {f} has a rectangular box (Lx = {lx:g}, Ly = {ly:g}); extract "
            "reads square boxes (Lx = Ly)"
        )
    if not (math.isfinite(lx) and lx > 0):
        raise InputError(f"{p}: frame {f} has a box of side {lx:g}; it must be finite and > 0")
    return lx


def _choose_types(p: Path, names: list[str], types) -> tuple[int, int]:
    """The typeids of the two chosen types (typeids or names)."""
    listed = ", ".join(f"{i} ({n})" for i, n in enumerate(names)) or "none"
    chosen = tuple(types)
    if len(chosen) != 2:
        raise InputError(
            f"--types must name two particle types A,B; got {len(chosen)}", option="types"
        )
    ids = []
    for t in chosen:
        if isinstance(t, str) and not t.lstrip("-").isdigit():
            if t not in names:
                raise InputError(
                    f"{p}: has no particle type {t!r}; its types are {listed}", option="types"
                )
            ids.append(names.index(t))
        else:
            i = int(t)
            if not 0 <= i < len(names):
                raise InputError(
                    f"{p}: has no particle type {i}; its types are {listed}", option="types"
                )
            ids.append(i)
    if ids[0] == ids[1]:
        raise InputError(
            f"--types must name two different types; got {ids[0]} twice", option="types"
        )
    return ids[0], ids[1]


def _logged(frame, name: str):
    v = frame.log.get(name) if frame.log else None
    return None if v is None else np.asarray(v)


def _parameters(frame) -> dict:
    raw = _logged(frame, PARAMETERS)
    if raw is None:
        return {}
    try:
        out = json.loads(bytes(raw.astype(np.uint8)).decode("utf-8"))
    except (ValueError, UnicodeDecodeError):
        return {}
    return out if isinstance(out, dict) else {}


def read_gsd(path, *, types=(0, 1), frames: slice | None = None) -> GsdFrames:
    """Read (a slice of) the frames of a GSD file as two-type cell snapshots.

    Parameters
    ----------
    path : path-like
        A HOOMD-schema GSD file.
    types : pair of int or str
        The two particle types (typeids, or names from ``particles/types``) that become
        cell types 0 and 1.  Every particle must be of one of them.
    frames : slice, optional
        Frames to read (default all).

    Returns
    -------
    GsdFrames

    Raises
    ------
    InputError
        One line: not a GSD file, no frames, a box that is not 2-D, square and untilted
        (naming what is not), a box or particle count that changes between frames, a
        chosen type that the file does not have or that no particle has, particles of
        other types, non-finite positions.
    """
    p = Path(path)
    with _open(p) as traj:
        n_all = len(traj)
        if n_all == 0:
            raise InputError(f"{p}: has no frames")
        idx = np.arange(n_all, dtype=np.int64)[frames if frames is not None else slice(None)]
        if idx.size == 0:
            raise InputError(f"{p}: no frames selected (the file has {n_all})")
        first = traj[int(idx[0])]
        names = [str(t) for t in first.particles.types]
        a, b = _choose_types(p, names, types)
        params = _parameters(traj[0])
        box = None
        n = None
        pos, typ, step, tm, net = [], [], [], [], {"v": [], "cv": [], "cc": []}
        exact = []
        for f in idx.tolist():
            fr = first if f == int(idx[0]) else traj[f]
            side = _check_box(p, f, fr)
            if box is None:
                box = side
            elif side != box:
                raise InputError(
                    f"{p}: the box changes between frames (L = {box:g} in frame {idx[0]}, "
                    f"{side:g} in frame {f}); extract needs a fixed box"
                )
            n_f = int(fr.particles.N)
            if n is None:
                n = n_f
            elif n_f != n:
                raise InputError(
                    f"{p}: the number of particles changes between frames ({n} in frame "
                    f"{idx[0]}, {n_f} in frame {f})"
                )
            if [str(t) for t in fr.particles.types] != names:
                raise InputError(f"{p}: frame {f} has other particle types than frame {idx[0]}")
            tid = np.asarray(fr.particles.typeid, dtype=np.int64).reshape(-1)
            other = (tid != a) & (tid != b)
            if other.any():
                k = int(tid[other][0])
                name = names[k] if 0 <= k < len(names) else "?"
                raise InputError(
                    f"{p}: frame {f} has {int(other.sum())} particle(s) of type {k} ({name}) "
                    f"besides the chosen types {a} ({names[a]}) and {b} ({names[b]}); every "
                    "particle must be a cell of one of the two (--types)",
                    option="types",
                )
            typ.append(np.where(tid == a, 0, 1))
            xyz = np.asarray(fr.particles.position, dtype=np.float64).reshape(n, 3)
            shifted = xyz[:, :2] + box / 2.0
            logged = _logged(fr, POSITION)
            use = False
            if logged is not None and logged.shape == (n, 2):
                d = np.mod(logged, box) - shifted
                d -= box * np.round(d / box)
                use = bool(np.all(np.abs(d) <= 4 * np.finfo(np.float32).eps * max(box, 1.0)))
            exact.append(use)
            pos.append(logged.astype(np.float64) if use else shifted)
            step.append(int(fr.configuration.step))
            t = _logged(fr, TIME)
            tm.append(float(t.reshape(-1)[0]) if t is not None and t.size == 1 else None)
            verts = [_logged(fr, k) for k in (VERTICES, CELL_VERTICES, CELL_COUNTS)]
            if all(v is not None for v in verts):
                net["v"].append(verts[0].astype(np.float64))
                net["cv"].append(verts[1].astype(np.int64))
                net["cc"].append(verts[2].astype(np.int64))
    positions = np.stack(pos)
    if not np.all(np.isfinite(positions)):
        raise InputError(f"{p}: particles/position contains NaN or infinite values")
    types_arr = np.stack(typ).astype(np.int64)
    for k, tid in ((0, a), (1, b)):
        if not np.any(types_arr == k):
            raise InputError(
                f"{p}: no particle of type {tid} ({names[tid]}) in the frames read; "
                "--types must name the two populations",
                option="types",
            )
    warnings = []
    if any(exact) and not all(exact):
        warnings.append(
            f"{p}: log/{POSITION} disagrees with particles/position in some frames; "
            "the float32 positions were used there"
        )
    scale = 1.0
    area = box * box / n
    if abs(area - 1.0) > UNIT_AREA_RTOL:
        scale = math.sqrt(area)
    network = None
    if len(net["v"]) == idx.size:
        try:
            network = {
                "vertices": np.stack(net["v"]),
                "cell_vertices": np.stack(net["cv"]),
                "cell_counts": np.stack(net["cc"]),
            }
        except ValueError:
            network = None
            warnings.append(f"{p}: the vertex network changes shape between frames; ignored")
    if scale != 1.0:
        positions = positions / scale
        if network is not None:
            network["vertices"] = network["vertices"] / scale
    steps = np.asarray(step, dtype=np.int64)
    if all(t is not None for t in tm):
        time, units = np.asarray(tm, dtype=np.float64), "tau"
    else:
        time, units = steps.astype(np.float64), "step"
    return GsdFrames(
        positions=positions,
        types=types_arr,
        box=box / scale,
        scale=scale,
        step=steps,
        time=time,
        time_units=units,
        index=idx,
        type_names=(names[a], names[b]),
        type_ids=(a, b),
        network=network,
        parameters=params,
        exact_positions=bool(all(exact)),
        warnings=tuple(warnings),
    )


def _json_ready(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    return v


def write_gsd(
    path,
    positions,
    types,
    box: float,
    step,
    *,
    time=None,
    areas=None,
    network=None,
    parameters=None,
    force: bool = False,
) -> Path:
    """Write cell snapshots as a HOOMD-schema GSD file (atomically).

    Parameters
    ----------
    path : path-like
        Output ``.gsd`` file.
    positions : (F, N, 2) array_like of float64
        Cell centres in interfacelab's ``[0, L)`` convention [cell units]; stored shifted by
        ``-L/2`` (and wrapped) as float32 ``particles/position``, and unchanged as float64
        ``log/particles/interfacelab/position``.
    types : (N,) or (F, N) array_like of int
        Cell types 0 and 1 (``particles/typeid``; type names ``A`` and ``B``).
    box : float
        Side L of the periodic square box (``configuration/box = [L, L, 0, 0, 0, 0]``,
        ``dimensions = 2``).
    step : (F,) array_like of int
        ``configuration/step``.
    time : (F,) array_like of float, optional
        ``log/interfacelab/time``.
    areas : (F, N) array_like of float, optional
        ``log/particles/interfacelab/area``, and ``particles/diameter`` =
        ``2 sqrt(area / pi)``.
    network : dict, optional
        Vertex model: ``vertices`` (F, V, 2), ``cell_vertices`` (F, N, K) and
        ``cell_counts`` (F, N), logged under ``log/interfacelab/``.
    parameters : dict, optional
        Logged as UTF-8 JSON in the first frame (``log/interfacelab/parameters``).
    force : bool
        Overwrite an existing output.

    Returns
    -------
    Path
        The file written.
    """
    import gsd.hoomd

    from interfacelab.io.atomic import atomic_path

    pos = np.asarray(positions, dtype=np.float64)
    n_frames, n = pos.shape[0], pos.shape[1]
    t_all = np.asarray(types, dtype=np.int64)
    if t_all.ndim == 1:
        t_all = np.broadcast_to(t_all, (n_frames, n))
    steps = np.asarray(step, dtype=np.int64).reshape(n_frames)
    half = np.float32(box / 2.0)
    with atomic_path(path, force=force) as tmp, gsd.hoomd.open(str(tmp), "w") as out:
        for f in range(n_frames):
            fr = gsd.hoomd.Frame()
            fr.configuration.step = int(steps[f])
            fr.configuration.box = [box, box, 0.0, 0.0, 0.0, 0.0]
            fr.configuration.dimensions = 2
            fr.particles.N = n
            fr.particles.types = list(TYPE_NAMES)
            fr.particles.typeid = t_all[f].astype(np.uint32)
            xy = (np.mod(pos[f], box) - box / 2.0).astype(np.float32)
            xy[xy >= half] -= np.float32(box)  # float32 rounding onto +L/2
            fr.particles.position = np.column_stack([xy, np.zeros(n, np.float32)])
            fr.log[POSITION] = pos[f].copy()
            if areas is not None:
                a = np.asarray(areas[f], dtype=np.float64)
                fr.log[AREA] = a
                fr.particles.diameter = (2.0 * np.sqrt(np.maximum(a, 0.0) / np.pi)).astype(
                    np.float32
                )
            if time is not None:
                fr.log[TIME] = np.array([float(time[f])], dtype=np.float64)
            if network is not None:
                fr.log[VERTICES] = np.asarray(network["vertices"][f], np.float64)
                fr.log[CELL_VERTICES] = np.asarray(network["cell_vertices"][f], np.int32)
                fr.log[CELL_COUNTS] = np.asarray(network["cell_counts"][f], np.int32)
            if f == 0 and parameters:
                text = json.dumps({k: _json_ready(v) for k, v in parameters.items()})
                fr.log[PARAMETERS] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8).copy()
            out.append(fr)
    return Path(path)

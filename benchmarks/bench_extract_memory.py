"""Peak memory of ``interfacelab extract`` on a long TIFF stack: bounded, not growing with frames.

Issue target: **a 2000-frame 1024 x 1024 stack is processed in bounded memory (report peak
RSS)**.

Run from the repository root::

    python benchmarks/bench_extract_memory.py --frames 300            # a quick check first
    python benchmarks/bench_extract_memory.py                         # 2000 frames, sheet (~2 GB)
    python benchmarks/bench_extract_memory.py --mode two-channel      # 2000 frames, ~4 GB

One core: this script sets ``NUMBA_NUM_THREADS=1``, ``OMP_NUM_THREADS=1`` (and the BLAS thread
counts) in ``os.environ`` before anything imports numba, calls ``cv2.setNumThreads(1)`` for
itself, and starts each CLI run pinned to one CPU (``os.sched_setaffinity`` in the child,
unless ``--no-pin``), so the CLI's OpenCV thread pool has a single core too; the environment
is inherited by the CLI.

Two stacks of the same frames are written into a temporary directory (free space is checked
with ``shutil.disk_usage`` first): a ``--small``-frame one (default 200) and a ``--frames``-frame
one (default 2000), ``--size`` x ``--size`` uint8, one channel (``--mode sheet``, phase
contrast) or two (``--mode two-channel``, an ImageJ TCYX hyperstack).  A handful of distinct
frames rendered with ``tests/synthetic_images.py`` are repeated and streamed through
``write_tiff_stack``, so the stack is never held in memory.  Each stack is then processed by
the real CLI in a subprocess::

    python -m interfacelab extract STACK.tif -o OUT.h5 --mode MODE --json --no-progress

Peak RSS is that child's ``ru_maxrss`` (KiB on Linux), from ``os.wait4`` for the child alone,
and ``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss`` after it ends (the largest of all the
children so far; the small run goes first).  While the child runs, ``/proc/PID/status`` is
sampled every ``--sample`` s for its anonymous (``RssAnon``) and file-backed (``RssFile``)
resident memory: the frame reader maps the stack file, and pages of a mapped file count in
RSS while they stay resident, though the kernel can drop them at any time.  Wall time includes
the interpreter start, imports and loading the Numba cache.  The temporary files are deleted at
the end unless ``--keep``.
"""

from __future__ import annotations

import os

# -- one core: must happen before numba / cv2 / interfacelab are imported -------------------
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402

cv2.setNumThreads(1)

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tests import synthetic_images as si  # noqa: E402

MODES = ("sheet", "two-channel")


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def render(size: int, mode: str, n_distinct: int, seed: int) -> list[np.ndarray]:
    frames = []
    for i in range(n_distinct):
        h = si.random_walk_interface(
            size, x0=size / 2, amplitude_px=size / 50, corr_px=8.0, seed=seed + 100 * i
        )
        if mode == "two-channel":
            frames.append(si.render_two_channel(h, size, seed=seed + 100 * i + 10))
        else:
            frames.append(si.render_phase_contrast(h, size, seed=seed + 100 * i + 12))
    return frames


def write_stack(path: Path, frames: list[np.ndarray], n_frames: int) -> float:
    """Stream ``n_frames`` (the distinct frames, cyclically) into a TIFF; return seconds."""
    t0 = time.perf_counter()
    si.write_tiff_stack(path, (frames[k % len(frames)] for k in range(n_frames)), n_frames=n_frames)
    return time.perf_counter() - t0


def _status_kib(pid: int) -> dict[str, int]:
    out = {}
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                key, _, val = line.partition(":")
                if key in ("VmRSS", "RssAnon", "RssFile"):
                    out[key] = int(val.split()[0])
    except (OSError, ValueError):
        pass
    return out


def run_cli(stack: Path, out: Path, mode: str, pin: int | None, sample_s: float, log: Path):
    """Run the CLI on ``stack``; return a dict of its peak RSS, wall time and JSON result."""
    cmd = [
        sys.executable,
        "-m",
        "interfacelab",
        "extract",
        str(stack),
        "-o",
        str(out),
        "--mode",
        mode,
        "--json",
        "--no-progress",
        "--force",
    ]

    def pin_child():
        if pin is not None:
            os.sched_setaffinity(0, {pin})

    peak = {"RssAnon": 0, "RssFile": 0, "VmRSS": 0}
    with open(log, "w") as err, tempfile.TemporaryFile("w+") as stdout:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            cmd, stdout=stdout, stderr=err, cwd=ROOT, preexec_fn=pin_child, env=os.environ.copy()
        )
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            for key, val in _status_kib(proc.pid).items():
                peak[key] = max(peak[key], val)
            time.sleep(sample_s)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        children_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        stdout.seek(0)
        text = stdout.read()
    result = None
    if proc.returncode == 0:
        try:
            result = json.loads(text)
        except json.JSONDecodeError:
            result = None
    return {
        "rc": proc.returncode,
        "wall": wall,
        "maxrss_kib": usage.ru_maxrss,
        "children_kib": children_kib,
        "peak": peak,
        "result": result,
        "out_bytes": out.stat().st_size if out.exists() else 0,
        "stdout": text,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=2000, help="frames of the long stack")
    ap.add_argument("--small", type=int, default=200, help="frames of the comparison stack")
    ap.add_argument("--mode", choices=MODES, default="sheet")
    ap.add_argument("--size", type=int, default=1024, help="frames are size x size")
    ap.add_argument("--distinct", type=int, default=4, help="distinct rendered frames")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sample", type=float, default=0.2, help="RSS sampling interval, s")
    ap.add_argument("--cpu", type=int, default=None, help="CPU to pin the CLI to (default last)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin the CLI to one CPU")
    ap.add_argument("--tmpdir", default=None, help="where to write the stacks (default: TMPDIR)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = ap.parse_args(argv)

    n_ch = 2 if args.mode == "two-channel" else 1
    frame_bytes = args.size * args.size * n_ch
    sizes = sorted({min(args.small, args.frames), args.frames})
    need = frame_bytes * sum(sizes) + 256 * 2**20  # stacks + outputs and headroom
    base = Path(args.tmpdir or tempfile.gettempdir())
    free = shutil.disk_usage(base).free
    pin = None
    pinned = "not pinned"
    if not args.no_pin and hasattr(os, "sched_setaffinity"):
        allowed = sorted(os.sched_getaffinity(0))
        pin = allowed[-1] if args.cpu is None else args.cpu
        pinned = f"pinned to CPU {pin}"

    print(f"interfacelab extract memory benchmark: {args.mode}, {args.size}^2 uint8 frames")
    print(
        f"machine: {os.cpu_count()} CPUs, {cpu_model()}; "
        f"python {platform.python_version()}, numpy {np.__version__}, cv2 {cv2.__version__}; "
        f"CLI {pinned}, "
        f"NUMBA_NUM_THREADS=OMP_NUM_THREADS=1"
    )
    print(
        f"disk: {free / 1e9:.1f} GB free in {base}, need {need / 1e9:.2f} GB "
        f"for stacks of {', '.join(map(str, sizes))} frames"
    )
    if free < need:
        print(
            f"INSUFFICIENT DISK SPACE in {base}: {free / 1e9:.1f} GB free < {need / 1e9:.2f} GB; "
            "use --tmpdir elsewhere or fewer --frames"
        )
        return 2

    tmp = Path(tempfile.mkdtemp(prefix="bench_extract_mem_", dir=args.tmpdir))
    runs = []
    try:
        t0 = time.perf_counter()
        frames = render(args.size, args.mode, args.distinct, args.seed)
        print(f"rendered {len(frames)} distinct frames in {time.perf_counter() - t0:.1f} s")
        for n in sizes:
            stack = tmp / f"stack_{n}.tif"
            t_write = write_stack(stack, frames, n)
            gb = stack.stat().st_size / 1e9
            print(f"wrote {stack.name}: {n} frames, {gb:.2f} GB in {t_write:.1f} s", flush=True)
            res = run_cli(stack, tmp / f"out_{n}.h5", args.mode, pin, args.sample, tmp / f"{n}.log")
            res.update(frames=n, stack_gb=gb)
            runs.append(res)
            if res["rc"] != 0:
                print(f"CLI failed (exit {res['rc']}); its stderr:")
                print((tmp / f"{n}.log").read_text()[-4000:])
                print(res["stdout"][-2000:])
                return 1
            r = res["result"] or {}
            print(
                f"  CLI: exit 0, {res['wall']:.1f} s, peak RSS {res['maxrss_kib'] / 1024:.0f} MB, "
                f"{r.get('frames_found', '?')} of {r.get('frames', '?')} frames with an "
                f"interface, {r.get('points', '?')} points",
                flush=True,
            )
            if not args.keep:
                stack.unlink()
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)

    print()
    print(
        "| frames | stack on disk [GB] | peak RSS [MB] | RSS_CHILDREN max [MB] | "
        "peak RssAnon [MB] | peak RssFile [MB] | wall [s] | frames/s | "
        "CLI wall_seconds | frames/s (CLI) | output .h5 [MB] |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in runs:
        cli_s = float((r["result"] or {}).get("wall_seconds", float("nan")))
        print(
            f"| {r['frames']} | {r['stack_gb']:.2f} | {r['maxrss_kib'] / 1024:.0f} | "
            f"{r['children_kib'] / 1024:.0f} | {r['peak']['RssAnon'] / 1024:.0f} | "
            f"{r['peak']['RssFile'] / 1024:.0f} | {r['wall']:.1f} | "
            f"{r['frames'] / r['wall']:.1f} | {cli_s:.1f} | {r['frames'] / cli_s:.1f} | "
            f"{r['out_bytes'] / 1e6:.1f} |"
        )
    if len(runs) == 2:
        a, b = runs
        d_rss = (b["maxrss_kib"] - a["maxrss_kib"]) / 1024
        d_anon = (b["peak"]["RssAnon"] - a["peak"]["RssAnon"]) / 1024
        per = 1024 * d_rss / (b["frames"] - a["frames"])
        print(
            f"\n{a['frames']} -> {b['frames']} frames: peak RSS {d_rss:+.0f} MB "
            f"({per:+.1f} KiB per extra frame; a frame is {frame_bytes / 1024:.0f} KiB), "
            f"peak RssAnon {d_anon:+.0f} MB; stack {b['stack_gb']:.2f} GB"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

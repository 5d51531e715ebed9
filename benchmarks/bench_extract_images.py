"""Throughput and accuracy of ``interfacelab extract`` on TIFF stacks, one core, vs scikit-image.

Issue target: **>= 20 frames/s at 1024 x 1024 in two-channel mode, on one core, reading from a
TIFF stack**.  Also reported: 2048 x 2048 and sheet (phase-contrast) mode.

Run from the repository root::

    python benchmarks/bench_extract_images.py --quick      # fewer frames, a quick look
    python benchmarks/bench_extract_images.py              # 20 frames at 1024, 8 at 2048
    python benchmarks/bench_extract_images.py --profile    # + cProfile of the 1024 two-channel loop

One core: before numba, OpenCV or interfacelab are imported this script sets
``NUMBA_NUM_THREADS=1``, ``OMP_NUM_THREADS=1`` (and the BLAS thread counts) in ``os.environ``,
calls ``cv2.setNumThreads(1)`` and, unless ``--no-pin``, pins the process to a single CPU with
``os.sched_setaffinity`` (``--cpu``), so neither library nor the OS can spread the work.

For each size and mode a stack of F frames is rendered with ``tests/synthetic_images.py``
(a few distinct frames, each with its own known interface ``col = h(row)``, repeated to save
rendering time) and written with ``write_tiff_stack`` into a temporary directory: an ImageJ
TCYX hyperstack (two channels) or a one-channel stack (sheet).  Numba compilation is done
first on a separate tiny stack and excluded.  Then:

* **interfacelab** -- the whole library loop
  ``extract_image_frames(open_frames([path]), SegmentationParams(mode), TraceParams())``
  reading the stack from the file (best of ``--repeats`` passes);
* **read only** -- iterating ``open_frames([path])`` without processing (the I/O share);
* **naive** -- ``benchmarks/naive_extract_skimage.py`` (``naive_extract`` /
  ``naive_extract_sheet``, pixel-level scikit-image) on the same frames, each read from the
  same file with ``tifffile.memmap`` one frame at a time (the ImageJ hyperstack is one IFD
  with contiguous data, so tifffile cannot read it with ``key=``); one pass.

Accuracy: the traced line of each frame is compared with its true h at the rows the trace
covers (``contour_rms_error`` of the naive module: per-row mean column, interpolated to the
integer rows within 1 row of a traced point); RMS and bias are pooled over all frames.
"rows" is the fraction of the frame's rows covered by the (longest) traced piece.

A per-stage breakdown of the library (read / segment / trace / profile, ms per frame, same
calls as ``extract_image_frames``) follows the table.  The freshly written stack sits in the
OS page cache, so "reading from disk" here means reading the file through the page cache.
Nothing is asserted on time.
"""

from __future__ import annotations

import os

# -- one core: must happen before numba / cv2 / interfacelab are imported -------------------
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402

cv2.setNumThreads(1)

import numba  # noqa: E402
import numpy as np  # noqa: E402
import skimage  # noqa: E402
import tifffile  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.naive_extract_skimage import (  # noqa: E402
    contour_rms_error,
    naive_extract,
    naive_extract_sheet,
)
from interfacelab.extract.boundary import (  # noqa: E402
    TraceParams,
    choose_axis,
    single_valued_profile,
    trace_boundaries,
)
from interfacelab.extract.images import extract_image_frames  # noqa: E402
from interfacelab.extract.segment import SegmentationParams, segment_frame  # noqa: E402
from interfacelab.io.frames import open_frames  # noqa: E402
from tests import synthetic_images as si  # noqa: E402

MODES = ("two-channel", "sheet")
TARGET_FPS = 20.0


# -- machine ---------------------------------------------------------------------------------


def cpu_model() -> str:
    name = platform.processor()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return f"{line.split(':', 1)[1].strip()} (platform.processor: {name!r})"
    except OSError:
        pass
    return name or "unknown"


def pin_one_cpu(cpu: int | None) -> str:
    """Pin this process to one CPU; return a description."""
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    allowed = sorted(os.sched_getaffinity(0))
    target = allowed[-1] if cpu is None else int(cpu)
    os.sched_setaffinity(0, {target})
    return f"pinned to CPU {target} (of {len(allowed)} allowed)"


# -- frames ----------------------------------------------------------------------------------


def make_frames(size: int, mode: str, n_distinct: int, seed: int):
    """``n_distinct`` rendered frames of ``mode`` and their true interfaces h (col per row)."""
    frames, hs = [], []
    for i in range(n_distinct):
        h = si.random_walk_interface(
            size, x0=size / 2, amplitude_px=size / 50, corr_px=8.0, seed=seed + 100 * i
        )
        if mode == "two-channel":
            frame = si.render_two_channel(h, size, seed=seed + 100 * i + 10)
        else:
            frame = si.render_phase_contrast(h, size, seed=seed + 100 * i + 12)
        frames.append(frame)
        hs.append(h)
    return frames, hs


def write_stack(path: Path, frames: list, n_frames: int) -> None:
    """The distinct frames repeated cyclically to ``n_frames``, streamed into a TIFF."""
    si.write_tiff_stack(path, (frames[k % len(frames)] for k in range(n_frames)), n_frames=n_frames)


# -- the three contenders --------------------------------------------------------------------


def run_interfacelab(path: Path, mode: str):
    src = open_frames([path])
    try:
        return extract_image_frames(src, SegmentationParams(mode=mode), TraceParams())
    finally:
        src.close()


def run_read_only(path: Path) -> int:
    n = 0
    with open_frames([path]) as src:
        for _, frame in src:
            n += frame is not None
    return n


def run_naive(path: Path, mode: str, n_frames: int) -> list:
    """Read frame by frame with tifffile.memmap and trace with the scikit-image baseline."""
    mm = tifffile.memmap(path, mode="r")
    out = []
    try:
        for t in range(n_frames):
            frame = np.array(mm[t])  # copy this frame from the file
            if mode == "two-channel":
                out.append(naive_extract(np.moveaxis(frame, 0, -1)))  # (C, H, W) -> (H, W, C)
            else:
                out.append(naive_extract_sheet(frame))
    finally:
        del mm
    return out


def stage_times(path: Path, mode: str) -> dict:
    """Seconds per stage over one pass, same calls as ``extract_image_frames``."""
    seg_p, tr_p = SegmentationParams(mode=mode), TraceParams()
    acc = dict.fromkeys(("read", "segment", "trace", "profile"), 0.0)
    n = 0
    with open_frames([path]) as src:
        it = iter(src)
        while True:
            t0 = time.perf_counter()
            try:
                _, frame = next(it)
            except StopIteration:
                break
            t1 = time.perf_counter()
            seg = segment_frame(frame, seg_p)
            t2 = time.perf_counter()
            pieces = trace_boundaries(seg, tr_p, seg_p.sigma) if seg.missing is None else []
            t3 = time.perf_counter()
            if pieces:
                axis = choose_axis(pieces)
                for p in pieces:
                    single_valued_profile(p, axis, tr_p.fold_tol)
            t4 = time.perf_counter()
            acc["read"] += t1 - t0
            acc["segment"] += t2 - t1
            acc["trace"] += t3 - t2
            acc["profile"] += t4 - t3
            n += 1
    return {k: v / max(n, 1) for k, v in acc.items()}


# -- accuracy --------------------------------------------------------------------------------


def pooled_error(lines: list, hs: list) -> tuple[float, float, float]:
    """Pooled RMS and bias (px) over frames, and the mean fraction of rows covered."""
    sq = bias = rows = 0.0
    cover = []
    for k, pts in enumerate(lines):
        h = hs[k % len(hs)]
        rms, mean, _, n = contour_rms_error(pts, h)
        cover.append(n / h.size)
        if n:
            sq += rms**2 * n
            bias += mean * n
            rows += n
    if rows == 0:
        return float("nan"), float("nan"), 0.0
    return float(np.sqrt(sq / rows)), bias / rows, float(np.mean(cover))


def library_lines(res) -> list:
    """Per frame, the (row, col) points of interface 0 (empty if the frame is missing)."""
    d = res.data
    out = [np.empty((0, 2)) for _ in range(d.n_frames)]
    if res.axis != "y":  # a vertical interface must be traced along y
        return out
    for i in range(d.n_polylines):
        if int(d.interface[i]) == 0:
            out[int(d.frame[i])] = d.polyline(i)
    return out


def best_time(fn, repeats: int):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


# -- main ------------------------------------------------------------------------------------


def warm_up(tmp: Path) -> float:
    """Compile (or load from cache) the Numba kernels on a tiny stack of each mode."""
    t0 = time.perf_counter()
    for mode in MODES:
        frames, _ = make_frames(256, mode, 1, seed=7)
        path = tmp / f"warm_{mode}.tif"
        write_stack(path, frames, 2)
        res = run_interfacelab(path, mode)
        if res.missing:
            print(f"  warning: warm-up {mode}: frames {res.missing} missing ({res.warnings})")
        run_naive(path, mode, 1)
        path.unlink()
    return time.perf_counter() - t0


def profile_loop(path: Path, mode: str, top: int = 15) -> str:
    prof = cProfile.Profile()
    prof.enable()
    run_interfacelab(path, mode)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(top)
    return buf.getvalue()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames-1024", type=int, default=20, help="frames of the 1024^2 stacks")
    ap.add_argument("--frames-2048", type=int, default=8, help="frames of the 2048^2 stacks")
    ap.add_argument("--sizes", default="1024,2048", help="comma-separated frame sizes")
    ap.add_argument("--modes", default=",".join(MODES), help="comma-separated modes")
    ap.add_argument("--distinct", type=int, default=4, help="distinct rendered frames")
    ap.add_argument("-r", "--repeats", type=int, default=3, help="interfacelab passes (best)")
    ap.add_argument("--naive-frames", type=int, default=None, help="frames for the naive loop")
    ap.add_argument("--quick", action="store_true", help="6 frames at 1024, 3 at 2048, 2 passes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: last)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    ap.add_argument("--profile", action="store_true", help="cProfile the 1024 two-channel loop")
    ap.add_argument("--tmpdir", default=None, help="where to write the stacks")
    args = ap.parse_args(argv)
    if args.quick:
        args.frames_1024, args.frames_2048 = 6, 3
        args.repeats = min(args.repeats, 2)
        args.distinct = min(args.distinct, 3)
    sizes = [int(s) for s in args.sizes.split(",")]
    modes = [m.strip() for m in args.modes.split(",")]
    n_for = {1024: args.frames_1024, 2048: args.frames_2048}

    pin = "not pinned (--no-pin)" if args.no_pin else pin_one_cpu(args.cpu)
    print("interfacelab extract benchmark: TIFF stack -> interfaces, one core")
    print(f"machine: {os.cpu_count()} CPUs, {cpu_model()}; {pin}")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, cv2 {cv2.__version__}, "
        f"skimage {skimage.__version__}, numba {numba.__version__}, "
        f"tifffile {tifffile.__version__}; cv2 threads {cv2.getNumThreads()}, "
        f"numba threads {numba.config.NUMBA_NUM_THREADS}"
    )

    rows, stages, profile_text = [], [], None
    with tempfile.TemporaryDirectory(prefix="bench_extract_", dir=args.tmpdir) as tmpname:
        tmp = Path(tmpname)
        print(f"warm-up (Numba compile or cache load, tiny stacks): {warm_up(tmp):.2f} s")
        for size in sizes:
            n_frames = n_for.get(size, args.frames_2048)
            for mode in modes:
                t0 = time.perf_counter()
                frames, hs = make_frames(size, mode, min(args.distinct, n_frames), args.seed)
                path = tmp / f"stack_{size}_{mode}.tif"
                write_stack(path, frames, n_frames)
                del frames
                mb = path.stat().st_size / 2**20
                print(
                    f"  {size}^2 {mode}: {n_frames} frames, {mb:.0f} MiB on disk "
                    f"(rendered + written in {time.perf_counter() - t0:.1f} s)"
                )
                t_lib, res = best_time(lambda p=path, m=mode: run_interfacelab(p, m), args.repeats)
                t_read, _ = best_time(lambda p=path: run_read_only(p), args.repeats)
                n_naive = min(n_frames, args.naive_frames or n_frames)
                t0 = time.perf_counter()
                naive_lines = run_naive(path, mode, n_naive)
                t_naive = time.perf_counter() - t0
                rms_l, bias_l, cov_l = pooled_error(library_lines(res), hs)
                rms_n, bias_n, cov_n = pooled_error(naive_lines, hs)
                rows.append(
                    dict(
                        size=size,
                        mode=mode,
                        frames=n_frames,
                        fps=n_frames / t_lib,
                        ms=1e3 * t_lib / n_frames,
                        read_ms=1e3 * t_read / n_frames,
                        naive_frames=n_naive,
                        naive_fps=n_naive / t_naive,
                        naive_ms=1e3 * t_naive / n_naive,
                        rms=rms_l,
                        bias=bias_l,
                        cov=cov_l,
                        rms_n=rms_n,
                        bias_n=bias_n,
                        cov_n=cov_n,
                        missing=len(res.missing),
                        axis=res.axis,
                    )
                )
                stages.append((size, mode, stage_times(path, mode)))
                if args.profile and size == 1024 and mode == "two-channel":
                    profile_text = profile_loop(path, mode)
                path.unlink()

    print()
    print(
        "| size | mode | frames | interfacelab fps | ms/frame | of which read ms | "
        "naive fps | naive ms/frame | speed-up | RMS err [px] (bias) | rows traced | "
        "naive RMS [px] (bias) | naive rows |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        miss = f", {r['missing']} missing" if r["missing"] else ""
        axis = "" if r["axis"] == "y" else f", axis {r['axis']}!"
        print(
            f"| {r['size']}^2 | {r['mode']} | {r['frames']}{miss}{axis} | {r['fps']:.1f} | "
            f"{r['ms']:.1f} | {r['read_ms']:.1f} | {r['naive_fps']:.2f} | "
            f"{r['naive_ms']:.0f} | {r['fps'] / r['naive_fps']:.1f}x | "
            f"{r['rms']:.3f} ({r['bias']:+.3f}) | {100 * r['cov']:.0f} % | "
            f"{r['rms_n']:.3f} ({r['bias_n']:+.3f}) | {100 * r['cov_n']:.0f} % |"
        )
    print()
    print("interfacelab per stage, ms/frame (one pass, same calls as extract_image_frames):")
    print("| size | mode | read | segment | trace | profile | sum |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for size, mode, st in stages:
        tot = sum(st.values())
        cells = " | ".join(f"{1e3 * st[k]:.1f}" for k in ("read", "segment", "trace", "profile"))
        print(f"| {size}^2 | {mode} | {cells} | {1e3 * tot:.1f} |")
    for r in rows:
        if r["size"] == 1024 and r["mode"] == "two-channel":
            verdict = "met" if r["fps"] >= TARGET_FPS else "NOT met"
            print(
                f"\ntarget >= {TARGET_FPS:.0f} fps at 1024^2 two-channel, one core: "
                f"{r['fps']:.1f} fps -> {verdict}"
            )
    if profile_text:
        print("\ncProfile of extract_image_frames, 1024^2 two-channel, top 15 by tottime:")
        print(profile_text)


if __name__ == "__main__":
    main()

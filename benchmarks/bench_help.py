"""Wall time of ``interfacelab --help`` (target: under 0.5 s).

Prints the median and worst of several runs of the installed console script, next to a
bare ``python -c pass`` (the interpreter's own start-up, the floor) and to a process that
imports numba and cv2 (what --help would cost if the CLI imported the library eagerly).

    python benchmarks/bench_help.py [--runs 15]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time


def wall(cmd: list[str], runs: int) -> list[float]:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15)
    args = ap.parse_args()
    exe = shutil.which("interfacelab")
    cases = {
        "python -c pass (floor)": [sys.executable, "-c", "pass"],
        "interfacelab --help": [exe, "--help"]
        if exe
        else [sys.executable, "-m", "interfacelab", "--help"],
        "python -m interfacelab --help": [sys.executable, "-m", "interfacelab", "--help"],
        "import numba, cv2 (eager-import baseline)": [sys.executable, "-c", "import numba, cv2"],
    }
    print(f"{'command':45s} {'median s':>9s} {'max s':>7s}")
    for name, cmd in cases.items():
        t = wall(cmd, args.runs)
        print(f"{name:45s} {statistics.median(t):9.3f} {max(t):7.3f}")


if __name__ == "__main__":
    main()

"""Shared fixtures.  Tests that read ../shared (reference data, real frames) skip when it
is absent, as in a user's clone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


@pytest.fixture
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip("../shared is not present (reference data live outside the repository)")
    return SHARED


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def write_points_csv(path: Path, rows, header="frame,interface,y,x") -> Path:
    """Write a tiny CSV of traced points for tests."""
    path.write_text(header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def sine_rows(frames=3, interfaces=2, n=16, length=16.0, amp=0.5, time=False):
    """Rows frame,interface,y,x[,time] of sine-shaped interfaces on y = 0..L."""
    rows = []
    for f in range(frames):
        for i in range(interfaces):
            for j in range(n):
                y = j * length / n
                x = 4.0 + 8.0 * i + amp * np.sin(2 * np.pi * (y / length) + f)
                rows.append((f, i, y, float(x), 10.0 * f) if time else (f, i, y, float(x)))
    return rows

"""trace_voronoi_interfaces and extract_voronoi_frames on configurations with known answers."""

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interfacelab.errors import InputError
from interfacelab.extract import _snapshot_kernels as _k
from interfacelab.extract.snapshots import (
    TraceError,
    extract_voronoi_frames,
    trace_voronoi_interfaces,
)
from interfacelab.models.triangulation import build_periodic_delaunay

# ---------------------------------------------------------------------------- configurations


def square_lattice(n, jitter, rng):
    """n x n cells at (i + 1/2, j + 1/2) in a box of side n, jittered uniformly by +-jitter."""
    g = np.arange(n) + 0.5
    pos = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return np.mod(pos + rng.uniform(-jitter, jitter, pos.shape), n)


def hex_lattice(nx, ny, jitter, rng):
    """Hexagonal lattice, rows along x, in a square box; returns (positions, box, a_x).

    Rows alternate between x = (i + 1/4) a_x and (i + 3/4) a_x, so that no centre lies on
    x = 0 or x = L/2 (nx even).
    """
    box = float(np.sqrt(nx * ny))
    ax, ay = box / nx, box / ny
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    x = (i + 0.25 + 0.5 * (j % 2)) * ax
    y = (j + 0.5) * ay
    pos = np.column_stack([x.ravel(), y.ravel()])
    return np.mod(pos + rng.uniform(-jitter, jitter, pos.shape), box), box, ax


def strip_types(pos, box, g0=None, g1=None):
    """Type 0 in the periodic strip g0(y) <= x < box/2 + g1(y), type 1 elsewhere."""
    y = pos[:, 1]
    a = np.zeros_like(y) if g0 is None else g0(y)
    b = np.zeros_like(y) if g1 is None else g1(y)
    return (np.mod(pos[:, 0] - a, box) >= 0.5 * box + b - a).astype(np.int64)


def min_image(d, box):
    return d - box * np.round(d / box)


# ---------------------------------------------------------------------------- references


def naive_loops(tri, nbr, types):
    """Readable reference for the loop walk: directed heterotypic edges, walked in Python."""
    succ = {}
    for t in range(tri.shape[0]):
        for j in range(3):
            a, b = tri[t, (j + 1) % 3], tri[t, (j + 2) % 3]
            if types[a] == 0 and types[b] == 1:
                succ[int(nbr[t, j])] = t
    loops, seen = [], set()
    for s in sorted(succ):
        if s in seen:
            continue
        loop, v = [s], succ[s]
        seen.add(s)
        while v != s:
            loop.append(v)
            seen.add(v)
            v = succ[v]
        loops.append(loop)
    return loops


def scipy_heterotypic_lengths(pos, types, box):
    """Lengths of all heterotypic Voronoi edges from scipy.spatial.Voronoi on 3 x 3 images."""
    from scipy.spatial import Voronoi

    n = pos.shape[0]
    shifts = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], dtype=float) * box
    shifts = shifts[np.argsort(np.abs(shifts).sum(axis=1), kind="stable")]  # (0, 0) first
    tiled = np.concatenate([pos + s for s in shifts])
    vor = Voronoi(tiled)
    out = []
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices, strict=True):
        if min(p, q) >= n or types[p % n] == types[q % n]:
            continue
        length = np.linalg.norm(vor.vertices[rv[0]] - vor.vertices[rv[1]])
        # a ridge inside the central copy is one torus edge; one to an image is half of one
        out.append((length, 1.0 if max(p, q) < n else 0.5))
    return np.array(out)


# ---------------------------------------------------------------------------- kernel


def test_walk_loops_matches_naive_reference(rng):
    pos, box, _ = hex_lattice(12, 14, 0.25, rng)
    types = strip_types(pos, box, g1=lambda y: 2.0 * np.sin(2 * np.pi * y / box))
    types[np.argmin(np.hypot(pos[:, 0] - 0.25 * box, pos[:, 1] - 0.5 * box))] = 1  # an island
    tri, nbr = build_periodic_delaunay(pos, box)
    from interfacelab.extract.snapshots import _successors

    order, starts, status = _k._walk_loops(_successors(tri, nbr, types))
    assert status == _k.WALK_OK
    got = [order[starts[i] : starts[i + 1]].tolist() for i in range(starts.size - 1)]
    assert got == naive_loops(tri, nbr, types)
    assert len(got) == 3


def test_walk_loops_reports_open_chains():
    nxt = np.array([1, 2, -1, 0], dtype=np.int64)  # 3 -> 0 -> 1 -> 2 -> nothing
    assert _k._walk_loops(nxt)[2] == -1
    nxt = np.array([1, 2, 1, -1], dtype=np.int64)  # 0 -> 1 -> 2 -> 1: a rho, not a loop
    assert _k._walk_loops(nxt)[2] == -1
    order, starts, status = _k._walk_loops(np.array([2, -1, 0, 3], dtype=np.int64))
    assert status == 0 and order.tolist() == [0, 2, 3] and starts.tolist() == [0, 2, 3]


# ---------------------------------------------------------------------------- profile rule


def naive_first_crossing(y, box):
    """Keep vertex j iff y_j exceeds y at the m vertices before it (the loop continued)."""
    m = len(y)

    def ext(t):
        return y[t % m] + box * (t // m)

    return np.array([all(y[j] > ext(t) + 1e-9 * box for t in range(j - m, j)) for j in range(m)])


@settings(max_examples=60, deadline=None)
@given(
    m=st.integers(4, 40),
    seed=st.integers(0, 2**31),
    spread=st.floats(0.1, 3.0),
    rot=st.integers(0, 39),
)
def test_first_crossing_profile_laws(m, seed, spread, rot):
    """Strictly increasing in [0, L), the naive rule's points, and independent of the start."""
    from interfacelab.extract.snapshots import _single_valued

    box = 10.0
    r = np.random.default_rng(seed)
    dy = r.normal(box / m, spread * box / m, m)
    dy += (box - dy.sum()) / m  # the loop rises by exactly L
    y = np.cumsum(dy) - dy[0] + r.uniform(0, box)
    x = np.cumsum(r.normal(0, 1, m))
    yw, xw, depths, dropped = _single_valued(x, y, box, "first-crossing")
    assert np.all(np.diff(yw) > 0) and yw[0] >= 0 and yw[-1] < box
    keep = naive_first_crossing(y, box)
    assert dropped == m - keep.sum() and len(yw) == keep.sum()
    ref = np.sort(np.mod(y[keep], box))
    assert np.allclose(yw, ref)
    assert np.all(depths > -1e-8 * box)  # merged near-ties have depth ~0
    k = rot % m  # start the loop elsewhere: y continues by +L past the end
    y2 = np.concatenate([y[k:], y[:k] + box])
    x2 = np.concatenate([x[k:], x[:k]])
    yw2, xw2, depths2, _ = _single_valued(x2, y2, box, "first-crossing")
    assert np.allclose(yw2, yw) and np.allclose(xw2, xw)
    assert np.allclose(np.sort(depths2), np.sort(depths))


# ---------------------------------------------------------------------------- lattices


def test_square_lattice_strips_lines_span_and_short_edges(rng):
    n = 16
    pos = square_lattice(n, 1e-6, rng)
    res = trace_voronoi_interfaces(pos, strip_types(pos, n), n)
    assert res.interface_index.tolist() == [0, 1]
    for k, x_line in enumerate((0.0, n / 2)):
        pl = res.polylines[k]
        assert np.allclose(pl[:, 1], x_line, atol=1e-5)
        assert np.all(np.diff(pl[:, 0]) > 0) and pl[0, 0] >= 0 and pl[-1, 0] < n
        assert pl[0, 0] < 1e-5 and pl[-1, 0] > n - 1 - 1e-5  # spans one period
        # every row: one unit edge between horizontal neighbours and one ~0 edge at the
        # four-fold vertex where the four cells A A B B meet
        lengths = res.edge_lengths[k]
        assert lengths.size == 2 * n
        assert np.sort(lengths)[:n].max() < 1e-5
        assert np.allclose(np.sort(lengths)[n:], 1.0, atol=1e-5)
    assert res.short_edge_fraction.tolist() == [0.5, 0.5]
    assert res.n_folds.tolist() == [0, 0] and res.n_islands == 0


def test_loops_wind_once_in_y(rng):
    pos, box, _ = hex_lattice(12, 14, 0.3, rng)
    types = strip_types(pos, box, g0=lambda y: 1.5 * np.cos(2 * np.pi * y / box))
    res = trace_voronoi_interfaces(pos, types, box)
    for loop in res.loops:
        dy = np.diff(loop[:, 0])
        closing = min_image(loop[0, 0] - loop[-1, 0], box)
        assert np.isclose(dy.sum() + closing, box)  # unwrapped span in y of the loop == L
        dx = np.diff(loop[:, 1])
        assert np.isclose(dx.sum() + min_image(loop[0, 1] - loop[-1, 1], box), 0.0, atol=1e-9)
        assert np.abs(np.concatenate([dy, dx])).max() < 2.0  # unwrapped: no jumps by L


def test_perturbed_hex_lattice_interfaces_on_the_strip_boundaries(rng):
    pos, box, ax = hex_lattice(12, 14, 0.05, rng)
    res = trace_voronoi_interfaces(pos, strip_types(pos, box), box)
    # even rows end type 0 at 5.25 ax and odd rows at 5.75 ax: the boundary zigzags by
    # +-ax/4 around L/2 (and around 0 at the other interface)
    for k, expected in enumerate((0.0, 0.5 * box)):
        x = res.polylines[k][:, 1]
        assert abs(res.mean_x[k] - expected) < 0.1 * ax
        assert np.abs(x - expected).max() < 0.6 * ax
    assert res.short_edge_fraction.max() < 0.05  # no four-fold vertices on a hex lattice


def test_total_heterotypic_length_matches_scipy_voronoi(rng):
    pos, box, _ = hex_lattice(10, 12, 0.3, rng)
    types = strip_types(pos, box, g1=lambda y: 1.0 * np.sin(2 * np.pi * y / box))
    res = trace_voronoi_interfaces(pos, types, box)
    ref = scipy_heterotypic_lengths(pos, types, box)
    assert res.n_islands == 0
    ours = np.concatenate(res.edge_lengths)
    assert np.isclose(ref[:, 1].sum(), ours.size)
    assert np.isclose(np.sum(ref[:, 0] * ref[:, 1]), ours.sum(), rtol=1e-10)


# ---------------------------------------------------------------------------- periodicity


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.31, 0.77), (0.5, 0.5), (0.93, 0.12)])
def test_translation_across_both_periodic_boundaries(shift):
    """Shifting everything by a fraction of the box moves the profiles and nothing else."""
    rng = np.random.default_rng(7)
    pos, box, _ = hex_lattice(12, 14, 0.3, rng)
    types = strip_types(pos, box, g0=lambda y: 2.0 * np.sin(2 * np.pi * y / box))
    base = trace_voronoi_interfaces(pos, types, box)
    s = np.array(shift) * box
    moved = trace_voronoi_interfaces(np.mod(pos + s, box), types, box)
    for k in range(2):
        assert np.isclose(np.sum(moved.edge_lengths[k]), np.sum(base.edge_lengths[k]))
        # the moved profile equals the old one shifted by s (x modulo L, y modulo L)
        a, b = base.polylines[k], moved.polylines[k]
        assert a.shape == b.shape
        ya = np.mod(a[:, 0] + s[1], box)
        order = np.argsort(ya)
        assert np.allclose(ya[order], b[:, 0], atol=1e-9)
        dx = b[:, 1] - (a[order, 1] + s[0])
        assert np.allclose(dx, dx[0], atol=1e-9) and np.isclose(dx[0] / box, np.round(dx[0] / box))
    assert -box / 2 <= moved.mean_x[0] < box / 2 and 0 <= moved.mean_x[1] < box
    assert np.allclose(np.mod(moved.mean_x - base.mean_x - s[0] + box / 2, box), box / 2)


def test_interface_crossing_x_boundary_is_continuous(rng):
    n = 20
    pos = square_lattice(n, 0.2, rng)
    types = strip_types(pos, n, g0=lambda y: 3.0 * np.sin(2 * np.pi * y / n))
    res = trace_voronoi_interfaces(pos, types, n)
    x = res.polylines[0][:, 1]
    assert x.min() < -1.5 and x.max() > 1.5  # it crosses x = 0 = L, stored around 0
    assert np.abs(np.diff(x)).max() < 2.0


# ---------------------------------------------------------------------------- shapes


def test_sinusoidal_boundary_first_fourier_mode(rng):
    from interfacelab.analysis.spectrum import compute_spectrum, resample_interfaces

    n, amp = 32, 3.0
    pos = square_lattice(n, 0.25, rng)
    types = strip_types(
        pos,
        n,
        g0=lambda y: -amp * np.cos(2 * np.pi * y / n),
        g1=lambda y: amp * np.sin(2 * np.pi * y / n),
    )
    res = trace_voronoi_interfaces(pos, types, n)
    pts = np.concatenate(res.polylines)
    offs = np.array([0, len(res.polylines[0]), len(pts)])
    h, yq, _ = resample_interfaces(pts, offs, [n, n], n_points=n)
    phase = 2 * np.pi * yq / n
    c = 2 * np.mean(h * np.cos(phase), axis=1)
    s = 2 * np.mean(h * np.sin(phase), axis=1)
    assert abs(c[0] + amp) < 0.5 and abs(s[0]) < 0.5  # interface 0: -A cos
    assert abs(s[1] - amp) < 0.5 and abs(c[1]) < 0.5  # interface 1: +A sin
    sp = compute_spectrum(pts, offs, [n, n], n_points=n)
    assert sp.n_reordered == 0  # stored profiles are already sorted in y
    assert np.allclose(2 * np.sqrt(sp.hk2[:, 0]), amp, atol=0.5)


def test_island_ignored_and_counted(rng):
    n = 16
    pos = square_lattice(n, 0.1, rng)
    types = strip_types(pos, n)
    base = trace_voronoi_interfaces(pos, types, n)
    cx, cy = pos[:, 0], pos[:, 1]
    types[(np.abs(cx - 4.5) < 0.5) & (np.abs(cy - 8.5) < 0.5)] = 1  # type-1 cell in type 0
    types[(np.abs(cx - 12.0) < 1.0) & (np.abs(cy - 3.0) < 1.0)] = 0  # 2 x 2 type-0 island
    res = trace_voronoi_interfaces(pos, types, n)
    assert res.n_islands == 2
    assert sorted(res.island_types.tolist()) == [0, 1]
    for k in range(2):
        assert np.array_equal(res.polylines[k], base.polylines[k])
        assert np.array_equal(res.edge_lengths[k], base.edge_lengths[k])


def test_overhang_is_counted_and_first_crossing_kept(rng):
    n = 20
    pos = square_lattice(n, 1e-4, rng)
    types = strip_types(pos, n)
    x, y = pos[:, 0], pos[:, 1]
    # a hook of type 0 going right from x = 10 at y in [10, 12), then up at x in [12, 14)
    types[(x > 10) & (x < 14) & (y > 10) & (y < 12)] = 0
    types[(x > 12) & (x < 14) & (y > 12) & (y < 14)] = 0
    res = trace_voronoi_interfaces(pos, types, n)
    assert res.n_folds.tolist() == [0, 1]
    assert abs(res.max_fold_depth[1] - 2.0) < 1e-3
    pl = res.polylines[1]
    band = (pl[:, 0] > 12.2) & (pl[:, 0] < 13.8)
    assert band.any() and np.allclose(pl[band, 1], 14.0, atol=1e-3)  # first crossing
    assert res.n_dropped[1] > 0 and len(pl) + res.n_dropped[1] == len(res.loops[1])
    srt = trace_voronoi_interfaces(pos, types, n, profile="sort")
    assert srt.n_folds.tolist() == [0, 1]
    assert np.all(np.diff(srt.polylines[1][:, 0]) > 0)
    assert len(srt.polylines[1]) > len(pl)
    # a tolerance deeper than the hook stops counting it
    assert trace_voronoi_interfaces(pos, types, n, fold_tol=2.5).n_folds.tolist() == [0, 0]


def test_short_edge_fraction_of_random_configurations(rng):
    pos, box, _ = hex_lattice(30, 34, 0.15, rng)
    res = trace_voronoi_interfaces(pos, strip_types(pos, box), box)
    assert res.short_edge_fraction.max() < 0.03
    assert trace_voronoi_interfaces(
        pos, strip_types(pos, box), box, short_edge=10.0
    ).short_edge_fraction.tolist() == [1.0, 1.0]
    for k in range(2):
        lengths = res.edge_lengths[k]
        assert res.short_edge_fraction[k] == np.mean(lengths < 0.05)


def test_given_triangulation_is_used(rng):
    pos, box, _ = hex_lattice(12, 14, 0.3, rng)
    types = strip_types(pos, box)
    tri, nbr = build_periodic_delaunay(pos, box)
    a = trace_voronoi_interfaces(pos, types, box)
    b = trace_voronoi_interfaces(pos, types, box, triangles=tri, tri_nbr=nbr)
    for k in range(2):
        assert np.array_equal(a.polylines[k], b.polylines[k])


# ---------------------------------------------------------------------------- failures


def test_not_a_strip_raises_trace_error(rng):
    n = 12
    pos = square_lattice(n, 0.1, rng)
    with pytest.raises(TraceError, match="only one cell type"):
        trace_voronoi_interfaces(pos, np.zeros(n * n, dtype=int), n)
    with pytest.raises(TraceError, match="winds -?1 time"):  # strips along x
        trace_voronoi_interfaces(pos, (pos[:, 1] >= n / 2).astype(int), n)
    four = (np.mod(pos[:, 0], n / 2) >= n / 4).astype(int)  # two strips of each type
    with pytest.raises(TraceError, match="found 4 heterotypic loop"):
        trace_voronoi_interfaces(pos, four, n)
    assert issubclass(TraceError, InputError)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(positions=np.zeros((5, 3))), r"`positions` must have shape \(N, 2\)"),
        (dict(types=np.zeros(3, dtype=int)), r"`types` must have shape \(144,\)"),
        (dict(types=np.full(144, 2)), "cell types 0 and 1"),
        (dict(types=np.zeros(144) + 0.5), "integer cell types"),
        (dict(box=-1.0), "`box` must be finite and > 0"),
        (dict(short_edge=-0.1), "`short_edge` must be finite and >= 0"),
        (dict(profile="median"), "`profile` must be one of"),
        (dict(triangles=np.zeros((4, 3), dtype=int)), "must be given together"),
    ],
)
def test_bad_arguments(rng, kwargs, match):
    pos = square_lattice(12, 0.1, rng)
    args = dict(positions=pos, types=strip_types(pos, 12), box=12.0)
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        trace_voronoi_interfaces(args.pop("positions"), args.pop("types"), args.pop("box"), **args)


# ---------------------------------------------------------------------------- many frames


def _drifting_series(rng, n_frames=4, n=16):
    """Frames of a jittered lattice with a wavy strip that drifts by 0.3 L per frame."""
    base = square_lattice(n, 0.0, rng)
    types = strip_types(base, n, g1=lambda y: 1.5 * np.sin(2 * np.pi * y / n))
    frames = []
    for f in range(n_frames):
        p = base + rng.uniform(-0.15, 0.15, base.shape) + np.array([0.3 * n * f, 0.0])
        frames.append(np.mod(p, n))
    return np.array(frames), types, float(n)


def test_extract_frames_returns_valid_interface_data(rng):
    from interfacelab.analysis.spectrum import compute_spectrum
    from interfacelab.io.hdf5 import validate_interface_arrays

    pos, types, box = _drifting_series(rng)
    data, diag = extract_voronoi_frames(
        pos, types, box, np.arange(4) * 0.5, frame_label=[3, 4, 5, 6]
    )
    validate_interface_arrays(data, where="x")
    assert data.n_frames == 4 and data.n_polylines == 8
    assert data.source == "snapshot" and data.units == "cell" and data.orientation == "y"
    assert np.all(data.period == box)
    assert data.interface.tolist() == [0, 1] * 4 and data.frame.tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    assert data.frame_label.tolist() == [3, 4, 5, 6] and data.time.tolist() == [0, 0.5, 1, 1.5]
    for key in ("short_edge_fraction", "n_folds", "width", "width_center", "mean_x"):
        assert diag[key].shape == (4, 2), key
    assert diag["failed_frames"].size == 0
    # the strip drifts by 0.3 L per frame: the stored mean positions follow it continuously
    assert np.allclose(np.diff(diag["mean_x"], axis=0), 0.3 * box, atol=0.5)
    assert np.allclose(diag["width_center"], diag["mean_x"], atol=0.5)
    # interface 0 is straight, interface 1 a sine of amplitude 1.5 (std 1.5 / sqrt 2)
    assert np.all(diag["width"][:, 0] < 0.3) and np.all(diag["width"][:, 1] > 0.4)
    assert np.all(np.isnan(diag["width_err"][:, 0]))  # a step within one bin: unresolved
    assert np.all(np.isfinite(diag["width_err"][:, 1]))
    sp = compute_spectrum(data.points, data.offsets, data.period)
    assert sp.hk2.shape == (8, 8) and sp.n_reordered == 0


def test_extract_frames_reports_or_raises_untraceable_frames(rng):
    pos, types, box = _drifting_series(rng, n_frames=3)
    pos[1] = rng.uniform(0, box, pos[1].shape)  # types no longer in strips
    data, diag = extract_voronoi_frames(pos, types, box, np.arange(3.0), frame_label=[10, 11, 12])
    assert data.frame_label.tolist() == [10, 12] and data.n_polylines == 4
    assert diag["frame_label"].tolist() == [10, 12] and diag["width"].shape == (2, 2)
    assert diag["failed_frames"].tolist() == [11] and len(diag["failure_reasons"]) == 1
    assert data.extra["n_failed_frames"] == 1
    with pytest.raises(InputError, match="frame 11: "):
        extract_voronoi_frames(
            pos, types, box, np.arange(3.0), frame_label=[10, 11, 12], on_error="raise"
        )
    with pytest.raises(InputError, match="no frame could be traced"):
        extract_voronoi_frames(pos[1:2], types, box, [0.0])


def test_extract_frames_argument_errors(rng):
    pos, types, box = _drifting_series(rng, n_frames=2)
    with pytest.raises(InputError, match=r"`positions` must have shape \(F, N, 2\)"):
        extract_voronoi_frames(pos[0], types, box, [0.0])
    with pytest.raises(InputError, match=r"`time` must have shape \(2,\)"):
        extract_voronoi_frames(pos, types, box, [0.0])
    with pytest.raises(InputError, match="`frame_label` must be integers"):
        extract_voronoi_frames(pos, types, box, [0.0, 1.0], frame_label=[0.5, 1.5])
    with pytest.raises(InputError, match="`on_error` must be one of"):
        extract_voronoi_frames(pos, types, box, [0.0, 1.0], on_error="skip")


def test_extract_frames_progress_and_per_frame_types(rng):
    pos, types, box = _drifting_series(rng, n_frames=2)

    class Counter:
        done = 0

        def advance(self, n):
            self.done += n

    bar = Counter()
    data, _ = extract_voronoi_frames(
        pos, np.stack([types, types]), box, [0.0, 1.0], width=False, progress=bar
    )
    assert bar.done == 2 and data.n_frames == 2


def test_speed_ten_thousand_cells(rng):
    """Prints the time of one frame of N = 10^4 cells (run with -s); no timed assertion."""
    pos, box, _ = hex_lattice(100, 100, 0.3, rng)
    types = strip_types(pos, box, g1=lambda y: 3.0 * np.sin(2 * np.pi * y / box))
    trace_voronoi_interfaces(pos, types, box)  # compile / import
    t0 = time.perf_counter()
    res = trace_voronoi_interfaces(pos, types, box)
    t_trace = time.perf_counter() - t0
    t0 = time.perf_counter()
    extract_voronoi_frames(pos[None], types, box, [0.0])
    t_frame = time.perf_counter() - t0
    print(
        f"\nN = {pos.shape[0]}: trace {1e3 * t_trace:.1f} ms, extract frame (with width) "
        f"{1e3 * t_frame:.1f} ms; {len(res.polylines[1])} profile points"
    )
    assert len(res.polylines[1]) >= 100

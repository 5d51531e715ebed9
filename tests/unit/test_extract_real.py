"""Image extraction on the real microscopy frames of ../shared/data/real (PROVENANCE.md
there): the Cohen lab's two-tissue collision stack (two-channel), a scratch assay
(bright field, sheet mode) and the PHANTAST demo image (phase contrast, sheet mode).

The collision stack comes with the masks of the lab's own segmentation; the traced
contact line is checked against them.  Skipped when ../shared is absent."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.extract.boundary import TraceParams
from interfacelab.extract.images import extract_image_frames
from interfacelab.extract.segment import SegmentationParams
from interfacelab.io.frames import open_frames


def _extract(paths, mode, **kw):
    trace = TraceParams(n_interfaces=kw.pop("n_interfaces", 1))
    with open_frames([str(p) for p in paths], channels=kw.pop("channels", None)) as src:
        return extract_image_frames(src, SegmentationParams(mode=mode, **kw), trace)


def _polylines(data, frame):
    return [data.polyline(i) for i in np.nonzero(data.frame == frame)[0]]


@pytest.fixture(scope="module")
def collision(request):
    from tests.conftest import SHARED

    root = SHARED / "data" / "real" / "tissellation_cohenlab"
    if not root.is_dir():
        pytest.skip("../shared is not present")
    import tifffile

    masks = [~tifffile.imread(root / f"expectedOutput_c{i}_mask.tif").astype(bool) for i in (2, 3)]
    res = _extract([root / "c2.tif", root / "c3.tif"], "two-channel", threshold_method="triangle")
    return res, masks


def _mask_contact(m2, m3):
    """Longest contact line of two masks: pixels of one 8-adjacent to the other, joined row
    by row (mean column per row), split where rows are missing (separate patches of
    contact); returns the rows and the length of the longest patch."""
    import cv2

    k = np.ones((3, 3), np.uint8)
    c = (m2 & cv2.dilate(m3.astype(np.uint8), k).astype(bool)) | (
        m3 & cv2.dilate(m2.astype(np.uint8), k).astype(bool)
    )
    rows = np.nonzero(c.any(axis=1))[0]
    cols = np.array([np.nonzero(c[r])[0].mean() for r in rows])
    patches = np.split(np.arange(rows.size), np.nonzero(np.diff(rows) > 10)[0] + 1)
    lengths = [np.hypot(np.diff(rows[p]), np.diff(cols[p])).sum() for p in patches]
    best = patches[int(np.argmax(lengths))]
    return rows[best], float(max(lengths))


def test_collision_contact_only_where_tissues_touch(collision):
    res, _ = collision
    # frame 0: the tissues are about 24 px apart (PROVENANCE.md); frames 1-4 touch
    assert res.missing == [0]
    assert res.data.frame_data["found"].tolist() == [False, True, True, True, True]
    assert "frame 0: no interface (the two populations do not touch)" in res.warnings
    assert res.axis == "y"  # the contact line runs roughly vertically


def test_collision_line_lies_between_the_masks(collision):
    import cv2

    res, (m2, m3) = collision
    for f in range(1, 5):
        (line,) = _polylines(res.data, f)
        rc = np.rint(line).astype(int)  # (row, col) for axis y
        for m in (m2[f], m3[f]):
            dist = cv2.distanceTransform((~m).astype(np.uint8), cv2.DIST_L2, 5)
            d = dist[rc[:, 0], rc[:, 1]]
            # within a pixel or two of both masks; the first contact (frame 1) is ragged
            d95, dmax = (5.0, 6.0) if f == 1 else (2.0, 5.0)
            assert np.percentile(d, 95) <= d95, (f, np.percentile(d, 95))
            assert d.max() <= dmax


def test_collision_line_spans_the_contact_and_has_its_length(collision):
    res, (m2, m3) = collision
    for f in range(1, 5):
        rows, length = _mask_contact(m2[f], m3[f])
        (line,) = _polylines(res.data, f)
        span = np.ptp(rows)
        assert line[0, 0] <= rows.min() + 0.1 * span and line[-1, 0] >= rows.max() - 0.1 * span
        traced = res.data.frame_data["length"][f, 0]
        # 10 % once the contact is established (measured 3.3, 2.3, 0.1 %); the first
        # contact (62 px of mask contact in patches, the tissues just touching) ends
        # ambiguously in dim rims: measured 23 %
        tol = 0.25 if f == 1 else 0.10
        assert abs(traced - length) <= tol * length, (f, traced, length)


def test_collision_footprint_channel(shared_dir):
    """With the phase channel as the footprint (--channels 0,1,2), as the lab segments it,
    the same contact is found."""
    root = shared_dir / "data" / "real" / "tissellation_cohenlab"
    res = _extract(
        [root / "c2.tif", root / "c3.tif", root / "c1.tif"], "two-channel", footprint=True
    )
    assert res.missing == [0]
    lengths = res.data.frame_data["length"][1:, 0]
    assert np.all(np.diff(lengths) > 0)  # the contact lengthens through frame 5
    assert 300 < lengths[-1] < 520


def _side_texture(gray, line, d=12.0, sigma=4.0):
    """Local standard deviation sampled ``d`` px on each side of the line (normal)."""
    import cv2

    g = gray.astype(np.float32)
    m = cv2.GaussianBlur(g, (0, 0), sigma)
    s = np.sqrt(np.maximum(cv2.GaussianBlur(g * g, (0, 0), sigma) - m * m, 0))
    t = np.gradient(line, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    normal = np.column_stack([-t[:, 1], t[:, 0]])
    out = []
    for sign in (1, -1):
        p = np.rint(line + sign * d * normal).astype(int)
        p[:, 0] = p[:, 0].clip(0, g.shape[0] - 1)
        p[:, 1] = p[:, 1].clip(0, g.shape[1] - 1)
        out.append(s[p[:, 0], p[:, 1]])
    return out


def test_scratch_assay_two_fronts(shared_dir):
    import cv2

    root = shared_dir / "data" / "real" / "scratchanalyseg"
    paths = [root / f"{k}.jpeg" for k in (0, 5, 10)]
    res = _extract(paths, "sheet", sigma=16.0, n_interfaces=2)
    data = res.data
    assert res.missing == [] and data.frame_label.tolist() == [0, 5, 10]
    assert res.axis == "y"
    gaps = []
    for f in range(3):
        left, right = _polylines(data, f)
        for line in (left, right):
            assert np.ptp(line[:, 0]) > 0.9 * 1531  # the front spans the field
        gaps.append(right[:, 1].mean() - left[:, 1].mean())
        assert 0.25 * 1531 < left[:, 1].mean() < right[:, 1].mean() < 0.8 * 1531
        gray = cv2.imread(str(paths[f]), cv2.IMREAD_GRAYSCALE)
        for line, tissue_side in ((left, 1), (right, 0)):
            a, b = _side_texture(gray, line)
            tissue, gap = (a, b) if tissue_side == 0 else (b, a)
            assert np.mean(tissue > gap) > 0.75
    # the wound closes: narrower after 10 h than at 0 h (PROVENANCE.md: visibly narrower)
    assert gaps[2] < 0.95 * gaps[0]


def test_phantast_demo_sheet_edge(shared_dir, tmp_path):
    from interfacelab.io.overlay import OverlayWriter

    path = shared_dir / "data" / "real" / "phantast_matlab" / "Demo_Image.tif"
    trace = TraceParams()
    with open_frames([str(path)]) as src, OverlayWriter(tmp_path / "o.png", n_frames=1) as ov:
        res = extract_image_frames(
            src, SegmentationParams(mode="sheet", sigma=4.0), trace, overlay=ov
        )
    assert res.missing == []
    (line,) = _polylines(res.data, 0)
    assert res.data.frame_data["length"][0, 0] > 150
    import tifffile

    gray = tifffile.imread(path).astype(np.float32).mean(axis=2)
    pts = line if res.axis == "y" else line[:, ::-1]  # back to (row, col)
    a, b = _side_texture(gray, pts, d=6.0, sigma=2.0)
    frac = np.mean(a > b)
    assert frac > 0.75 or frac < 0.25  # one side textured (cells), the other flat
    assert (tmp_path / "o.png").stat().st_size > 10_000


def test_collision_cli_with_overlays(shared_dir, tmp_path):
    """The command a user runs on the stack: JSON summary and both overlay kinds."""
    import cv2
    from typer.testing import CliRunner

    from interfacelab.cli.main import app

    root = shared_dir / "data" / "real" / "tissellation_cohenlab"
    runner = CliRunner()
    for overlay in ("o.png", "o.mp4"):
        args = [str(root / "c2.tif"), str(root / "c3.tif"), "-o", str(tmp_path / "i.h5")]
        args += ["--threshold-method", "triangle", "--overlay", str(tmp_path / overlay)]
        r = runner.invoke(app, ["extract", *args, "--json", "--force"])
        assert r.exit_code == 0, r.stderr
    import json

    res = json.loads(r.stdout)
    assert res["missing_frames"] == [0] and res["frames_found"] == 4
    assert res["units"] == "px" and res["pixel_size_um"] is None  # no calibration (PROVENANCE)
    png = cv2.imread(str(tmp_path / "o.png"))
    assert png is not None and min(png.shape[:2]) > 500  # a contact sheet of the 5 frames
    cap = cv2.VideoCapture(str(tmp_path / "o.mp4"))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 5

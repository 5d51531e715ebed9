"""ImageJ and Fiji ROI files (``.roi``, RoiSet ``.zip``): read as traced points, written
from interfaces. The files are read and written with ``roifile``.

Coordinates
-----------
interfacelab puts the centre of the pixel in row ``r``, column ``c`` at ``(y, x) = (r, c)``,
as NumPy, scikit-image and napari do. ImageJ's line selections (straight, segmented and
freehand lines) and point selections use the same origin: their integer coordinates are
pixel centres. Its area selections (polygon, freehand, traced) put integer coordinates on
pixel corners, so the centre of pixel ``(c, r)`` is at ``(c + 0.5, r + 0.5)``. Reading
therefore takes the vertices of line selections as they are and subtracts 0.5 pixel from
those of area selections; writing makes segmented lines (polylines) with ``x = column``,
``y = row`` in pixels, with sub-pixel (float32) coordinates. ImageJ x is the column and y
the row (y down), in pixels whatever the image's calibration.

Frames
------
A ROI's frame is its time position (``t_position``, hyperstacks), else its stack position
(``position``), else its z position, each counted from 1 by ImageJ and from 0 here; a ROI
without any position is on frame 0. ROIs on the same frame are its interfaces 0, 1, ...
in the order of the file. Written ROIs carry the stack position ``frame + 1``, which the
ROI Manager and overlays follow in a plain stack and in a hyperstack with one non-trivial
dimension.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from interfacelab.data import InterfaceData
from interfacelab.errors import InputError
from interfacelab.io.atomic import atomic_path

#: Suffixes of ImageJ ROI files: one ROI, or a RoiSet (a ZIP of ``.roi`` files).
ROI_SUFFIXES = (".roi", ".zip")
#: Integer coordinates ImageJ can store (the ``.roi`` format's range).
COORDINATE_RANGE = (-5000.0, 60535.0)
#: ImageJ's ROI subtypes that are not traced lines (``roifile.ROI_SUBTYPE`` values).
SUBTYPES = {1: "text", 2: "an arrow", 3: "an ellipse", 4: "an image", 5: "a rotated rectangle"}


def _types():
    import roifile

    t = roifile.ROI_TYPE
    line = {t.POLYLINE: "segmented line", t.FREELINE: "freehand line"}
    area = {t.POLYGON: "polygon", t.FREEHAND: "freehand area", t.TRACED: "traced outline"}
    other = {
        t.RECT: "a rectangle",
        t.OVAL: "an oval",
        t.LINE: "a straight line",
        t.ANGLE: "an angle",
        t.POINT: "a point selection",
        t.NOROI: "a composite shape",
    }
    return roifile, line, area, other


def read_roi_points(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read an ImageJ ``.roi`` file or RoiSet ``.zip`` as traced points.

    Parameters
    ----------
    path : path
        A ``.roi`` file (one selection) or a ``.zip`` of them (ImageJ's ROI Manager,
        More > Save...).

    Returns
    -------
    dict of (P,) float64 ndarray
        ``frame``, ``interface``, ``y`` (image row) and ``x`` (image column), in pixels with
        pixel centres at integers (see the module's notes): one row per vertex, each ROI
        one polyline in its own order.

    Raises
    ------
    InputError
        The file is not a ROI file or a ZIP of them, holds no ROI, or holds a selection
        that is not a line or an outline (a rectangle, an oval, a straight line, points,
        an ellipse, text, a composite shape), naming the ROI.
    """
    roifile, line, area, other = _types()
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file" if not p.exists() else f"{p}: not a file")
    try:
        rois = roifile.roiread(p)
    except zipfile.BadZipFile:
        raise InputError(
            f"{p}: not a ZIP file (an ImageJ ROI set is a .zip of .roi files)"
        ) from None
    except Exception as e:  # roifile raises ValueError and struct errors on foreign bytes
        raise InputError(f"{p}: not an ImageJ ROI file ({e})") from None
    if not isinstance(rois, list):
        rois = [rois]
    if not rois:
        raise InputError(f"{p}: no ROIs in this ROI set")
    cols: dict[str, list[np.ndarray]] = {"frame": [], "interface": [], "y": [], "x": []}
    counts: dict[int, int] = {}
    for k, roi in enumerate(rois):
        name = roi.name or f"#{k + 1}"
        kind = roi.roitype
        if roi.multi_coordinates is not None:
            what = "a composite shape"
        elif kind in other:
            what = other[kind]
        elif int(roi.subtype) > 0:  # text, arrow, ellipse, image, rotated rectangle
            what = SUBTYPES.get(int(roi.subtype), f"of subtype {int(roi.subtype)}")
        else:
            what = None
        if what is not None or (kind not in line and kind not in area):
            raise InputError(
                f"{p}: ROI {name!r} is {what or 'of type ' + str(int(kind))}, not a line; "
                "interfaces are read from segmented or freehand lines, polygons, freehand "
                "and traced outlines"
            )
        xy = np.asarray(roi.coordinates(), dtype=np.float64)
        if xy.ndim != 2 or xy.shape[0] == 0:
            raise InputError(f"{p}: ROI {name!r} has no coordinates")
        if kind in area:
            xy = xy - 0.5  # pixel corners -> pixel centres
        frame = _frame_of(roi)
        j = counts.get(frame, 0)
        counts[frame] = j + 1
        n = xy.shape[0]
        cols["frame"].append(np.full(n, float(frame)))
        cols["interface"].append(np.full(n, float(j)))
        cols["y"].append(xy[:, 1])
        cols["x"].append(xy[:, 0])
    return {c: np.concatenate(v) for c, v in cols.items()}


def _frame_of(roi) -> int:
    """The 0-based frame of a ROI: its t, else stack, else z position (1-based in ImageJ)."""
    for pos in (roi.t_position, roi.position, roi.z_position):
        if int(pos) > 0:
            return int(pos) - 1
    return 0


def roi_name(frame_label: int, interface: int) -> str:
    """The name a written ROI carries: ``f<frame>-i<interface>``, e.g. ``f0012-i0``."""
    return f"f{int(frame_label):04d}-i{int(interface)}"


def interface_xy(data: InterfaceData, px_per_unit: float) -> np.ndarray:
    """The points of ``data`` as ImageJ (x, y) = (column, row) pixels, shape (P, 2) float64.

    ``data.points`` are (along, height): (y, x) for orientation ``"y"``, (x, y) for ``"x"``;
    both are multiplied by ``px_per_unit`` (pixels per unit of ``data.units``).
    """
    pts = np.asarray(data.points, dtype=np.float64) * float(px_per_unit)
    return pts[:, ::-1].copy() if data.orientation == "y" else pts.copy()


def write_rois(
    path: str | os.PathLike,
    data: InterfaceData,
    *,
    px_per_unit: float,
    force: bool = False,
) -> dict:
    """Write each interface polyline as an ImageJ segmented-line ROI.

    Parameters
    ----------
    path : path
        ``.zip`` (a RoiSet: one ROI per frame and interface, ImageJ's ROI Manager opens
        it) or ``.roi`` (one ROI: the file must hold exactly one polyline).
    data : InterfaceData
        The interfaces, in ``data.units``.
    px_per_unit : float
        Pixels per unit of ``data.units`` (1 for px).
    force : bool
        Overwrite ``path``.

    Returns
    -------
    dict
        ``rois`` (M), ``points`` (P), ``frames`` (F), ``max_round_off_px`` (the largest
        difference, in pixels, between a written float32 coordinate and its float64 value).

    Raises
    ------
    InputError
        A ``.roi`` output for a file of several polylines; coordinates outside the range
        ImageJ stores (-5000 to 60535 px).
    """
    roifile, _, _, _ = _types()
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in ROI_SUFFIXES:
        raise InputError(f"{target}: ImageJ ROI output must end in .zip or .roi")
    m = data.n_polylines
    if m == 0:
        raise InputError(f"{target}: the input has no interface polylines to write")
    if suffix == ".roi" and m != 1:
        raise InputError(
            f"{target}: a .roi file holds one ROI and the input has {m} interface polylines; "
            "write a .zip ROI set"
        )
    xy = interface_xy(data, px_per_unit)
    lo, hi = COORDINATE_RANGE
    bad = ~((xy >= lo) & (xy <= hi)).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"{target}: point {i} lies at ({xy[i, 0]:.6g}, {xy[i, 1]:.6g}) px, outside the "
            f"range ImageJ ROIs store ({lo:g} to {hi:g} px); check --px-per-unit"
        )
    rois = []
    for i in range(m):
        a, b = data.offsets[i], data.offsets[i + 1]
        label = int(data.frame_label[data.frame[i]])
        roi = roifile.ImagejRoi.frompoints(
            xy[a:b], name=roi_name(label, data.interface[i]), position=label
        )
        roi.roitype = roifile.ROI_TYPE.POLYLINE
        roi.options = roifile.ROI_OPTIONS.SUB_PIXEL_RESOLUTION
        rois.append(roi)
    with atomic_path(target, force=force) as tmp:
        if suffix == ".roi":
            tmp.write_bytes(rois[0].tobytes())
        else:
            roifile.roiwrite(tmp, rois, mode="w")
    err = float(np.max(np.abs(xy.astype(np.float32).astype(np.float64) - xy)))
    return {"rois": m, "points": int(xy.shape[0]), "frames": data.n_frames, "max_round_off_px": err}

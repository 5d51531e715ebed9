"""What an image input is: its segmentation mode, the channels it needs, its length scale.

``interfacelab extract`` on microscopy frames guesses the mode from the input when none is
given (1-bit images are masks; two channels, or ``--channels A,B``, are two-channel
fluorescence; one channel of 16- or 32-bit integers in regions of one value is a label
image of cells; one channel otherwise is a sheet against the substrate), refuses channel layouts the
mode cannot read, and turns ``--pixel-size`` / ``--cell-size`` / ``--units`` and the
file's own pixel size into the unit of the stored interfaces (docs/images.md).
"""

from __future__ import annotations

from interfacelab.errors import InputError
from interfacelab.extract.labels import looks_like_labels
from interfacelab.extract.segment import SegmentationParams
from interfacelab.validation import require_positive

__all__ = [
    "check_channels",
    "check_types_option",
    "choose_mode",
    "default_interfaces",
    "image_scale",
    "segmentation_params",
]


def segmentation_params(
    mode: str,
    n_channels: int = 1,
    *,
    sigma: float | None = None,
    threshold=None,
    threshold_method: str = "otsu",
    min_area: float | None = None,
    channels: list[int] | None = None,
    mask_invert: bool = False,
) -> SegmentationParams:
    """The segmentation of ``mode`` for an input of ``n_channels`` channels.

    Two-channel mode with three ``channels`` reads the third as the cells' footprint; mask
    mode on two channels reads them as the masks of populations A and B.
    """
    return SegmentationParams(
        mode=mode,
        sigma=sigma,
        threshold=tuple(threshold) if threshold else None,
        threshold_method=threshold_method,
        min_area=min_area,
        footprint=mode == "two-channel" and channels is not None and len(channels) == 3,
        populations=2 if mode == "mask" and n_channels >= 2 else 1,
        invert=bool(mask_invert),
    )


def choose_mode(source, mode: str | None, channels: list[int] | None, where: str) -> str:
    """``mode``, or the one the input implies when it is None.

    Parameters
    ----------
    source : FrameSource
        The opened input (:func:`interfacelab.io.frames.open_frames`): its ``dtype`` and
        ``n_channels``.
    mode : str or None
        The mode given (``--mode``), None for auto.
    channels : list of int or None
        The planes picked (``--channels``).
    where : str
        The input's name, for errors.
    """
    if mode is None and source.dtype.kind == "b":
        return "mask"  # 1-bit images: masks made elsewhere
    if mode is None and _integer_labels(source):
        return "labels"  # uint16/uint32 label images (Cellpose, StarDist, ...)
    if mode is None and channels is not None and len(channels) in (2, 3):
        return "two-channel"  # A,B (and a footprint channel)
    if mode is None:
        if source.n_channels > 2:
            raise InputError(
                f"{where} has {source.n_channels} channels: give --mode (two-channel, "
                "one-label, sheet, mask or labels), and --channels for two-channel",
                option="mode",
            )
        return "two-channel" if source.n_channels == 2 else "sheet"
    return mode


def _integer_labels(source) -> bool:
    """Whether a one-channel input of 16- or 32-bit integers holds label images: its first
    frame is read and tested (:func:`interfacelab.extract.labels.looks_like_labels`)."""
    if source.n_channels != 1 or source.dtype.kind not in "ui" or source.dtype.itemsize < 2:
        return False
    for _, frame in source:
        return frame is not None and looks_like_labels(frame)
    return False


def check_types_option(mode: str, types, where: str | None = None) -> None:
    """Refuse ``--types`` outside labels mode, and labels mode without it."""
    if mode == "labels" and types is None:
        at = f"{where} is a label image: " if where else ""
        raise InputError(
            f"{at}--mode labels needs --types TYPES: a types image (each cell's mean "
            "intensity, thresholded) or a CSV label,type (A/B or 0/1)",
            option="types",
        )
    if mode != "labels" and types is not None:
        raise InputError(
            f"--types is for label images (--mode labels); this input is read in {mode} mode",
            option="types",
        )


def check_channels(
    source, mode: str, params: SegmentationParams, channels: list[int] | None, where: str
) -> None:
    """Refuse an input whose channels ``mode`` cannot read, naming the option to fix."""
    if mode == "labels" and source.n_channels != 1:
        raise InputError(
            f"{where} has {source.n_channels} channels: a label image has one (0 = "
            "background, one number per cell); pick it with --channels",
            option="channels",
        )
    if mode == "mask" and source.n_channels > 2:
        raise InputError(
            f"{where} has {source.n_channels} channels: mask mode reads one mask or two "
            "(populations A and B); pick them with --channels",
            option="channels",
        )
    need = params.n_channels
    if source.n_channels < need:
        raise InputError(
            f"{where}: {mode} mode needs {need} channels (one per population); the input "
            f"has {source.n_channels}. Give one file per channel, pick planes with "
            "--channels, or use --mode one-label",
            option="channels",
        )
    if channels is None and mode == "two-channel" and source.n_channels > 2:
        raise InputError(
            f"{where} has {source.n_channels} channels: say which two hold populations "
            "A and B with --channels A,B",
            option="channels",
        )


def default_interfaces(mode: str, params: SegmentationParams) -> str | int:
    """The interfaces traced when none are asked for: the fronts that span the field
    (``"auto"``) where one class meets the background (sheet, one-population mask), else 1."""
    one_class = mode == "sheet" or (mode == "mask" and params.populations == 1)
    return "auto" if one_class else 1


def image_scale(
    pixel_size: float | None,
    cell_size: float | None,
    units: str | None,
    meta_pixel_size: float | None,
    where: str,
) -> tuple[str, float, float | None]:
    """The units of the stored interfaces and their size in pixels.

    Parameters
    ----------
    pixel_size : float or None
        ``--pixel-size`` [µm/px]; None takes the file's (``meta_pixel_size``) if it has one.
    cell_size : float or None
        ``--cell-size`` [µm, or px without a pixel size]: lengths in cell diameters.
    units : {"px", "um", "cell"} or None
        ``--units``; None: µm when a pixel size is known, else px.
    meta_pixel_size : float or None
        The pixel size recorded in the file [µm/px].
    where : str
        The input's name, for errors.

    Returns
    -------
    units : str
        "px", "um" or "cell".
    scale : float
        Output units per pixel.
    pixel_size_um : float or None
        The pixel size used [µm/px].
    """
    px = require_positive("pixel_size", pixel_size) if pixel_size is not None else None
    if px is None and meta_pixel_size is not None:
        px = float(meta_pixel_size)
    if cell_size is not None:
        cs = require_positive("cell_size", cell_size)
        if units not in (None, "cell"):
            raise InputError(f"--cell-size gives units cell, not {units}", option="units")
        return "cell", (px if px is not None else 1.0) / cs, px
    if units == "cell":
        raise InputError("--units cell needs --cell-size", option="units")
    if units == "um" or (units is None and px is not None):
        if px is None:
            raise InputError(
                f"--units um needs --pixel-size: {where} has no pixel size in its metadata",
                option="units",
            )
        return "um", px, px
    return "px", 1.0, px

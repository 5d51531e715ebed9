"""The fixed choices of the options of extract and spectrum, declared once.

The library checks values against these tuples and the command line builds its choices
from them; like :mod:`interfacelab.parameters` (the simulations' parameters) this module
imports nothing, so ``--help`` loads no numpy.
"""

from __future__ import annotations

__all__ = ["AXES", "DETRENDS", "SEGMENTATION_MODES", "SPAN_MODES", "THRESHOLD_METHODS", "UNITS"]

#: Length units of interfaces: cell (sqrt of the mean cell area), pixels, micrometres.
UNITS = ("cell", "px", "um")
#: Direction of an interface in images: found from the frames, or given.
AXES = ("auto", "x", "y")
#: Segmentation modes of microscopy frames (docs/images.md); ``auto`` picks one per input.
SEGMENTATION_MODES = ("two-channel", "one-label", "sheet", "mask", "labels")
#: Automatic thresholds of the segmentation.
THRESHOLD_METHODS = ("otsu", "triangle")
#: How open interfaces of different extents share one window (docs/spectrum.md).
SPAN_MODES = ("auto", "common")
#: Detrending of open interfaces before the FFT: none, the end-point chord, a fitted line.
DETRENDS = ("none", "chord", "linear")

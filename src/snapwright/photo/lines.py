"""Straight line segments of a photo by the Line Segment Detector (von Gioi et al. 2010), the edges
that sketches snap to (thesis 6.5.2). OpenCV's implementation (``cv2.createLineSegmentDetector``)
does the detection; this module only prepares the image and converts the coordinates.

Coordinates follow :mod:`snapwright.photo.network`: pixels with the centre of the top-left pixel at
(0.5, 0.5). OpenCV puts that centre at (0, 0), so 0.5 is added. In that convention a picture
shrunk by ``scale`` (``cv2.resize`` with area averaging aligns pixel corners, not centres) maps back
by a plain division, which is what ``scale`` does here.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from snapwright.errors import SnapwrightError


@dataclass(frozen=True)
class LineSegments:
    """Segments of one image: ``lines`` (N, 4) float64 x1 y1 x2 y2 in full-resolution pixels,
    ``widths`` (N,) the width of the line-support region in pixels, ``nfa`` (N,) -log10 of the
    number of false alarms (larger = more meaningful; NaN where OpenCV did not report it)."""

    lines: np.ndarray
    widths: np.ndarray
    nfa: np.ndarray

    @property
    def lengths(self) -> np.ndarray:
        """(N,) segment lengths in pixels."""
        return segment_lengths(self.lines)


def to_gray(image: np.ndarray) -> np.ndarray:
    """An 8-bit single-channel copy of a grayscale (H, W), BGR (H, W, 3) or BGRA (H, W, 4) image
    of any numeric type (floats are read as 0..1 when their maximum is at most 1, else 0..255)."""
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.size == 0 or min(image.shape[:2]) < 2:
        raise SnapwrightError(f"expected a grayscale (H, W) or colour (H, W, 3|4) image, got shape {image.shape}",
                              "image")
    if image.ndim == 3:
        channels = image.shape[2]
        if channels == 1:
            image = image[:, :, 0]
        elif channels not in (3, 4):
            raise SnapwrightError(f"a colour image needs 3 or 4 channels, got {channels}", "image")
    if image.dtype != np.uint8:
        values = image.astype(np.float64)
        if not np.all(np.isfinite(values)):
            raise SnapwrightError("the image has NaN or infinite values", "image")
        if image.dtype == np.uint16:
            values = values / 257.0
        elif values.max(initial=0.0) <= 1.0 and np.issubdtype(image.dtype, np.floating):
            values = values * 255.0
        image = np.clip(np.rint(values), 0, 255).astype(np.uint8)
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)
    return np.ascontiguousarray(image)


def detect_line_segments(image: np.ndarray, scale: float = 1.0, *, min_length: float = 0.0) -> LineSegments:
    """LSD segments of ``image`` with widths and significance, detected on a copy shrunk by ``scale``
    (0 < scale <= 1; 0.5 halves both sides, about four times faster) and returned in the pixels of
    the full image. Segments shorter than ``min_length`` full-resolution pixels are dropped."""
    if not np.isfinite(scale) or not 0.0 < scale <= 1.0:
        raise SnapwrightError(f"must lie in (0, 1], got {scale}", "scale")
    gray = to_gray(image)
    height, width = gray.shape
    if scale < 1.0:
        size = (max(2, int(round(width * scale))), max(2, int(round(height * scale))))
        sx, sy = size[0] / width, size[1] / height           # the exact factors after rounding
        gray = cv2.resize(gray, size, interpolation=cv2.INTER_AREA)
    else:
        sx = sy = 1.0
    detector = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD)
    lines, widths, _precision, nfa = detector.detect(gray)
    if lines is None or len(lines) == 0:
        empty = np.zeros(0)
        return LineSegments(np.zeros((0, 4)), empty, empty.copy())
    lines = lines.reshape(-1, 4).astype(np.float64) + 0.5
    lines /= np.array([sx, sy, sx, sy])
    widths = (np.zeros(len(lines)) if widths is None else widths.reshape(-1).astype(np.float64)) / min(sx, sy)
    nfa = np.full(len(lines), np.nan) if nfa is None else nfa.reshape(-1).astype(np.float64)
    keep = segment_lengths(lines) >= min_length
    return LineSegments(lines[keep], widths[keep], nfa[keep])


def detect_segments(image: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """LSD line segments of ``image`` (grayscale or BGR, any size) as an (N, 4) float64 array of
    x1 y1 x2 y2 in full-resolution pixels (network convention: top-left pixel centre at 0.5, 0.5).
    ``scale`` < 1 detects on a shrunk copy (faster, fewer short segments), see
    :func:`detect_line_segments` for widths and significance."""
    return detect_line_segments(image, scale).lines


def segment_lengths(lines: np.ndarray) -> np.ndarray:
    """(N,) lengths of (N, 4) segments."""
    lines = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
    return np.hypot(lines[:, 2] - lines[:, 0], lines[:, 3] - lines[:, 1])


def segment_angles(lines: np.ndarray) -> np.ndarray:
    """(N,) undirected orientations of (N, 4) segments in radians, in [0, pi)."""
    lines = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
    return np.mod(np.arctan2(lines[:, 3] - lines[:, 1], lines[:, 2] - lines[:, 0]), np.pi)


#: shortest segment kept by :func:`shot_segments`, in full-resolution pixels
MIN_LENGTH = 10.0


def shot_segments(shot, *, max_side: int | None = None, crop: tuple[int, int, int, int] | None = None,
                  min_length: float = MIN_LENGTH) -> np.ndarray:
    """The LSD segments of a shot's photo, for the project store: (L, 5) float32 rows x1 y1 x2 y2
    width in the pixels of the undistorted PINHOLE camera (:mod:`snapwright.photo.undistort`), so
    that straight edges of the building are straight. ``max_side`` shrinks the photo for detection
    until its longer side is at most that many pixels; ``crop`` (x0, y0, x1, y1), in pixels, detects
    only inside that box (coordinates stay those of the whole photo)."""
    from snapwright.photo.undistort import undistort_image

    image, _pinhole = undistort_image(shot)
    x0 = y0 = 0
    if crop is not None:
        x0, y0, x1, y1 = (int(v) for v in crop)
        x0, y0 = max(0, x0), max(0, y0)
        x1, y1 = min(image.shape[1], x1), min(image.shape[0], y1)
        if x1 - x0 < 2 or y1 - y0 < 2:
            raise SnapwrightError(f"the crop {tuple(crop)} leaves no image", f"shot {shot.name}")
        image = image[y0:y1, x0:x1]
    scale = 1.0
    if max_side is not None:
        if max_side < 2:
            raise SnapwrightError(f"must be at least 2 pixels, got {max_side}", "max_side")
        scale = min(1.0, max_side / max(image.shape[:2]))
    found = detect_line_segments(image, scale, min_length=min_length)
    lines = found.lines + np.array([x0, y0, x0, y0], dtype=np.float64)
    return np.column_stack([lines, found.widths]).astype(np.float32)

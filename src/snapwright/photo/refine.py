"""Image-gradient lines near a sketched or snapped edge (issue 10; beyond thesis 6.5.2, which
snaps to LSD segments only).

Only the pixels of a thin band around the edge are read: the band is resampled (``cv2.remap``,
bilinear) on a grid of ``along`` x ``across`` points in the edge's frame, so a 12-megapixel photo
costs no more than a small one. A candidate line is given by its offsets across the edge at the
edge's two ends (``o1`` at the start, ``o2`` at the end); its contrast is the mean, over the
samples along it, of the intensity's derivative across the edge (outward positive), and its
significance that mean over its standard error (the spread of the derivative along the line
divided by the square root of the number of samples, at least a pixel apart): a line over a flat
or randomly textured region stays near zero whatever its offset. Texture correlated along a line
(a plaster's blotches) lets the best of many lines reach several standard errors by chance, so a
search over many lines (:func:`strongest_line`) also asks how far its best stands out of the
others. :func:`outermost_step` follows nested steps outward from a snapped line, :func:`refit`
fits a line below the samples, :func:`step_end` finds where a step along a line stops,
:func:`pivoted_line` the strongest line through a given point, :func:`wall_step` and
:func:`wall_line` whether a step lies on the wall (it goes on past the edge's ends with the wall inside it there). A band samples
the grey of a colour photo, or its colour without the grey (``chroma``), where two colours of one grey meet,
or how unlike the wall round a sketch (:func:`wall_round`) each sample is (``unlike``):
:func:`strip_unlikeness` tells whether the wall lies outside a line, :func:`wall_outside` finds the
nearest step that has it there.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from snapwright.errors import SnapwrightError

#: finest spacing of the samples across an edge, in pixels
FINEST_ACROSS = 0.25
#: samples along an edge at most (a long edge is sampled more than a pixel apart)
MAX_ALONG = 128
#: samples along an edge for a coarse search grid's lines
COARSE_ALONG = 32
#: the strips either side of a step whose intensity tells a wall line from an outline: from half a
#: pixel to this many pixels from it (a mortar line is 1-2 px wide, a brick course 4-6 px high)
WALL_STRIP = 3.0
#: the tilted lines :func:`wall_outside` looks at: end offsets on a grid of TILTED_CELLS cells a
#: side, the strongest TILTED_TRIES falls among them tested for the wall outside
TILTED_CELLS = 24
TILTED_TRIES = 8
#: grey from BGR (ITU-R 601, as cv2.cvtColor)
BGR_WEIGHTS = np.array([0.114, 0.587, 0.299], dtype=np.float32)


@dataclass(frozen=True)
class EdgeBand:
    """The derivative across an edge sampled in its frame: the edge runs from ``origin`` along the
    unit ``along_dir`` for ``length`` pixels, ``normal`` points outward; ``t`` (J,) the positions
    along it that were sampled (``step`` pixels apart, possibly beyond its ends), ``inner`` (J,)
    those on its middle, ``s`` (S,) the offsets across, ``derivative`` (J, S) the intensity's
    derivative along ``normal`` (grey levels per pixel, the central difference over two samples
    ``across`` pixels apart on either side), ``level`` (J, S) the intensity itself."""

    origin: np.ndarray
    along_dir: np.ndarray
    normal: np.ndarray
    length: float
    t: np.ndarray
    s: np.ndarray
    derivative: np.ndarray
    inner: np.ndarray
    step: float
    across: float
    level: np.ndarray

    def profile(self, o1: np.ndarray, o2: np.ndarray, rows: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """(contrast, significance) of the lines with end offsets ``o1``, ``o2`` (same shape, any),
        each the mean derivative along the line and that mean over its standard error, over the
        samples along the edge that ``rows`` (a boolean mask over ``t``) picks (default: the
        middle, ``inner``)."""
        values, shape = self._along(o1, o2, rows)
        if values is None:
            return np.zeros(shape), np.zeros(shape)
        mean = values.mean(axis=1, dtype=np.float64)
        spread = values.std(axis=1)
        significance = mean / np.maximum(spread / np.sqrt(values.shape[1]), 1e-6)   # samples >= 1 px apart
        return mean.reshape(shape), significance.reshape(shape)

    def contrast(self, o1: np.ndarray, o2: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The contrast alone of :meth:`profile` (no spread to take: a search's many lines)."""
        values, shape = self._along(o1, o2, rows)
        return np.zeros(shape) if values is None else values.mean(axis=1, dtype=np.float64).reshape(shape)

    def _along(self, o1: np.ndarray, o2: np.ndarray, rows: np.ndarray | None
               ) -> tuple[np.ndarray | None, tuple[int, ...]]:
        """The derivative along the lines of :meth:`profile` (None where ``rows`` picks nothing),
        and the lines' shape."""
        o1, o2 = np.broadcast_arrays(np.asarray(o1, dtype=np.float64), np.asarray(o2, dtype=np.float64))
        picked = np.flatnonzero(self.inner if rows is None else rows)
        return (self.sampled(self.derivative, o1, o2, picked) if len(picked) else None), o1.shape

    def sampled(self, field: np.ndarray, o1: np.ndarray, o2: np.ndarray, picked: np.ndarray) -> np.ndarray:
        """(C, len(picked)) the band's ``field`` (J, S) (``derivative`` or ``level``) along the C lines
        with end offsets ``o1``, ``o2`` at the rows ``picked`` (indices into ``t``), interpolated."""
        o1, o2 = np.broadcast_arrays(np.asarray(o1, dtype=np.float64), np.asarray(o2, dtype=np.float64))
        w = (self.t[picked] / self.length).astype(np.float32)
        first = ((o1.reshape(-1, 1) - self.s[0]) / self.across).astype(np.float32)
        last = ((o2.reshape(-1, 1) - self.s[0]) / self.across).astype(np.float32)
        position = first + (last - first) * w                                    # (C, J) in samples
        low = np.clip(position.astype(np.int32), 0, len(self.s) - 2)
        frac = np.clip(position - low, 0.0, 1.0)
        # gathered from the picked rows, flattened (faster than a 2D fancy index)
        rows = field[picked]
        flat = low + (np.arange(len(picked), dtype=np.int32) * rows.shape[1])[None, :]
        return np.take(rows, flat) * (1.0 - frac) + np.take(rows, flat + 1) * frac


def checked_image(image: np.ndarray) -> np.ndarray:
    """The photo as an array; a SnapwrightError unless it is grey (H, W) or colour (H, W, C)."""
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.size == 0:
        raise SnapwrightError(f"expected a grey (H, W) or colour (H, W, 3) image, got shape {image.shape}", "image")
    return image


def edge_band(image: np.ndarray, start: np.ndarray, end: np.ndarray, outward: np.ndarray, reach: float,
              trim: float = 0.15, beyond: float = 0.0, across: float = FINEST_ACROSS,
              along: float | None = None, chroma: bool = False,
              unlike: np.ndarray | None = None) -> EdgeBand | None:
    """The band of ``reach`` pixels either side of the edge ``start`` -> ``end`` (pixels, the
    network's convention: top-left pixel centre at 0.5, 0.5) in ``image`` (grey or BGR, read with
    its border replicated), sampled ``across`` pixels apart across the edge and ``along`` pixels
    apart along it (default: a pixel, or MAX_ALONG samples over a longer edge) from ``beyond``
    pixels before the edge's start to as far past its end; its middle leaves a ``trim`` share of
    its length out at either end (where the neighbouring edges' corners are). ``outward`` a vector
    on the side that counts as outside; ``chroma``: a colour image's colour without its grey (along
    the band's main axis of it) instead of its grey; ``unlike`` (a colour of the image's kind, grey or
    BGR): each sample's distance from it instead (how unlike the wall, :class:`Wall`, it is).
    None for an edge shorter than 3 samples."""
    image = checked_image(image)
    start, end = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    length = float(np.hypot(*(end - start)))
    along = max(1.0, length / MAX_ALONG) if along is None else along
    if length < 3 * along:
        return None
    d = (end - start) / length
    normal = np.array([-d[1], d[0]])
    if normal @ np.asarray(outward, dtype=np.float64) < 0:
        normal = -normal
    t = np.arange(-beyond, length + beyond + 1e-9, along)
    inner = (t >= trim * length) & (t <= (1.0 - trim) * length)
    half = reach + 2 * across
    s = np.arange(-half, half + 1e-9, across)
    t32, s32 = t.astype(np.float32)[:, None], s.astype(np.float32)[None, :]
    map_x = np.float32(start[0] - 0.5) + t32 * np.float32(d[0]) + s32 * np.float32(normal[0])     # (J, S)
    map_y = np.float32(start[1] - 0.5) + t32 * np.float32(d[1]) + s32 * np.float32(normal[1])
    band = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    if unlike is not None:
        band = _distance(band, unlike)
    elif band.ndim == 3 and chroma and band.shape[2] >= 3:
        band = _chroma(band[..., :3])
    elif band.ndim == 3:
        band = band[..., :3] @ BGR_WEIGHTS if band.shape[2] >= 3 else band[..., 0]
    derivative = (band[:, 4:] - band[:, :-4]) / (4 * across)
    return EdgeBand(start, d, normal, length, t, s[2:-2], derivative, inner, along, across, band[:, 2:-2])


def _chroma(band: np.ndarray) -> np.ndarray:
    """The colour samples (..., 3) along their main axis of colour without grey (their first
    principal component once each sample's mean over its channels is taken off), in grey levels."""
    colour = band - band.mean(axis=-1, keepdims=True)
    flat = colour.reshape(-1, 3)
    _, vectors = np.linalg.eigh(np.cov(flat, rowvar=False))
    return (colour @ vectors[:, -1].astype(np.float32)).astype(np.float32)


def _distance(samples: np.ndarray, colour: np.ndarray) -> np.ndarray:
    """The samples' (grey (J, S), or colour (J, S, C)) distance from ``colour``, in grey levels
    (fewer than three channels: the first one's)."""
    colour = np.asarray(colour, dtype=np.float32).reshape(-1)
    if samples.ndim == 2 or samples.shape[-1] < 3:
        grey = samples if samples.ndim == 2 else samples[..., 0]
        return np.abs(grey - colour[0]).astype(np.float32)
    return np.sqrt(((samples[..., :3] - colour[:3]) ** 2).sum(axis=-1)).astype(np.float32)


@dataclass(frozen=True)
class Wall:
    """The wall round a sketch: its median ``colour`` (grey: one value) and ``spread``, the median
    distance of its samples from that colour (its texture), in grey levels."""

    colour: np.ndarray
    spread: float


def wall_round(image: np.ndarray, corners: np.ndarray, outwards: list[np.ndarray], near: float,
               far: float) -> Wall:
    """The :class:`Wall` of the ring from ``near`` to ``far`` pixels outside the polygon ``corners``
    (K, 2), ``outwards[i]`` edge i's outward unit normal, sampled about a pixel apart (COARSE_ALONG
    samples along an edge at most): round a sketched window, the wall's."""
    image = checked_image(image)
    count = len(corners)
    map_x, map_y = [], []
    for i in range(count):
        a, b = corners[i], corners[(i + 1) % count]
        t = np.linspace(0.0, 1.0, int(np.clip(np.hypot(*(b - a)), 2, COARSE_ALONG)))[:, None]
        s = np.linspace(near, far, int(np.clip(far - near, 2, 8)))[None, :]
        map_x.append((a[0] - 0.5 + t * (b[0] - a[0]) + s * outwards[i][0]).ravel())
        map_y.append((a[1] - 0.5 + t * (b[1] - a[1]) + s * outwards[i][1]).ravel())
    xs = np.concatenate(map_x).astype(np.float32)[None, :]
    ys = np.concatenate(map_y).astype(np.float32)[None, :]
    samples = cv2.remap(image, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    samples = samples.reshape(-1) if image.ndim == 2 else samples.reshape(-1, image.shape[2])[:, :3]
    colour = np.median(samples, axis=0).reshape(-1)
    return Wall(colour, float(np.median(_distance(samples[None], colour))))


def strip_unlikeness(band: EdgeBand, o1: np.ndarray, o2: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """For the lines with end offsets ``o1``, ``o2`` (default: parallel to the band's edge, at
    ``o1``): how unlike the wall the photo is in the strip inside each and in the strip outside
    (from half a pixel to WALL_STRIP from it, at FINEST_ACROSS samples; wider, as the derivative's
    scale is, on coarser ones: :func:`strip_width`), medians along the band's middle, each (len(o1),);
    ``band`` samples the unlikeness (``edge_band(..., unlike=)``). An outline separates the
    opening's inside from the wall, so its outside is the wall's; a bar across the window (a
    transom, a mullion) has glass on both sides, a glass pane's edge the frame outside it."""
    o1 = np.asarray(o1, dtype=np.float64).reshape(-1)
    o2 = o1 if o2 is None else np.asarray(o2, dtype=np.float64).reshape(-1)
    scale = strip_width(band.across) / WALL_STRIP
    across = np.arange(0.5 * scale, WALL_STRIP * scale + 1e-9, band.across)
    shifts = np.concatenate([-across, across])[None, :]
    level = band.sampled(band.level, (o1[:, None] + shifts).ravel(), (o2[:, None] + shifts).ravel(),
                         np.flatnonzero(band.inner))
    level = np.median(level, axis=1).reshape(len(o1), 2, len(across)).mean(axis=2)
    return level[:, 0], level[:, 1]


def strip_width(across: float) -> float:
    """How far from a line :func:`strip_unlikeness` reads, on a band of samples ``across`` pixels
    apart: WALL_STRIP on the finest, in proportion on coarser ones (a 12-megapixel photo's band
    edges are as many samples wide as a small photo's)."""
    return WALL_STRIP * max(1.0, across / FINEST_ACROSS)


def wall_outside(band: EdgeBand, low: float, high: float, share: float, min_significance: float) -> Step | None:
    """The innermost step between the offsets ``low`` and ``high`` of a band that samples how unlike
    the wall the photo is (``edge_band(..., unlike=)``) whose outside is at most ``share`` of the
    inside's: where the unlikeness falls outward (a local minimum of its derivative, of
    ``min_significance`` standard errors) with the wall outside it (:func:`strip_unlikeness`); with
    none parallel to the band's edge, the strongest such fall among the lines tilted within that
    stretch (the edge's line went through one wrong end). None when there is none."""
    at = np.arange(low, high + 1e-9, band.across)
    contrast, significance = band.profile(at, at)
    padded = np.concatenate([[np.inf], contrast, [np.inf]])
    falls = np.flatnonzero((contrast <= padded[:-2]) & (contrast <= padded[2:]) & (significance <= -min_significance))
    if len(falls):
        inside, outside = strip_unlikeness(band, at[falls])
        walled = falls[outside <= share * inside]
        if len(walled):
            o = float(at[walled[0]])
            return _step(band, *_tilted(band, o, o, -1.0, 2 * band.across, band.across))
    spacing = max(band.across, (high - low) / TILTED_CELLS)
    grid = np.arange(low, high + 1e-9, spacing)
    a, b = (v.ravel() for v in np.meshgrid(grid, grid, indexing="ij"))
    contrast, significance = band.profile(a, b)
    order = np.argsort(contrast)
    order = order[(significance[order] <= -min_significance)][:TILTED_TRIES]
    if len(order) == 0:
        return None
    inside, outside = strip_unlikeness(band, a[order], b[order])
    walled = order[outside <= share * inside]
    if len(walled) == 0:
        return None
    return _step(band, *_tilted(band, float(a[walled[0]]), float(b[walled[0]]), -1.0, spacing, band.across))


@dataclass(frozen=True)
class Step:
    """A straight intensity step found in a band: ``line`` (x, y, dx, dy) with the direction of the
    band's edge, ``contrast`` its mean derivative outward (grey levels per pixel), ``significance``
    that over its standard error, ``offsets`` (o1, o2) its offsets at the band edge's two ends."""

    line: np.ndarray
    contrast: float
    significance: float
    offsets: tuple[float, float]


def _step(band: EdgeBand, o1: float, o2: float) -> Step:
    contrast, significance = band.profile(np.array(o1), np.array(o2))
    p = band.origin + o1 * band.normal
    q = band.origin + band.length * band.along_dir + o2 * band.normal
    d = (q - p) / np.hypot(*(q - p))
    return Step(np.array([p[0], p[1], d[0], d[1]]), float(contrast), float(significance), (float(o1), float(o2)))


def _thinned(rows: np.ndarray) -> np.ndarray:
    """Every few of the samples ``rows`` picks, about COARSE_ALONG of them (a coarse grid's lines
    differ by more than the noise of that many)."""
    return rows & (np.cumsum(rows) % max(1, int(rows.sum()) // COARSE_ALONG) == 0)


def _tilted(band: EdgeBand, o1: float, o2: float, polarity: float, reach: float, step: float) -> tuple[float, float]:
    """The (o1, o2) within ``reach`` of the given ends whose line has the strongest contrast of
    ``polarity``: searched on a grid of ``step``, then of a quarter of it, then refined by a
    parabola through the neighbouring parallel shifts (the coarse grid over COARSE_ALONG samples)."""
    for spacing, extent, rows in ((step, reach, _thinned(band.inner)), (step / 4, step, None)):
        grid = np.arange(-extent, extent + 1e-9, spacing)
        a, b = np.meshgrid(o1 + grid, o2 + grid, indexing="ij")
        contrast = band.contrast(a, b, rows)
        i, j = np.unravel_index(int(np.argmax(polarity * contrast)), contrast.shape)
        o1, o2 = float(a[i, j]), float(b[i, j])
    spacing = step / 4
    values = band.contrast(o1 + np.array([-spacing, 0.0, spacing]), o2 + np.array([-spacing, 0.0, spacing]))
    values = polarity * values
    curvature = values[0] - 2 * values[1] + values[2]
    if curvature < 0:
        shift = float(np.clip(0.5 * (values[0] - values[2]) / curvature, -1.0, 1.0)) * spacing
        o1, o2 = o1 + shift, o2 + shift
    return o1, o2


def outermost_step(band: EdgeBand, inner: float, outer: float, min_share: float, min_significance: float,
                   max_gap: float, wall_share: float, gap: float, max_continuation: float, stripe: float,
                   stripe_share: float) -> Step | None:
    """The outermost of the nested steps that continue the band line's own step outward, between
    ``inner`` pixels inside and ``outer`` outside the line, parallel to the strongest step there.

    Steps are local maxima of the contrast's magnitude (as a function of the offset) of at least
    ``min_share`` of the strongest and ``min_significance`` standard errors; the first is the one
    nearest the line, within ``inner`` of it. Outward from it, each further step within ``max_gap`` pixels of the last
    taken takes over (the reveal's outer edge beyond the frame's) unless the search ends first:
    the last step taken runs on past the edge's ends (its contrast over the band's samples more
    than ``gap`` pixels beyond them keeps more than ``max_continuation`` of its level: a sill, a
    string course), or the intensity halfway to the next step is the wall's (the median over the
    band's outer half) within ``wall_share`` of that step's height (the wall has begun), or the
    next step is the near side of a stripe on the wall (a lintel's, a shadow's): of the other
    polarity and followed within ``stripe`` pixels by a step of its own other polarity, the weaker
    of the two at least ``stripe_share`` of the stronger, or of the same polarity with the contrast before it turned
    significantly (half ``min_significance``) to the other. A step that runs on past the ends is
    passed over. A first step on the wall (:func:`wall_step`, ``max_continuation`` its share)
    gives way to the nearest step within ``outer`` inside it that is not. The step found is tilted
    and shifted to its best fit on the band's samples (:func:`refit` fits it on finer ones); None when the line itself (within ``inner``) is no step.
    """
    step = band.across
    offsets = np.arange(-inner, outer + stripe + 1e-9, step)     # the band must reach this far
    contrast = band.contrast(offsets, offsets)
    value = np.abs(contrast)
    within = offsets <= outer + 1e-9
    if within.sum() < 3 or not value[within].max() > 0:
        return None
    # the nested steps are parallel: take the direction of the strongest one (a segment's own
    # direction is off by a few tenths of a pixel over its length, which smears faint steps)
    strongest = int(np.argmax(np.where(within, value, -1.0)))
    o1, o2 = _tilted(band, offsets[strongest], offsets[strongest], float(np.sign(contrast[strongest])),
                     2 * step, step)
    tilt = 0.5 * (o2 - o1)
    least = None

    def steps(deepest: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """offsets from ``deepest`` inside out, their contrast and significance, and the steps
        among them (the innermost offset counts as a peak as the band's ends do), steps of at
        least ``min_share`` of the strongest within ``outer`` of the line"""
        nonlocal least
        at = np.arange(deepest, outer + stripe + 1e-9, step)
        found, significant = band.profile(at - tilt, at + tilt)
        size = np.abs(found)
        if least is None:
            least = min_share * float(size[at <= outer + 1e-9].max())
        padded = np.concatenate([[-np.inf], size, [-np.inf]])
        return at, found, significant, np.flatnonzero((size >= padded[:-2]) & (size >= padded[2:]) &
                                                      (size >= least) & (np.abs(significant) >= min_significance))

    offsets, contrast, significance, peaks = steps(-inner)
    near = peaks[np.abs(offsets[peaks]) <= max(inner, 2 * step)]
    if len(near) == 0:
        return None                                 # the line's own step is too faint to start from
    start = int(near[np.argmin(np.abs(offsets[near]))])
    outside = (band.t < -gap) | (band.t > band.length + gap)

    def on_wall(offset: float) -> bool:
        return _wall_line(band, offset, tilt, gap, max_continuation)

    if on_wall(float(offsets[start])):
        # the line's own step is one on the wall (a brick course, the eaves): the outline is the
        # nearest step inside it, within ``outer``, that is not
        deeper = steps(max(float(offsets[start]) - outer, float(band.s[0]) + step))
        inward = [int(j) for j in deeper[3][deeper[0][deeper[3]] < offsets[start] - 0.5 * step][::-1]
                  if not on_wall(float(deeper[0][j]))]
        if inward:
            offsets, contrast, significance, peaks = deeper
            start = inward[0]
    value = np.abs(contrast)
    within = offsets <= outer + 1e-9
    sign = np.sign(contrast)

    def runs_on(j: int) -> bool:                  # past the edge's ends, as a sill or a string course
        beyond = band.contrast(offsets[j:j + 1] - tilt, offsets[j:j + 1] + tilt, outside)
        return bool(outside.any()) and sign[j] * beyond[0] > max_continuation * value[j]

    # the mean intensity across the edge (up to a constant), and the wall's: its median over the
    # band's outer half
    level = np.cumsum(contrast) * step
    wall = float(np.median(level[offsets >= 0.5 * outer]))
    pixel = max(1, int(round(1.0 / step)))
    answer = start
    later = peaks[peaks > start]
    for n, k in enumerate(later):
        if not within[k] or offsets[k] - offsets[answer] > max_gap or runs_on(answer):
            break
        # the wall begins at the last step taken already: the intensity halfway to this one is the
        # wall's within ``wall_share`` of this one's height
        height = abs(level[min(k + pixel, len(level) - 1)] - level[max(k - pixel, 0)])
        if abs(level[(answer + k) // 2] - wall) < wall_share * height:
            break
        if sign[k] != sign[answer] and n + 1 < len(later):
            following = later[n + 1]
            if sign[following] != sign[k] and offsets[following] - offsets[k] <= stripe and \
                    min(value[k], value[following]) >= stripe_share * max(value[k], value[following]):
                break
        if sign[k] == sign[answer] and np.any(sign[answer] * significance[answer:k] <= -0.5 * min_significance):
            break                               # a stripe too faint to count as a step of its own
        if not runs_on(k):
            answer = k
    o = float(offsets[answer])
    return _step(band, *_tilted(band, o - tilt, o + tilt, float(sign[answer]), 2 * step, step))


def wall_step(band: EdgeBand, found: Step, gap: float, share: float) -> bool:
    """Whether the step ``found`` on the band lies on the wall, not on an outline (the band must
    reach more than ``gap`` pixels past the ends; see :func:`_wall_line`)."""
    o1, o2 = found.offsets
    return _wall_line(band, 0.5 * (o1 + o2), 0.5 * (o2 - o1), gap, share)


def wall_line(image: np.ndarray, start: np.ndarray, end: np.ndarray, outward: np.ndarray, gap: float,
              stretch: float, share: float, trim: float, across: float = FINEST_ACROSS) -> bool:
    """Whether the step along the line ``start`` -> ``end`` (an edge's ends on it) lies on the
    wall, tested on a band along it reaching ``gap`` to ``gap + stretch`` pixels past its ends (see
    :func:`_wall_line`; ``trim`` the share of the band's length left out at either end)."""
    band = edge_band(image, start, end, outward, WALL_STRIP + 1.0, trim=trim, beyond=gap + stretch, across=across)
    return band is not None and _wall_line(band, 0.0, 0.0, gap, share)


def _wall_line(band: EdgeBand, offset: float, tilt: float, gap: float, share: float) -> bool:
    """Whether the step at ``offset`` (tilted by ``tilt``) lies on the wall, not on an outline: past
    both of the edge's ends (more than ``gap`` pixels) it goes on, within a pixel across, with more
    than ``share`` of its contrast and of its height (the intensities either side of it), and the
    intensity just inside it is nearer the one inside it along the edge's middle than the one
    outside. An outline's inside changes at its corners (the frame or the reveal gives way to the
    wall); a brick course's, an eaves', does not (issue 10: a mortar line 4 px above a window's
    frame on hip seed 1, the eaves 15-17 px above a window under them on gable seed 1)."""
    strip = np.arange(0.5, WALL_STRIP + 1e-9, band.across)

    def level(offsets: np.ndarray, rows: np.ndarray) -> float:
        picked = np.flatnonzero(rows)
        return float(np.median(band.sampled(band.level, offsets - tilt, offsets + tilt, picked).mean(axis=0)))

    contrast = band.contrast(np.array(offset - tilt), np.array(offset + tilt))
    sign = float(np.sign(contrast))
    near = offset + np.arange(-1.0, 1.0 + 1e-9, band.across)
    ends = (band.t < -gap, band.t > band.length + gap)
    for rows in ends:                   # the cheaper test first: most outlines' steps stop
        if not rows.any() or float(np.max(sign * band.contrast(near - tilt, near + tilt, rows))) <= \
                share * abs(float(contrast)):
            return False
    inside, outside = level(offset - strip, band.inner), level(offset + strip, band.inner)
    for rows in ends:
        inside_beyond, outside_beyond = level(offset - strip, rows), level(offset + strip, rows)
        if (inside_beyond - outside_beyond) * (inside - outside) <= share * (inside - outside) ** 2 or \
                abs(inside_beyond - inside) >= abs(inside_beyond - outside):
            return False
    return True


def refit(image: np.ndarray, band: EdgeBand, found: Step, trim: float, unlike: np.ndarray | None = None) -> Step:
    """``found`` (a step of ``band``) fitted again on a band of FINEST_ACROSS samples round it
    (``trim`` as ``band``'s) where ``band``'s are coarser: on coarse samples, whose derivative is
    linear between them, lines tilted by up to a sample at either end score alike; ``unlike`` as
    ``band`` was sampled (see :func:`edge_band`)."""
    if band.across <= FINEST_ACROSS:
        return found
    o1, o2 = found.offsets
    start = band.origin + o1 * band.normal
    end = band.origin + band.length * band.along_dir + o2 * band.normal
    fine = edge_band(image, start, end, band.normal, 2 * band.across, trim=trim, along=band.step, unlike=unlike)
    if fine is None:
        return found
    return _step(fine, *_tilted(fine, 0.0, 0.0, float(np.sign(found.contrast)), band.across, FINEST_ACROSS))


def strongest_line(band: EdgeBand, reach: float, min_significance: float, min_contrast: float,
                   cells: int = 16, polarity: float = 0.0) -> Step | None:
    """The line of strongest contrast (either polarity) whose ends lie within ``reach`` pixels of
    the band edge's ends, searched on a grid of at most (2 ``cells`` + 1)^2 end offsets and refined
    on finer grids; None unless it has ``min_significance`` standard errors and ``min_contrast``
    times the spread of the grid's contrasts (their median absolute deviation, as a standard
    deviation): over a textured wall, whose texture is correlated along a line, the best of
    thousands of lines has several standard errors by chance, but stands no further out of the
    other lines' contrasts than chance allows. ``polarity`` +1 or -1: only lines whose contrast has
    that sign (0: either)."""
    step = max(2 * band.across, reach / cells)
    grid = np.arange(-reach, reach + 1e-9, step)
    a, b = np.meshgrid(grid, grid, indexing="ij")
    thinned = _thinned(band.inner)
    contrast = band.contrast(a, b, thinned)
    i, j = np.unravel_index(int(np.argmax(polarity * contrast if polarity else np.abs(contrast))), contrast.shape)
    spread = 1.4826 * float(np.median(np.abs(contrast - np.median(contrast))))
    if polarity * contrast[i, j] < 0 or abs(contrast[i, j]) < min_contrast * spread or \
            abs(float(band.profile(a[i, j], b[i, j], thinned)[1])) < min_significance:
        return None
    polarity = float(np.sign(contrast[i, j]))
    o1, o2 = float(a[i, j]), float(b[i, j])
    while step > band.across:
        o1, o2 = _tilted(band, o1, o2, polarity, step, step / 2)
        step /= 2
    found = _step(band, o1, o2)
    return found if abs(found.significance) >= min_significance else None


def pivoted_line(band: EdgeBand, low: float, high: float, min_significance: float) -> Step | None:
    """The line of strongest contrast (either polarity) through the band edge's start whose offset at
    the edge's end lies between ``low`` and ``high`` pixels: a grid of the band's sample spacing,
    then a parabola; None unless it has ``min_significance`` standard errors."""
    grid = np.arange(low, high + 1e-9, band.across)
    contrast = band.contrast(np.zeros_like(grid), grid)
    k = int(np.argmax(np.abs(contrast)))
    o2 = float(grid[k])
    if 0 < k < len(grid) - 1:
        values = np.abs(contrast[k - 1:k + 2])
        curvature = values[0] - 2 * values[1] + values[2]
        if curvature < 0:
            o2 += float(np.clip(0.5 * (values[0] - values[2]) / curvature, -1.0, 1.0)) * band.across
    found = _step(band, 0.0, o2)
    return found if abs(found.significance) >= min_significance else None


def step_end(image: np.ndarray, line: np.ndarray, inside: np.ndarray, near: np.ndarray, reach: float,
             outward: np.ndarray, run: float, across: float = FINEST_ACROSS) -> np.ndarray | None:
    """Where the intensity step along ``line`` (x, y, dx, dy) ends beyond ``near`` (a point by the
    line's end, within ``reach`` pixels either side), coming from ``inside`` (a point by the line's
    middle, where the step is): the first place within that stretch after which the derivative
    across the line stays below half its median between ``inside`` and the stretch for ``run``
    pixels; ``outward`` fixes which side is outside. None when the step has no clear level or
    does not end within the stretch."""
    origin, d = line[:2], line[2:] / np.hypot(*line[2:])
    a, b = float((inside - origin) @ d), float((near - origin) @ d)
    toward = 1.0 if b >= a else -1.0
    start = origin + a * d
    end = origin + (b + toward * (reach + run)) * d
    step = max(0.5, run / 6)
    band = edge_band(image, start, end, outward, across, trim=0.0, across=across, along=step)
    if band is None:
        return None
    along = band.t                                          # from ``inside`` toward ``near``
    level = band.derivative.mean(axis=1)
    first = abs(b - a) - reach
    if first <= 1.0:
        return None
    body = level[along < first]
    polarity = float(np.sign(np.median(body)))
    strength = polarity * float(np.median(body))
    if strength <= 0 or np.mean(polarity * body > 0.5 * strength) < 0.75:
        return None
    weak = polarity * level < 0.5 * strength
    window = max(2, int(round(run / step)))
    for k in np.flatnonzero((along >= first) & weak):
        if k + window <= len(weak) and weak[k:k + window].all():
            if k == 0 or along[k] <= first:
                return None
            # the half-level crossing between the last strong sample and the first weak one
            hi, lo = polarity * level[k - 1], polarity * level[k]
            # (no crossing to place where the samples do not fall: the last strong one then)
            share = (hi - 0.5 * strength) / (hi - lo) if hi - lo > 1e-6 * strength else 0.0
            return band.origin + (along[k - 1] + step * share) * band.along_dir
    return None

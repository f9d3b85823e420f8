"""Edge snapping of a coarse polygon sketched on a shot (thesis 6.5.2, figure 6.3).

Each sketched edge looks for LSD segments (:mod:`snapwright.photo.lines`) that are nearly parallel
to it and close to it over part of its length; the best-supported line among them (collinear pieces
of one broken image edge add up) replaces the edge, fitted by total least squares through the
pieces (a piece counts as on a line when its middle is and it turns by at most 2 degrees, or when
both its ends are and it turns by at most SHORT_TURN: a mullion splits a window's top edge into
short pieces a few degrees apart). One refinement of the thesis' rule, measured on synthetic
windows (issue 10): "nearly parallel" is relative to what the sketch can tell. An edge drawn with
corners a few pixels off has an uncertain direction when it is short, and any line inside the
edge's distance band is at most atan(2 x tolerance / length) off it, so a short edge accepts that
much (a window seen obliquely has sides of 30-60 px, whose 10 px sketches are often more than 10
degrees off).

Nested outlines, beyond the thesis (6.5.2 takes a nearly parallel, close line): a window's opening
encloses the frame's edge and the glass's, parallel lines 2-8 px inside it and about as well
supported, and a sketch with corners 10 px off cannot tell them apart by distance. Where the
distance band is wider than NESTED_REACH pixels, an edge therefore takes the outermost of the
lines that pool nearly the best-scored one's support (NESTED_SUPPORT) with a piece of a quarter
of the edge (a brick course's short mortar pieces pool as well), lie within NESTED_DEPTH of the
sketch's size outside the best-scored line (a stone surround lies further out) and end with the
edge (a sill, a lintel or a string course runs on past the corners); the best-scored line may
itself fail these tests and give way to one inside it. Measured on synthetic windows (issue 10,
tests/test_photo_sketch_synthetic.py, gable seed 1): 56 of 280 sketches within 2 px instead of 17
on the old textures, 139 instead of 42 on the present ones. An unbounded outermost rule (22 % then)
put a window sketched on a recessed pane's plane 0.32 m off in the editor's multi-shot test and
snaps Sceaux's window (tests/test_photo_real.py) to its surround 45 px out; a short-range snap (a
suggestion's finishing snap, 2 px) keeps the best-scored line.

With the photo at hand (``image``; beyond the thesis, which snaps to LSD segments only), the
lines move onto the photo's intensity steps (:mod:`snapwright.photo.refine`, a band round each
edge resampled, nothing else of the photo read), in three passes. LSD puts one segment on the
stronger of two parallel steps a few pixels apart, so a synthetic window's segment often lies on
the glass's or the frame's edge 2-5 px inside the reveal's faint outer one, the outline, and
misses the outline of a top or bottom reveal about as bright as the wall altogether. (1) A
snapped edge's line moves from its own step outward over the nested steps beyond it, each within
NESTED_STEP pixels of the last, to the outermost one before the wall begins (WALL_SHARE), a stripe
on the wall (STRIPE_*) or a step that runs on past the corners (END_*), then to its best-fitting
sub-pixel line. An outline is a closed contour: past its corners its inside gives way to the
wall. A step that goes on past both corners with the wall inside it there as along the edge (its
height kept, the intensity inside it nearer the edge's inside than its outside: END_CONTINUATION)
is a line on the wall, a brick course or the eaves: the edge's line starts from the nearest step
inside it that is not (within the nested depth), or, with none, the edge counts as unmatched and
is left to passes (2) and (3), where (3) does not take such a line either. (2) An edge without a
line, or whose line lies well inside (END_OVERRIDE) where its two neighbours' steps end, takes
the line through those ends: the side reveals' steps stop at the corners of an invisible top or
bottom edge. Where those ends disagree (a side's step can
stop early, at a bar across the window or where the glass lightens), the line is the strongest
step through the outer end instead (its far end outside the inner one); a line a pass (2) placed
then moves out over the nested steps beyond it as in (1) (the neighbours' steps may end at the
frame's corners, inside a faint reveal). In a quadrilateral such a line may turn from its
sketched edge by more than the sketch's angle tolerance when it stays within OPPOSITE_TURN of the
opposite edge's line (a short edge whose corners are both 10 px off turns by up to 30 degrees).
A short-range snap (a suggestion's finish) leaves pass (2) out. (3) An edge still without a line
takes the strongest straight step in its distance band when it stands out of the band's noise
(SEARCH_*); an edge over a flat wall stays unmatched. Where the grey shows no step, the searches of
(2) and (3) (there only between two snapped neighbours) look at a colour photo's colour without its
grey (blue glass against red brick of one grey), and (3) then at how unlike the wall the photo is
(below), for a step where that falls outward.

The wall outside, beyond the thesis: an outline separates the opening from the wall, so just
outside it the photo is the wall's (the median colour of the ring one to two tolerances outside
the sketch, :func:`snapwright.photo.refine.wall_round`). A line whose outside strip is more than
WALL_OUTSIDE_SHARE as unlike the wall as its inside strip, while its inside is unlike the wall
(more than WALL_UNLIKE times the wall's own spread, its texture), is inside the outline: a
transom or a mullion (glass on both sides), a glass pane's edge inside a wide frame (the frame
outside it). After passes (1) and (2), and for a line pass (3) found, such a line moves out to
the nearest step within WALL_REACH tolerances that has the wall outside it (the unlikeness
falling outward), or, with none parallel to it, turns onto the strongest such step tilted within
that stretch (a line put through one wrong end: a side's step that stopped early), then moves on
over the nested steps beyond it as in (1); a short-range snap leaves this out as it does pass (2).
An invisible edge's line (a top reveal as bright as the wall) has the wall on both sides and
stays. Pass (3) takes no line with the wall inside it and something else outside (the roof above
the eaves: the boundary of something beyond the sketch). Measured (the loop of
tests/test_photo_sketch_synthetic.py over the three networks, 10 px sketches within 2 px): 710 ->
728 of 730; the moves after passes (1) and (2) alone 721, with the unlikeness searched in pass (3)
724, the move after pass (3) 725, the unlikeness also where the grey's step was the eaves' (a wall
line) 727, the tilted lines 728. On sketch seeds the rule was not first made on: 10-19 703 -> 726,
20-29 696 -> 723 (WALL_REACH 1.5 instead of 1, the search's significance instead of the step's
and the wall-inside test were chosen on these), 30-39, looked at only at the end, 708 -> 726;
sketches 5 px off (seeds 0-9) 709 -> 730. Every sketch that fails on them failed before too.

Measured (tests/test_photo_sketch_synthetic.py,
10 px sketches within 2 px, segments only -> with the photo): gable seed 1 139 -> 279 of 280 (50 %
-> 99.6 %), gable seed 2 120 -> 190 of 190
(63 % -> 100 %), hip seed 1 163 -> 259 of 260 (63 % -> 99.6 %; 249 before the wall lines: they put
a brick course 4 px above a frame and the eaves 15 px above a window, both taken by the segments,
back, 702 -> 710 of 730 over the three, then 728 with the wall outside); before the pivot, the second pass
(1), the opposite edge's direction, the colour and REFINE_SHARE 0.1 (0.15 missed a shaded reveal
whose outer step is 0.14 of the frame's): 255, 176, 237 (what each added and what is left:
tests/test_photo_sketch_synthetic.py).
Sceaux's and Strecha's windows pass the same checks with the photo as without it
(tests/test_photo_real.py, "photo"); what they ruled out is noted at the constants (Sceaux's
stone joints 5-9 px outside its frame, its sill's end, Strecha's surround's end).

Corners become the intersections of consecutive edge lines; an edge without a match keeps
its sketched line, so its corners slide along it to meet snapped neighbours, and a corner between
two unmatched edges stays where it was sketched.

Pixels throughout, in the convention of the segments (normally the network's: top-left pixel
centre at 0.5, 0.5). Speed: segments are filtered with vectorised tests, first against the
sketch's bounding box grown by the distance tolerance, then per edge; a sketch against the ~15 000
segments of a 12-megapixel photo takes about a millisecond, with the photo 5-20 ms
(BENCHMARKS.md, "Photo sketching" and "Edge snapping on synthetic photos"); a line moved out to
the wall's side adds a few milliseconds (a 1000 px window with a transom at 12 MP: 19 ms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.photo.refine import (FINEST_ACROSS, Step, Wall, edge_band, outermost_step, pivoted_line, refit,
                                    step_end, strip_unlikeness, strip_width, strongest_line, wall_line, wall_outside,
                                    wall_round, wall_step)

#: default distance tolerance as a fraction of the image diagonal
DISTANCE_FRACTION = 0.015
#: a piece whose both ends lie on a line joins it when it turns by at most this many degrees
#: (short pieces' directions are uncertain by a few degrees; the middle-and-direction test
#: alone allows 2; 4 fails the Strecha corner of tests/test_photo_real.py)
SHORT_TURN = 3.0
#: nested outlines (see the module docstring): with a distance band wider than this many pixels
#: an edge takes the outermost line that
NESTED_REACH = 4.0
#: ... pools at least this share of the best-scored line's support,
NESTED_SUPPORT = 0.8
#: ... has a piece of at least this share of the edge's length (mortar pieces are a brick long),
NESTED_PIECE = 0.25
#: ... lies at most this share of the sketch's smaller extent outside the best-scored line,
NESTED_DEPTH = 0.2
#: ... and ends with the edge: long pieces on its line cover at most NESTED_OPEN of the stretches
#: from NESTED_GAP to NESTED_GAP + NESTED_EXT edge lengths past either end
NESTED_OPEN = 0.3
NESTED_GAP = 0.25
NESTED_EXT = 0.3
#: with the photo at hand (see the module docstring). Widths marked (tol) are shares of the distance
#: tolerance (measured at 640 x 480, whose default tolerance is 12 px), those marked (extent) of
#: the sketch's smaller extent. (1) A snapped edge's line starts from its own step (within
#: REFINE_INNER px) and reaches out to NESTED_DEPTH (extent) or 1 (tol), over steps (local maxima of
#: the contrast) of REFINE_SHARE of the band's strongest and STEP_SIGNIFICANCE standard errors
#: (0.1: a shaded side reveal's outer step is 0.14 of its frame's on gable seed 2; 0.15 missed it),
REFINE_INNER = 1.0
REFINE_SHARE = 0.1
STEP_SIGNIFICANCE = 12.0
#: ... each at most NESTED_STEP px beyond the last taken: LSD resolves parallel steps further apart
#: (the nested rule chooses among them), not closer ones (a synthetic reveal 2-5 px wide gives one
#: segment, on its stronger edge); 6 px, not more: Sceaux's frame (tests/test_photo_real.py) has
#: weak stone joints 6-9 px outside it,
NESTED_STEP = 6.0
#: ... while the intensity halfway to the next step is not yet the wall's (the band's outer half)
#: within WALL_SHARE of the next step's height (Sceaux's frame has a stone joint 5.6 px outside it),
WALL_SHARE = 0.5
#: ... measured over the edge's middle (a REFINE_TRIM share of its length left out at either end),
#: while the last step taken ends with the edge and passing over steps that do not: contrast over
#: the stretches END_GAP to END_GAP + END_STRETCH (tol) past the ends at most END_CONTINUATION of
#: the step's (a sill, a string course; a step that keeps END_CONTINUATION of its contrast and its
#: height there, the wall inside it, is a line on the wall: see the module docstring),
REFINE_TRIM = 0.1
END_GAP = 0.25
END_STRETCH = 0.5
END_CONTINUATION = 0.5
#: ... and ending before a stripe on the wall: a step of the other polarity followed within
#: STRIPE_WIDTH (tol) by one of its own other polarity, the weaker at least STRIPE_SHARE of the
#: stronger (a lintel's edge 2-4 px above a synthetic window).
STRIPE_WIDTH = 0.25
STRIPE_SHARE = 0.6
#: (2) An edge with no line, or with one more than END_OVERRIDE (extent) inside where its
#: neighbours' steps end (fall below half their level for END_RUN (tol)), takes the line through
#: both ends, or, when they lie more than END_PARALLEL (tol) apart across it, the line parallel to
#: its own through the outer one (a side's step can stop at the frame's corner), when that turns
#: from the sketched edge by no more than the edge's angle tolerance. 0.2: at 0.15 Strecha's
#: window (tests/test_photo_real.py) takes its surround's right end 14 px outside the frame,
#: which the other views' segments do not show; 0.1 puts Sceaux's second view on the sill's end
#: 5-7 px outside; 0.25 loses 11 of 280 sketches.
END_RUN = 0.25
END_OVERRIDE = 0.2
END_PARALLEL = 0.33
#: ... (an unmatched edge of a quadrilateral may turn from its sketched direction further, as its
#: sketched corners are off, but by at most OPPOSITE_TURN degrees from the opposite edge's line)
OPPOSITE_TURN = 20.0
#: (3) An edge still without a line takes the strongest straight step in its distance band (a
#: SEARCH_TRIM share of its length left out at either end, where the sketched corners are off)
#: with SEARCH_SIGNIFICANCE standard errors and SEARCH_CONTRAST times the spread of the band's
#: lines' contrasts (over the plaster of tests/photo_scene.py the best line reaches 8.6 standard
#: errors, the texture being correlated along it, but 4.7 spreads).
SEARCH_SIGNIFICANCE = 8.0
SEARCH_CONTRAST = 8.0
SEARCH_TRIM = 0.2
#: the wall outside (see the module docstring): a line is inside the outline when the strip outside
#: it is more than WALL_OUTSIDE_SHARE as unlike the wall as the strip inside, and the inside more
#: than WALL_UNLIKE times the wall's spread (2, not 3: a synthetic window's dark glass is 53 grey
#: levels from its dark brick, whose spread is 18; an invisible top edge's inside is the wall's);
#: such a line moves out at most WALL_REACH tolerances (a mullion 11-12 px inside a window whose
#: sketch is 10 px off at 12 px tolerance), to a step of SEARCH_SIGNIFICANCE standard errors (a
#: step slightly tilted from the bar's line has a larger spread along it)
WALL_OUTSIDE_SHARE = 0.5
WALL_UNLIKE = 2.0
WALL_REACH = 1.5
#: samples across an edge: the tolerance / ACROSS_SAMPLES apart and at least FINEST_ACROSS (the
#: derivative's scale grows with them: finer ones put Sceaux's edges on its stone's fine joints);
#: a line found on them is fitted again on FINEST_ACROSS samples
ACROSS_SAMPLES = 48


@dataclass(frozen=True)
class PreparedSegments:
    """Segments with what every sketch needs precomputed (build once per shot and reuse):
    ``lines`` (N, 4) x1 y1 x2 y2, ``start`` / ``end`` (N, 2), unit ``direction`` (N, 2),
    ``length`` (N,), ``box`` (N, 4) xmin ymin xmax ymax."""

    lines: np.ndarray
    start: np.ndarray
    end: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    box: np.ndarray


def prepare_segments(segments: np.ndarray | PreparedSegments, min_length: float = 0.0) -> PreparedSegments:
    """(N, 4+) segments (extra columns such as a width are ignored) ready for :func:`snap_sketch`;
    segments shorter than ``min_length`` pixels, degenerate or not finite are left out."""
    if isinstance(segments, PreparedSegments):
        return segments
    lines = np.asarray(segments, dtype=np.float64)
    if lines.size == 0:
        lines = np.zeros((0, 4))
    if lines.ndim != 2 or lines.shape[1] < 4:
        raise SnapwrightError(f"expected (N, 4) segments x1 y1 x2 y2, got shape {lines.shape}", "segments")
    lines = lines[:, :4]
    delta = lines[:, 2:] - lines[:, :2]
    length = np.hypot(delta[:, 0], delta[:, 1])
    keep = np.isfinite(lines).all(axis=1) & (length > max(min_length, 1e-9))
    lines, delta, length = lines[keep], delta[keep], length[keep]
    box = np.column_stack([np.minimum(lines[:, 0], lines[:, 2]), np.minimum(lines[:, 1], lines[:, 3]),
                           np.maximum(lines[:, 0], lines[:, 2]), np.maximum(lines[:, 1], lines[:, 3])])
    return PreparedSegments(lines, lines[:, :2].copy(), lines[:, 2:].copy(), delta / length[:, None], length, box)


@dataclass(frozen=True)
class SketchSnap:
    """The outcome of :func:`snap_sketch` for a sketch of K corners (edge i runs from corner i to
    corner i + 1, the last back to the first).

    ``corners`` (K, 2) the snapped polygon; ``sketch`` (K, 2) as drawn; ``snapped`` (K,) bool per
    edge; ``segment`` (K,) the index (into the prepared segments) of the segment each edge matched,
    -1 for none; ``support`` (K,) the fraction of each edge's length covered by its matched line;
    ``lines`` (K, 4) each edge's final line as a point and a unit direction (x, y, dx, dy)."""

    corners: np.ndarray
    sketch: np.ndarray
    snapped: np.ndarray
    segment: np.ndarray
    support: np.ndarray
    lines: np.ndarray

    @property
    def shifts(self) -> np.ndarray:
        """(K,) how far each corner moved, in pixels."""
        return np.hypot(*(self.corners - self.sketch).T)


def check_sketch(sketch: np.ndarray, name: str = "sketch") -> np.ndarray:
    """The sketch as a (K, 2) float array with K >= 3 distinct corners (a repeated closing corner is
    dropped); a SnapwrightError for an empty, short, non-finite or zero-area sketch."""
    corners = np.asarray(sketch, dtype=np.float64)
    if corners.size == 0:
        raise SnapwrightError("the sketch is empty", name)
    if corners.ndim != 2 or corners.shape[1] != 2:
        raise SnapwrightError(f"expected (K, 2) pixel corners, got shape {corners.shape}", name)
    if not np.all(np.isfinite(corners)):
        raise SnapwrightError("the sketch has NaN or infinite coordinates", name)
    if len(corners) > 1 and np.allclose(corners[0], corners[-1]):
        corners = corners[:-1]
    step = np.hypot(*(np.roll(corners, -1, axis=0) - corners).T)
    corners = corners[step > 1e-9] if len(corners) > 1 else corners
    if len(corners) < 3:
        raise SnapwrightError(f"a polygon needs at least 3 distinct corners, got {len(corners)}", name)
    x, y = corners[:, 0], corners[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    if area <= 1e-9 * max(1.0, float(np.ptp(corners, axis=0).max()) ** 2):
        raise SnapwrightError("the sketch encloses no area (all corners on one line)", name)
    return corners


def snap_sketch(sketch: np.ndarray, segments: np.ndarray | PreparedSegments,
                image_size: tuple[int, int] | None = None, *, angle_tolerance: float = 10.0,
                distance_tolerance: float | None = None, min_overlap: float = 0.4,
                collinear_tolerance: float = 1.5, min_corner_angle: float = 15.0,
                image: np.ndarray | None = None) -> SketchSnap:
    """Snap the edges of ``sketch`` (K, 2) pixels to ``segments`` ((N, 4) x1 y1 x2 y2 or
    :func:`prepare_segments`).

    An edge matches a segment that is within ``angle_tolerance`` degrees of parallel and whose part
    beside the edge lies within ``distance_tolerance`` pixels of the edge's line (default
    1.5% of the diagonal of ``image_size`` = (width, height)). Segments on one line (within
    ``collinear_tolerance`` pixels and 2 degrees) pool their overlap with the edge; the line with the
    most overlap, discounted by its distance, wins when that overlap is at least ``min_overlap`` of
    the edge's length; a short edge accepts lines as far off its direction as its distance band
    allows (see the module docstring). With a distance band wider than NESTED_REACH pixels, an
    edge takes the outermost of the nested outlines that pass the NESTED_* tests instead (see the
    module docstring).
    Consecutive lines closer than ``min_corner_angle`` degrees to parallel do not intersect
    reliably: their corner is the sketched corner moved onto them instead.
    ``image`` (grey or BGR, in the segments' pixels): the photo the lines then move onto (see the
    module docstring); an edge placed on it without a segment has ``segment`` -1.
    """
    corners = check_sketch(sketch)
    prepared = prepare_segments(segments)
    if distance_tolerance is None:
        if image_size is None:
            raise SnapwrightError("give the image size (width, height) or a distance tolerance in pixels",
                                  "image_size")
        width, height = (float(v) for v in image_size)
        if not (width > 0 and height > 0):
            raise SnapwrightError(f"must be positive, got {image_size}", "image_size")
        distance_tolerance = DISTANCE_FRACTION * float(np.hypot(width, height))
    if not distance_tolerance > 0:
        raise SnapwrightError(f"must be positive, got {distance_tolerance}", "distance_tolerance")
    if not 0 < angle_tolerance < 90:
        raise SnapwrightError(f"must lie between 0 and 90 degrees, got {angle_tolerance}", "angle_tolerance")
    count = len(corners)
    x, y = corners[:, 0], corners[:, 1]
    # +1 when the left normal of each edge points out of the sketch (a negative shoelace area)
    outward = -1.0 if np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) > 0 else 1.0
    # how far outside the best line a nested outline may lie (none for a short-range snap)
    nest = NESTED_DEPTH * float(np.ptp(corners, axis=0).min()) if distance_tolerance > NESTED_REACH else 0.0

    # every segment that could be near any edge: boxes overlapping the sketch's box, grown
    # (and, to test where a line ends, the stretches past the edges' ends)
    reach = (NESTED_GAP + NESTED_EXT) * float(np.ptp(corners, axis=0).max()) if nest else 0.0
    grow = distance_tolerance + reach
    low = corners.min(axis=0) - grow
    high = corners.max(axis=0) + grow
    box = prepared.box
    near = np.flatnonzero((box[:, 0] <= high[0]) & (box[:, 2] >= low[0]) &
                          (box[:, 1] <= high[1]) & (box[:, 3] >= low[1]))
    start, end = prepared.start[near], prepared.end[near]
    direction, length = prepared.direction[near], prepared.length[near]

    sin_tolerance = np.sin(np.radians(angle_tolerance))
    sin_collinear, sin_short = np.sin(np.radians(2.0)), np.sin(np.radians(SHORT_TURN))
    lines = np.zeros((count, 4))
    snapped = np.zeros(count, dtype=bool)
    matched = np.full(count, -1, dtype=np.int64)
    support = np.zeros(count)
    for i in range(count):
        a, b = corners[i], corners[(i + 1) % count]
        edge_length = float(np.hypot(*(b - a)))
        d = (b - a) / edge_length
        normal = np.array([-d[1], d[0]])
        lines[i] = (a[0], a[1], d[0], d[1])
        if len(near) == 0:
            continue
        sin_edge = max(sin_tolerance, np.sin(np.arctan(2 * distance_tolerance / edge_length)))
        parallel = np.abs(direction @ normal) <= sin_edge                # |sin| of the angle
        s1, s2 = (start - a) @ d, (end - a) @ d                          # along the edge
        e1, e2 = (start - a) @ normal, (end - a) @ normal                # across it
        lo = np.maximum(np.minimum(s1, s2), 0.0)
        hi = np.minimum(np.maximum(s1, s2), edge_length)
        overlap = hi - lo
        ok = parallel & (overlap > 0)
        if not ok.any():
            continue
        rows = np.flatnonzero(ok)
        s1, s2, e1, e2, lo, hi = s1[rows], s2[rows], e1[rows], e2[rows], lo[rows], hi[rows]
        span = np.where(np.abs(s2 - s1) > 1e-12, s2 - s1, 1.0)
        e_lo = e1 + (e2 - e1) * (lo - s1) / span                         # across, at the clipped ends
        e_hi = e1 + (e2 - e1) * (hi - s1) / span
        distance = np.maximum(np.abs(e_lo), np.abs(e_hi))
        close = distance <= distance_tolerance
        if not close.any():
            continue
        rows, overlap_c, distance = rows[close], (hi - lo)[close], distance[close]
        p, q, u = start[rows], end[rows], direction[rows]
        middle = 0.5 * (p + q)
        # pooled support of collinear pieces: j counts for i when its middle is on i's line and it
        # turns by at most 2 degrees, or when both its ends are (a short piece, whose direction is
        # uncertain) and it turns by at most SHORT_TURN
        side = np.column_stack([-u[:, 1], u[:, 0]])
        turn = np.abs(u[:, None, 0] * u[None, :, 1] - u[:, None, 1] * u[None, :, 0])
        ends_off = np.maximum(_off_lines(p, middle, side), _off_lines(q, middle, side))
        together = ((_off_lines(middle, middle, side) <= collinear_tolerance) & (turn <= sin_collinear)) | \
            ((ends_off <= collinear_tolerance) & (turn <= sin_short))
        pooled = np.minimum(together @ overlap_c, edge_length)
        score = pooled * (1.0 - 0.5 * distance / distance_tolerance)

        def continues(k: int) -> float:
            return _continuation(middle[k], u[k], start, end, a, d, edge_length, NESTED_GAP * edge_length,
                                 max(NESTED_EXT * edge_length, 4.0), collinear_tolerance, sin_short,
                                 NESTED_PIECE * edge_length)

        best = _choose(score, pooled, together, overlap_c, middle, a, normal * outward, edge_length, min_overlap,
                       nest, continues)
        if best is None:
            continue
        members = np.flatnonzero(together[best])
        lines[i] = _fit_line(p[members], q[members], length[rows[members]], u[best])
        snapped[i] = True
        matched[i] = int(near[rows[best]])
        support[i] = pooled[best] / edge_length

    if image is not None:
        dropped = _refine_on_image(image, corners, lines, snapped, support, outward, distance_tolerance, nest,
                                   np.sin(np.radians(min_corner_angle)), sin_tolerance)
        matched[dropped] = -1           # a segment on a wall's line no longer counts

    result = corners.copy()
    sin_corner = np.sin(np.radians(min_corner_angle))
    for k in range(count):
        before, after = (k - 1) % count, k
        if not (snapped[before] or snapped[after]):
            continue
        point = _intersect(lines[before], lines[after], sin_corner)
        if point is None or np.hypot(*(point - corners[k])) > 4 * distance_tolerance:
            moved = [_foot(lines[j], corners[k]) for j in (before, after) if snapped[j]]
            point = np.mean(moved, axis=0)
        result[k] = point
    return SketchSnap(result, corners, snapped, matched, support, lines)


def _refine_on_image(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, snapped: np.ndarray,
                     support: np.ndarray, outward: float, tolerance: float, nest: float, sin_corner: float,
                     sin_tolerance: float) -> np.ndarray:
    """The edges' lines, in place, moved onto the image's intensity steps in the module
    docstring's three passes; the edges whose segments' line lay on the wall (bool per edge)."""
    count = len(corners)
    across = max(FINEST_ACROSS, tolerance / ACROSS_SAMPLES)
    outwards = [outward * _left_normal(corners[i], corners[(i + 1) % count]) for i in range(count)]
    matched = snapped.copy()
    wall = wall_round(image, corners, outwards, tolerance, 2 * tolerance)
    _outermost_steps(image, corners, lines, snapped, matched, outwards, tolerance, nest, sin_corner, across, wall)
    dropped = matched & ~snapped
    support[dropped] = 0.0
    if nest > 0:        # a short-range snap (a suggestion's finish) keeps its edges near where they are
        before = lines.copy()
        _lines_from_neighbour_ends(image, corners, lines, snapped, outwards, tolerance, sin_tolerance, across)
        # an edge placed where its neighbours' steps end (which can be the frame's corners) moves
        # out over the nested steps beyond it as well
        moved = np.any(lines != before, axis=1)
        _outermost_steps(image, corners, lines, snapped, moved, outwards, tolerance, nest, sin_corner, across, wall)
    _search_unmatched(image, corners, lines, snapped, support, outwards, tolerance, sin_corner, across, wall,
                      nest > 0)
    return dropped


def _outermost_steps(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, snapped: np.ndarray,
                     which: np.ndarray, outwards: list[np.ndarray], tolerance: float, nest: float, sin_corner: float,
                     across: float, wall: Wall) -> None:
    """Pass (1): the line of each edge ``which`` picks onto the outermost nested step beyond it, in
    place; an edge whose line stays on a wall's line is no longer ``snapped``. A line without the
    wall outside it then moves out to one with (not in a short-range snap, ``nest`` 0), and on over
    the nested steps beyond that (a reveal's faint outer edge)."""
    for i in np.flatnonzero(which):
        if _onto_outermost_step(image, corners, lines, snapped, i, outwards[i], tolerance, nest, sin_corner,
                                across) and nest > 0 and \
                _onto_wall_side(image, corners, lines, i, outwards[i], wall, tolerance, sin_corner, across):
            _onto_outermost_step(image, corners, lines, snapped, i, outwards[i], tolerance, nest, sin_corner, across)


def _onto_outermost_step(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, snapped: np.ndarray, i: int,
                         outward: np.ndarray, tolerance: float, nest: float, sin_corner: float, across: float) -> bool:
    """Edge ``i``'s line, in place, onto the outermost nested step beyond it; False when the step is
    a wall's line, the edge then no longer ``snapped``."""
    ends = _crossed_ends(corners, lines, i, lines[i], tolerance, sin_corner)
    outer = min(nest, tolerance) if nest > 0 else tolerance
    band = edge_band(image, ends[0], ends[1], outward, outer + STRIPE_WIDTH * tolerance, trim=REFINE_TRIM,
                     beyond=(END_GAP + END_STRETCH) * tolerance, across=across)
    if band is None:
        return True
    found = outermost_step(band, min(REFINE_INNER, outer), outer, REFINE_SHARE, STEP_SIGNIFICANCE, NESTED_STEP,
                           WALL_SHARE, END_GAP * tolerance, END_CONTINUATION, STRIPE_WIDTH * tolerance,
                           STRIPE_SHARE)
    if found is None:
        return True
    lines[i] = _along(refit(image, band, found, REFINE_TRIM).line, lines[i][2:])
    # a step still on the wall (the eaves beyond the nested steps' reach, taken by the segments)
    # is no outline: the edge is left to the passes for edges without a line
    if wall_step(band, found, END_GAP * tolerance, END_CONTINUATION):
        edge = corners[(i + 1) % len(corners)] - corners[i]
        lines[i] = np.r_[corners[i], edge / np.hypot(*edge)]
        snapped[i] = False
        return False
    return True


def _onto_wall_side(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, i: int, outward: np.ndarray,
                    wall: Wall, tolerance: float, sin_corner: float, across: float) -> bool:
    """Edge ``i``'s line, in place, onto the nearest step within WALL_REACH tolerances outside it
    that has the ``wall`` outside it, when the line itself has not (a transom, a mullion, a pane inside a wide
    frame): the test on a narrow band first, as most lines pass it. Whether the line moved."""
    ends = _crossed_ends(corners, lines, i, lines[i], tolerance, sin_corner)
    sides = _sides_unlike_the_wall(image, ends, outward, wall, across)
    if sides is None or sides[1] <= WALL_OUTSIDE_SHARE * sides[0] or sides[0] <= WALL_UNLIKE * wall.spread:
        return False
    # a band from the line to WALL_REACH tolerances outside it, centred between
    half = 0.5 * WALL_REACH * tolerance
    normal = _left_normal(ends[0], ends[1])
    normal = normal if normal @ outward >= 0 else -normal
    band = edge_band(image, ends[0] + half * normal, ends[1] + half * normal, outward,
                     half + strip_width(across) + across, trim=REFINE_TRIM, across=across, unlike=wall.colour)
    found = wall_outside(band, -half + across, half, WALL_OUTSIDE_SHARE, SEARCH_SIGNIFICANCE)
    if found is None:
        return False
    lines[i] = _along(refit(image, band, found, REFINE_TRIM, unlike=wall.colour).line, lines[i][2:])
    return True


def _sides_unlike_the_wall(image: np.ndarray, ends: list[np.ndarray], outward: np.ndarray, wall: Wall,
                           across: float) -> tuple[float, float] | None:
    """How unlike the ``wall`` the photo is in the strips inside and outside the line through
    ``ends`` (see :func:`snapwright.photo.refine.strip_unlikeness`); None for too short a line."""
    narrow = edge_band(image, ends[0], ends[1], outward, strip_width(across) + across, trim=REFINE_TRIM,
                       across=across, unlike=wall.colour)
    if narrow is None:
        return None
    inside, outside = strip_unlikeness(narrow, np.zeros(1))
    return float(inside[0]), float(outside[0])


def _wall_inside(image: np.ndarray, ends: list[np.ndarray], outward: np.ndarray, wall: Wall,
                 across: float) -> bool:
    """Whether the line through ``ends`` has the wall inside it and something else outside (the
    roof above the eaves, a neighbouring surface): the boundary of something outside the sketch,
    not its outline."""
    sides = _sides_unlike_the_wall(image, ends, outward, wall, across)
    return sides is not None and sides[0] <= WALL_UNLIKE * wall.spread and \
        sides[0] <= WALL_OUTSIDE_SHARE * sides[1]


def _crossed_ends(corners: np.ndarray, lines: np.ndarray, i: int, line: np.ndarray, tolerance: float,
                  sin_corner: float) -> list[np.ndarray]:
    """The ends of edge ``i`` on ``line``: where its neighbours' lines cross it (the sketched corners
    are 10 px off), or the sketched corners' feet where they do not cross it within 2 tolerances."""
    count = len(corners)
    ends = []
    for j, corner in (((i - 1) % count, corners[i]), ((i + 1) % count, corners[(i + 1) % count])):
        crossing = _intersect(line, lines[j], sin_corner)
        ends.append(crossing if crossing is not None and np.hypot(*(crossing - corner)) <= 2 * tolerance
                    else _foot(line, corner))
    return ends


def _lines_from_neighbour_ends(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, snapped: np.ndarray,
                               outwards: list[np.ndarray], tolerance: float, sin_tolerance: float,
                               across: float) -> None:
    """Pass (2): an edge with no line, or with one well inside where its neighbours' steps end,
    onto those ends, in place."""
    count = len(corners)
    extent = float(np.ptp(corners, axis=0).min())
    for i in range(count):
        before, after = (i - 1) % count, (i + 1) % count
        if not (snapped[before] and snapped[after]):
            continue
        ends = [step_end(image, lines[j], _foot(lines[j], 0.5 * (corners[j] + corners[(j + 1) % count])), corner,
                         tolerance, outwards[j], END_RUN * tolerance, across)
                for j, corner in ((before, corners[i]), (after, corners[after]))]
        if snapped[i]:
            # the line a nested outline's inner edge gave lies well inside both ends (one may be
            # missing or early: a side's step can stop at the frame's corner): parallel to it
            # through the outer end, or through both where they agree
            side = np.array([-lines[i][3], lines[i][2]])
            side = side if side @ outwards[i] >= 0 else -side
            outside = [-np.inf if e is None else float((e - lines[i][:2]) @ side) for e in ends]
            outer = int(np.argmax(outside))
            if outside[outer] <= END_OVERRIDE * extent:
                continue
            if abs(outside[1] - outside[0]) > END_PARALLEL * tolerance:
                lines[i] = np.r_[ends[outer], lines[i][2:]]
                continue
        elif ends[0] is None or ends[1] is None:
            continue
        if np.hypot(*(ends[1] - ends[0])) < 1.0:
            continue
        direction = (ends[1] - ends[0]) / np.hypot(*(ends[1] - ends[0]))
        anchor = ends[0]
        # the opposite edge's line in a quadrilateral: the sketched edge's own direction can be
        # off by as much as the ends' disagreement
        opposite = (i + 2) % count
        reference = lines[opposite][2:] if count == 4 and snapped[opposite] else None
        if not snapped[i]:
            across_of = corners[after] - corners[i] if reference is None else reference
            anchor, direction = _pivoted(image, ends, across_of, outwards[i], direction, tolerance, across)
        # one neighbour's step running on past the corner tilts the line: it must stay near the
        # sketched edge's direction, or near the opposite edge's (opposite edges of a window seen
        # from below converge by up to 16 degrees on the synthetic networks)
        edge = corners[after] - corners[i]
        if abs(direction[0] * edge[1] - direction[1] * edge[0]) / np.hypot(*edge) > \
                max(sin_tolerance, np.sin(np.arctan(2 * tolerance / np.hypot(*edge)))) and \
                (reference is None or abs(direction[0] * reference[1] - direction[1] * reference[0]) >
                 np.sin(np.radians(OPPOSITE_TURN))):
            continue
        lines[i] = np.r_[anchor, direction]
        snapped[i] = True


def _pivoted(image: np.ndarray, ends: list[np.ndarray], reference: np.ndarray, outward: np.ndarray,
             direction: np.ndarray, tolerance: float, across: float) -> tuple[np.ndarray, np.ndarray]:
    """A point and the direction of an unmatched edge's line through its neighbours' step ends
    ``ends``: where they lie more than END_PARALLEL (tol) apart across the ``reference`` direction,
    the strongest step through the outer end (a side's step can stop at a bar across the window
    before its corner), else (or without a significant step there) the first end and
    ``direction``."""
    side = np.array([-reference[1], reference[0]]) / np.hypot(*reference)
    side = side if side @ outward >= 0 else -side
    outside = [float(e @ side) for e in ends]
    if abs(outside[1] - outside[0]) <= END_PARALLEL * tolerance:
        return ends[0], direction
    outer = int(np.argmax(outside))
    # the far corner lies outside the inner end (its step stopped early), about as far as that
    # is inside the outer one
    reach = abs(outside[1] - outside[0]) + END_PARALLEL * tolerance
    found = _grey_then_chroma(
        image, lambda chroma: edge_band(image, ends[outer], ends[1 - outer], outward, reach, trim=SEARCH_TRIM,
                                        across=across, chroma=chroma),
        lambda band: pivoted_line(band, -1.0, reach, SEARCH_SIGNIFICANCE))
    if found is None:
        return ends[0], direction
    turned = found.line[2:]
    return ends[outer], (turned if turned @ direction >= 0 else -turned)


def _search_unmatched(image: np.ndarray, corners: np.ndarray, lines: np.ndarray, snapped: np.ndarray,
                      support: np.ndarray, outwards: list[np.ndarray], tolerance: float, sin_corner: float,
                      across: float, wall: Wall, move_out: bool) -> None:
    """Pass (3): an edge still without a line onto the strongest significant straight step of its
    distance band, in place; over a flat wall it stays as sketched. With ``move_out``, a line
    without the wall outside it then moves out to one with."""
    count = len(corners)
    colour = image.ndim == 3 and image.shape[2] >= 3
    for i in np.flatnonzero(~snapped):
        a, b = corners[i], corners[(i + 1) % count]
        between = bool(snapped[(i - 1) % count] and snapped[(i + 1) % count])
        # the colour without its grey only between two snapped neighbours, the unlikeness to the
        # wall only beside one (an outline's edge, not a sketch over a wall, whose three or four
        # unmatched edges would each cost further searches)
        beside = bool(snapped[(i - 1) % count] or snapped[(i + 1) % count])
        kinds = ("grey", "chroma", "unlike") if colour and between else ("grey", "unlike") if beside else ("grey",)
        for kind in kinds:
            band = edge_band(image, a, b, outwards[i], tolerance, trim=SEARCH_TRIM, across=across,
                             chroma=kind == "chroma", unlike=wall.colour if kind == "unlike" else None)
            found = None if band is None else strongest_line(band, tolerance, SEARCH_SIGNIFICANCE, SEARCH_CONTRAST,
                                                             polarity=-1.0 if kind == "unlike" else 0.0)
            if found is None:
                continue
            ends = _crossed_ends(corners, lines, i, _along(found.line, b - a), tolerance, sin_corner)
            # between two snapped neighbours, whose lines give its ends, a step that goes on past
            # them with the wall inside it there is a wall's line (the eaves above a window under
            # them): the edge stays as sketched rather than 15 px off; nor is a line with the wall
            # inside it and something else outside (the roof above the eaves) the outline
            if between and wall_line(image, *ends, outwards[i], END_GAP * tolerance, END_STRETCH * tolerance,
                                     END_CONTINUATION, REFINE_TRIM, across) or \
                    _wall_inside(image, ends, outwards[i], wall, across):
                continue
            lines[i] = _along(found.line, b - a)
            snapped[i] = True
            support[i] = 1.0 - 2 * SEARCH_TRIM
            if move_out:
                _onto_wall_side(image, corners, lines, i, outwards[i], wall, tolerance, sin_corner, across)
            break


def _grey_then_chroma(image: np.ndarray, band_of, find, colour: bool = True) -> Step | None:
    """The step ``find(band)`` finds on the band ``band_of(False)`` of the image's grey or, when
    none and the photo has ``colour`` (and it may be looked at), on ``band_of(True)``, that of its
    colour without the grey: an
    outline between two colours of about one grey (blue glass against red brick in shade) shows
    there only. Measured on the three synthetic networks of the module docstring: 692 -> 702 of
    730 sketches within 2 px (704 with the colour for any unmatched edge, but a sketch with three
    unmatched edges on Sceaux's 12 MP photo then took twice the time, 20 ms instead of 10; each of
    the three channels in the colour's place 705, slower again)."""
    band = band_of(False)
    found = None if band is None else find(band)
    if found is not None or not colour or image.ndim != 3 or image.shape[2] < 3:
        return found
    band = band_of(True)
    return None if band is None else find(band)


def _left_normal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The unit normal to the left of the edge a -> b."""
    d = (b - a) / np.hypot(*(b - a))
    return np.array([-d[1], d[0]])


def _along(line: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The line (x, y, dx, dy) with its direction turned to agree with ``direction``."""
    return line if line[2:] @ direction >= 0 else np.r_[line[:2], -line[2:]]


def _off_lines(points: np.ndarray, origins: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(N, M) distance of point j from line i through ``origins[i]`` with unit normal ``normals[i]``."""
    return np.abs(np.einsum("ijk,ik->ij", points[None, :, :] - origins[:, None, :], normals))


def _fit_line(p: np.ndarray, q: np.ndarray, weight: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Total-least-squares line (x, y, dx, dy) through segments (their endpoints, weighted by length)."""
    points = np.concatenate([p, q])
    w = np.concatenate([weight, weight])
    centre = (w[:, None] * points).sum(axis=0) / w.sum()
    local = points - centre
    scatter = (w[:, None, None] * local[:, :, None] * local[:, None, :]).sum(axis=0)
    _, vectors = np.linalg.eigh(scatter)
    direction = vectors[:, -1]
    if direction @ reference < 0:
        direction = -direction
    return np.array([centre[0], centre[1], direction[0], direction[1]])


def _intersect(first: np.ndarray, second: np.ndarray, sin_min: float) -> np.ndarray | None:
    """The crossing of two lines (x, y, dx, dy), or None when they are within asin(sin_min) of parallel."""
    d1, d2 = first[2:], second[2:]
    cross = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(cross) < sin_min:
        return None
    delta = second[:2] - first[:2]
    s = (delta[0] * d2[1] - delta[1] * d2[0]) / cross
    return first[:2] + s * d1


def _foot(line: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The closest point of a line (x, y, dx, dy) to ``point``."""
    origin, d = line[:2], line[2:]
    return origin + ((point - origin) @ d) * d


def _choose(score: np.ndarray, pooled: np.ndarray, together: np.ndarray, overlap: np.ndarray,
            middle: np.ndarray, origin: np.ndarray, outward: np.ndarray, edge_length: float, min_overlap: float,
            nest: float, continues) -> int | None:
    """The candidate (an index into ``score``) an edge snaps to, or None when the best-scored line
    covers less than ``min_overlap`` of the edge. That is the best-scored line, or with ``nest`` > 0
    pixels the outermost (along ``outward`` from ``origin``) of the distinct lines (each with its
    collinear pieces ``together``) that pass the NESTED_* tests and lie at most ``nest`` pixels
    outside the best-scored one, which may itself fail them (a brick course, a sill); the
    best-scored line when none passes. ``continues(j)``: line j's continuation past the edge's ends."""
    order = np.argsort(-score)
    best = int(order[0])
    if pooled[best] < min_overlap * edge_length:
        return None
    if nest <= 0:
        return best
    base = float((middle[best] - origin) @ outward)
    taken = np.zeros(len(score), dtype=bool)
    chosen, outermost = best, -np.inf
    for j in order:
        if taken[j]:
            continue
        taken |= together[j]
        out = float((middle[j] - origin) @ outward)
        if out <= outermost or out > base + nest:
            continue
        longest = float(np.max(np.where(together[j], overlap, 0.0)))
        if pooled[j] >= max(min_overlap * edge_length, NESTED_SUPPORT * pooled[best]) and \
                longest >= NESTED_PIECE * edge_length and continues(j) <= NESTED_OPEN:
            chosen, outermost = int(j), out
    return chosen


def _continuation(point: np.ndarray, direction: np.ndarray, start: np.ndarray, end: np.ndarray,
                  origin: np.ndarray, along: np.ndarray, edge_length: float, gap: float, reach: float,
                  tolerance: float, sin_turn: float, min_piece: float) -> float:
    """The share of the two stretches of the line (``point``, ``direction``) beyond the edge
    (``origin``, ``along``, ``edge_length``), ``gap`` to ``gap + reach`` pixels past either end,
    that segments (``start``, ``end``) of at least ``min_piece`` pixels lying on the line (both ends
    within ``tolerance`` pixels, turned by at most asin(``sin_turn``)) cover."""
    side = np.array([-direction[1], direction[0]])
    u = end - start
    u = u / np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-12)[:, None]
    on = (np.abs((start - point) @ side) <= tolerance) & (np.abs((end - point) @ side) <= tolerance) & \
        (np.abs(u @ side) <= sin_turn) & (np.hypot(*(end - start).T) >= min_piece)
    if not on.any():
        return 0.0
    s1, s2 = (start[on] - origin) @ along, (end[on] - origin) @ along
    lo, hi = np.minimum(s1, s2), np.maximum(s1, s2)
    covered = 0.0
    for z0, z1 in ((-gap - reach, -gap), (edge_length + gap, edge_length + gap + reach)):
        covered += min(float(np.clip(np.minimum(hi, z1) - np.maximum(lo, z0), 0, None).sum()), reach)
    return covered / (2 * reach)

"""LSD segments and edge snapping of sketches (thesis 6.5.2) on synthetic photos of a wall."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from photo_scene import front_shot, perturbed, pinhole, render, window_corners
from snapwright.errors import SnapwrightError
from snapwright.photo.lines import detect_line_segments, detect_segments, segment_angles, segment_lengths
from snapwright.photo.refine import wall_line
from snapwright.photo.sketch import prepare_segments, snap_sketch


@pytest.fixture(scope="module")
def photo():
    shot = front_shot()
    image = render(shot)
    return shot, image, detect_segments(image)


def _square_image() -> np.ndarray:
    image = np.full((300, 400), 200, np.uint8)
    image[100:200, 150:300] = 40                     # pixels 100..199: edges at 100 and 200 (network convention)
    return image


def test_segments_lie_on_the_edges_in_network_pixels():
    lines = detect_segments(_square_image())
    assert lines.shape[1] == 4 and len(lines) >= 4
    # every long segment is one of the four edges x = 150, 300 or y = 100, 200 (top-left centre at 0.5)
    long = lines[segment_lengths(lines) > 50]
    horizontal = np.abs(np.sin(segment_angles(long))) < 0.02
    ys = long[horizontal][:, [1, 3]].mean(axis=1)
    xs = long[~horizontal][:, [0, 2]].mean(axis=1)
    assert np.all(np.min(np.abs(ys[:, None] - [100.0, 200.0]), axis=1) < 0.75)
    assert np.all(np.min(np.abs(xs[:, None] - [150.0, 300.0]), axis=1) < 0.75)


def test_downscaled_detection_returns_full_resolution_pixels():
    full = detect_segments(_square_image())
    half = detect_line_segments(cv2.cvtColor(_square_image(), cv2.COLOR_GRAY2BGR), 0.5)
    assert len(half.lines) >= 4 and half.widths.shape == (len(half.lines),)
    for line in half.lines[half.lengths > 50]:
        # each segment found on the half-size copy lies on a full-size one within a pixel
        middle = 0.5 * (line[:2] + line[2:])
        d = full[:, 2:] - full[:, :2]
        n = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
        assert np.min(np.abs(np.einsum("ij,ij->i", middle - full[:, :2], n))) < 1.0


def test_detection_rejects_bad_images():
    with pytest.raises(SnapwrightError, match="image"):
        detect_segments(np.zeros((0, 0), np.uint8))
    with pytest.raises(SnapwrightError, match="channels"):
        detect_segments(np.zeros((20, 20, 5), np.uint8))
    with pytest.raises(SnapwrightError, match="scale"):
        detect_segments(_square_image(), scale=2.0)
    assert detect_segments(np.full((50, 50), 128, np.uint8)).shape == (0, 4)


def test_sketch_off_by_ten_pixels_snaps_within_two(photo):
    shot, image, segments = photo
    truth, _ = shot.project(window_corners(0))
    prepared = prepare_segments(segments)
    worst = 0.0
    for seed in range(25):
        sketch = perturbed(truth, 10.0, seed)
        result = snap_sketch(sketch, prepared, image.shape[::-1])
        assert result.snapped.all()
        worst = max(worst, float(np.hypot(*(result.corners - truth).T).max()))
    assert worst < 2.0, worst
    # the sketch's start was really off: the worst corner of the last one by several pixels
    assert np.hypot(*(sketch - truth).T).max() > 5.0


def test_unmatched_edge_keeps_its_line_and_corners_slide_along_it(photo):
    shot, image, segments = photo
    truth, _ = shot.project(window_corners(0))
    sketch = truth.copy()
    sketch[2:4, 1] -= 60.0                      # the top edge drawn 60 px above the window: no edge there
    result = snap_sketch(sketch, segments, image.shape[::-1])
    assert result.snapped.tolist() == [True, True, False, True]
    assert result.segment[2] == -1 and result.segment[0] >= 0
    top = result.lines[2]
    assert np.allclose(top[:2], sketch[2]) and np.isclose(abs(top[2]), 1.0, atol=1e-9)   # the sketched line
    # the top corners sit on the sketched top line and on the snapped side edges
    assert np.allclose(result.corners[2:4, 1], sketch[2:4, 1], atol=1e-6)
    assert np.abs(result.corners[2, 0] - truth[2, 0]) < 3.0 and np.abs(result.corners[3, 0] - truth[3, 0]) < 3.0
    assert np.hypot(*(result.corners[:2] - truth[:2]).T).max() < 2.0


def test_tolerances_decide_what_snaps(photo):
    shot, image, segments = photo
    truth, _ = shot.project(window_corners(0))
    sketch = truth + [0.0, 12.0]                # every edge 12 px low
    assert not snap_sketch(sketch, segments, distance_tolerance=5.0).snapped[[0, 2]].any()
    assert snap_sketch(sketch, segments, distance_tolerance=20.0).snapped[[0, 2]].all()
    centre = truth.mean(axis=0)
    turned = centre + (truth - centre) @ np.array([[np.cos(0.35), -np.sin(0.35)], [np.sin(0.35), np.cos(0.35)]])
    assert not snap_sketch(turned, segments, image.shape[::-1], angle_tolerance=10.0).snapped.any()   # 20 degrees off
    # nothing to snap to: the sketch comes back unchanged
    empty = snap_sketch(truth + 3.0, np.zeros((0, 4)), image.shape[::-1])
    assert not empty.snapped.any() and np.allclose(empty.corners, truth + 3.0)


def test_bad_sketches_are_refused(photo):
    _, image, segments = photo
    size = image.shape[::-1]
    with pytest.raises(SnapwrightError, match="empty"):
        snap_sketch(np.zeros((0, 2)), segments, size)
    with pytest.raises(SnapwrightError, match="at least 3"):
        snap_sketch([[10, 10], [50, 50]], segments, size)
    with pytest.raises(SnapwrightError, match="no area"):
        snap_sketch([[10, 10], [20, 20], [30, 30]], segments, size)
    with pytest.raises(SnapwrightError, match="NaN"):
        snap_sketch([[10, 10], [20, np.nan], [30, 10]], segments, size)
    with pytest.raises(SnapwrightError, match="image size"):
        snap_sketch([[10, 10], [60, 10], [30, 40]], segments)
    with pytest.raises(SnapwrightError, match="segments"):
        snap_sketch([[10, 10], [60, 10], [30, 40]], np.zeros((5, 3)), size)


def test_closing_corner_and_extra_columns_are_accepted(photo):
    shot, image, segments = photo
    truth, _ = shot.project(window_corners(0))
    sketch = np.vstack([perturbed(truth, 6.0, 3), perturbed(truth, 6.0, 3)[:1]])
    with_width = np.column_stack([segments, np.ones(len(segments))])          # the store's (L, 5) rows
    result = snap_sketch(sketch, with_width, (pinhole().width, pinhole().height))
    assert len(result.corners) == 4 and np.hypot(*(result.corners - truth).T).max() < 2.0


def _rectangle_lines(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=np.float64)


def test_nested_outlines_snap_to_the_outermost_that_ends_with_the_edge():
    """A window's opening (200..300 x 150..230 px) round its frame's edge (4 px inside) and the
    glass's (9 px inside), all full length: a sketch 8 px off snaps to the opening. Not to a stone
    surround 30 px out (beyond a fifth of the window's size), a sill line 4 px below that runs on
    past the corners, or a brick course 3 px above the top made of short pieces; a short-range snap
    (a suggestion's finishing snap) keeps the best-supported line near it, the frame's."""
    opening = np.array([[200.0, 150.0], [300.0, 150.0], [300.0, 230.0], [200.0, 230.0]])
    segments = np.concatenate([
        _rectangle_lines(200, 150, 300, 230), _rectangle_lines(204, 154, 296, 226),
        _rectangle_lines(209, 159, 291, 221),
        _rectangle_lines(170, 120, 330, 260),                                     # the surround
        [[120.0, 234.0, 380.0, 234.0]],                                           # the sill, 4 px below
        [[x, 147.0, x + 10.0, 147.0] for x in np.arange(196.0, 300.0, 12.0)],     # mortar pieces above
    ])
    rng = np.random.default_rng(4)
    for _ in range(10):
        sketch = opening + rng.uniform(-8, 8, opening.shape)
        result = snap_sketch(sketch, segments, distance_tolerance=12.0)
        assert result.snapped.all()
        assert np.hypot(*(result.corners - opening).T).max() < 1e-6, (sketch, result.corners)
    frame = np.array([[204.0, 154.0], [296.0, 154.0], [296.0, 226.0], [204.0, 226.0]])
    finished = snap_sketch(frame + 0.5, segments, distance_tolerance=2.0)
    assert np.hypot(*(finished.corners - frame).T).max() < 1e-6


def _window_photo(top_reveal: int = 125) -> np.ndarray:
    """A wall (110, noise 2) with an opening at x 200..300, y 150..230 (network pixels): a reveal
    3 px wide a little lighter than the wall (125; its top part ``top_reveal``) round dark glass (40),
    and a light stripe on the wall 2 px high, 3 px above the opening (a lintel's edge)."""
    rng = np.random.default_rng(5)
    image = 110 + rng.normal(0, 2, (300, 400))
    image[150:230, 200:300] = 125
    image[150:153, 203:297] = top_reveal            # the side reveals run up to the corners
    image[153:227, 203:297] = 40
    image[145:147, 190:310] = 140
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


OPENING = np.array([[200.0, 150.0], [300.0, 150.0], [300.0, 230.0], [200.0, 230.0]])


def test_with_the_photo_edges_move_from_the_glass_to_the_weak_outline_round_it():
    """LSD gives the glass's strong edges only (3 px inside); on the photo each edge moves out to
    the reveal's faint outer step, not on to the lintel's stripe above it."""
    photo = _window_photo()
    glass = _rectangle_lines(203, 153, 297, 227)
    rng = np.random.default_rng(6)
    for _ in range(10):
        sketch = OPENING + rng.uniform(-8, 8, OPENING.shape)
        plain = snap_sketch(sketch, glass, distance_tolerance=12.0)
        assert np.hypot(*(plain.corners - OPENING).T).min() > 4.0                 # on the glass
        refined = snap_sketch(sketch, glass, distance_tolerance=12.0, image=photo)
        assert refined.snapped.all()
        assert np.hypot(*(refined.corners - OPENING).T).max() < 0.5, refined.corners
    # a colour photo gives the same lines
    colour = snap_sketch(OPENING + 5.0, glass, distance_tolerance=12.0, image=cv2.cvtColor(photo, cv2.COLOR_GRAY2BGR))
    assert np.hypot(*(colour.corners - OPENING).T).max() < 0.5


def test_with_the_photo_an_invisible_edge_lies_where_its_neighbours_steps_end():
    """The top reveal as bright as the wall: no step and no segment at the top; the side steps end
    there, and the top edge goes through their ends."""
    photo = _window_photo(top_reveal=110)
    segments = _rectangle_lines(200, 150, 300, 230)[1:]                         # no top segment
    sketch = OPENING + [[-6.0, 7.0], [5.0, -8.0], [4.0, 3.0], [-5.0, -2.0]]
    plain = snap_sketch(sketch, segments, distance_tolerance=12.0)
    assert not plain.snapped[0] and np.abs(plain.corners[:2, 1] - 150.0).max() > 5.0
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all() and refined.segment[0] == -1
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners


def test_with_the_photo_an_edge_over_a_flat_wall_stays_unmatched(photo):
    shot, image, segments = photo
    truth, _ = shot.project(window_corners(0))
    sketch = truth.copy()
    sketch[2:4, 1] -= 60.0                      # the top edge drawn 60 px above the window: plain wall
    result = snap_sketch(sketch, segments, image.shape[::-1], image=image)
    assert result.snapped.tolist() == [True, True, False, True]
    assert np.allclose(result.corners[2:4, 1], sketch[2:4, 1], atol=1e-6)
    assert np.hypot(*(result.corners[:2] - truth[:2]).T).max() < 2.0


def test_a_bad_photo_is_refused(photo):
    _, image, segments = photo
    with pytest.raises(SnapwrightError, match="image"):
        snap_sketch(OPENING, segments, image.shape[::-1], image=np.zeros((4, 4, 2, 2)))


def test_with_the_photo_a_side_step_cut_by_a_bar_still_places_the_top_edge():
    """Dark glass (40) filling the opening in the wall (110), its top part lighter (95) and a bar
    of the wall's tone across it (y 158..163): the right side's step stops at the bar, 13 px below
    its corner, while the left side's (a light reveal, 3 px) runs up to the top. The top has no
    segment and the sketch's top edge is 15 degrees off: the top edge is the step through the
    left side's end, not the line through both ends (which cuts across the glass)."""
    rng = np.random.default_rng(7)
    image = 110 + rng.normal(0, 2, (300, 400))
    image[150:230, 200:300] = 40
    image[150:158, 200:300] = 95
    image[158:163, 200:300] = 110
    image[150:230, 200:203] = 125
    photo = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    segments = _rectangle_lines(200, 150, 300, 230)[1:]                         # no top segment
    sketch = OPENING + [[-4.0, -6.0], [5.0, 8.0], [4.0, 3.0], [-5.0, -2.0]]
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all() and refined.segment[0] == -1
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners


def test_with_the_photo_an_edge_placed_on_its_neighbours_ends_moves_out_to_a_faint_reveal():
    """The left reveal (x 200..203) in shade, 10 grey levels over the wall, the top and bottom ones
    bright: the top and bottom steps end at the glass's corner (x = 203), not the opening's. The
    left edge, without a segment, goes through those ends and on out to the faint reveal's step."""
    rng = np.random.default_rng(8)
    image = 110 + rng.normal(0, 2, (300, 400))
    image[150:230, 200:300] = 140
    image[150:230, 200:203] = 120
    image[153:227, 203:297] = 40
    photo = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    segments = _rectangle_lines(200, 150, 300, 230)[:3]                         # no left segment
    sketch = OPENING + [[-3.0, 4.0], [5.0, -6.0], [4.0, 3.0], [7.0, -2.0]]
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all() and refined.segment[3] == -1
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners


def _blue_glass_in_a_red_wall(seed: int) -> np.ndarray:
    """A colour photo of blue glass (OPENING's rectangle) in a red wall, both of grey 101.6 (BGR
    weights of ITU-R 601), with noise."""
    rng = np.random.default_rng(seed)
    image = np.empty((300, 400, 3))
    image[:] = [60.0, 80.0, 160.0]
    image[150:230, 200:300] = [160.0, 111.3, 60.0]
    return np.clip(np.rint(image + rng.normal(0, 2, image.shape)), 0, 255).astype(np.uint8)


def test_with_a_colour_photo_an_outline_of_one_grey_is_found_by_its_colour():
    """Blue glass in a red wall, both of one grey (BGR weights of ITU-R 601): no grey step at the
    top, which has no segment; the colour photo places it, its grey copy leaves it unmatched."""
    photo = _blue_glass_in_a_red_wall(9)
    segments = _rectangle_lines(200, 150, 300, 230)[1:]                         # no top segment
    sketch = OPENING + [[-4.0, -6.0], [5.0, 5.0], [4.0, 3.0], [-5.0, -2.0]]
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all() and refined.segment[0] == -1
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners
    grey = snap_sketch(sketch, segments, distance_tolerance=12.0, image=cv2.cvtColor(photo, cv2.COLOR_BGR2GRAY))
    assert not grey.snapped[0]


def _coursed_window_photo(line_row: int, line_level: float) -> np.ndarray:
    """The window of :func:`_window_photo` without its lintel, and a line across the whole wall
    (rows ``line_row`` .. + 2 at ``line_level``) above it: a mortar course, or the eaves' shadow."""
    rng = np.random.default_rng(10)
    image = 110 + rng.normal(0, 2, (300, 400))
    image[line_row:line_row + 2, :] = line_level
    image[150:230, 200:300] = 125
    image[153:227, 203:297] = 40
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def test_with_the_photo_a_line_across_the_wall_is_not_the_outline():
    """A mortar course 3 px above the opening, running on across the wall, is the top segment: its
    step goes on past the corners with the wall on its inside there as along the window, so the
    top edge takes the opening's step inside it instead (issue 10: a brick course over hip seed
    1's frame). A dark line 14 px above (the eaves' shadow, beyond the nested steps' reach) leaves
    the top edge without a line, and it goes through where the side reveals' steps end."""
    sides = _rectangle_lines(200, 150, 300, 230)[1:]
    for row, level, sketch_top, on_segment in ((145, 140.0, 143.0, True), (134, 50.0, 141.0, False)):
        photo = _coursed_window_photo(row, level)
        segments = np.concatenate([sides, [[100.0, row + 2.0, 400.0, row + 2.0]]])
        sketch = np.array([[195.0, sketch_top], [306.0, sketch_top + 2.0], [304.0, 233.0], [197.0, 226.0]])
        plain = snap_sketch(sketch, segments, distance_tolerance=12.0)
        assert plain.snapped.all() and np.abs(plain.corners[:2, 1] - (row + 2.0)).max() < 0.5
        refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
        assert refined.snapped.all() and (refined.segment[0] >= 0) == on_segment
        assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, (row, refined.corners)



def test_a_step_is_a_wall_line_when_it_goes_on_past_the_ends_with_the_wall_inside_it():
    """refine.wall_line on the opening's top edge (x 200..300, outward up): the mortar course 3 px
    above it and the eaves' shadow 14 px above are lines on the wall; the opening's own top step is
    not (its inside, the reveal, gives way to the wall past the corners), nor the edge of a light
    band along the top that goes on past the corners (a string course) where the glass reaches up
    to it (the glass inside it only along the window). The rule's weak side: with the reveal's
    plaster inside it (125 against the wall's 110) the same band would count as a wall line;
    Sceaux's sill (tests/test_photo_real.py) is told apart by its step fading past one end."""
    up = np.array([0.0, -1.0])

    def on_wall(photo: np.ndarray, y: float) -> bool:
        return wall_line(photo, np.array([200.0, y]), np.array([300.0, y]), up, 3.0, 6.0, 0.5, 0.1)

    assert on_wall(_coursed_window_photo(145, 140.0), 147.0)
    assert on_wall(_coursed_window_photo(134, 50.0), 136.0)
    assert not on_wall(_coursed_window_photo(134, 50.0), 150.0)
    sill = _coursed_window_photo(134, 110.0)
    sill[147:150, 150:350] = 170                    # a light band along the top, 50 px past either corner
    sill[150:153, 200:300] = 40                     # the glass up to the top
    assert not on_wall(sill, 150.0)


def _framed_window_photo(frame: int, transom: int | None) -> np.ndarray:
    """A colour photo: a red brick-toned wall (BGR 60, 80, 150, noise 6) with an opening at x
    200..300, y 150..230, a light frame (190, 195, 200) ``frame`` px wide round dark blue glass
    (90, 60, 40) and, from row ``transom``, a bar of the frame's colour 3 px high across it."""
    rng = np.random.default_rng(11)
    image = np.empty((300, 400, 3))
    image[:] = [60.0, 80.0, 150.0]
    image[150:230, 200:300] = [190.0, 195.0, 200.0]
    image[150 + frame:230 - frame, 200 + frame:300 - frame] = [90.0, 60.0, 40.0]
    if transom is not None:
        image[transom:transom + 3, 200:300] = [190.0, 195.0, 200.0]
    return np.clip(np.rint(image + rng.normal(0, 6, image.shape)), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("frame, transom, top", [(3, 161, 161.0), (8, None, 158.0)])
def test_with_the_photo_a_line_without_the_wall_outside_it_moves_out_to_the_outline(frame, transom, top):
    """The top segment is a transom's upper edge 11 px inside the opening (glass on both sides of
    the bar), or the glass's edge inside a frame 8 px wide (the frame outside it): both further
    inside than the nested steps reach (NESTED_STEP), and neither has the wall outside it. With the
    photo the top edge moves out to the nearest step that has: the opening's (issue 10: transoms,
    mullions and a wide frame on the synthetic networks)."""
    photo = _framed_window_photo(frame, transom)
    segments = np.concatenate([_rectangle_lines(200, 150, 300, 230)[1:], [[200.0, top, 300.0, top]]])
    sketch = OPENING + [[-4.0, 8.0], [5.0, 10.0], [4.0, 3.0], [-5.0, -2.0]]
    plain = snap_sketch(sketch, segments, distance_tolerance=12.0)
    assert plain.snapped.all() and np.abs(plain.corners[:2, 1] - top).max() < 0.5
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all()
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners


def test_with_a_colour_photo_two_unmatched_edges_of_one_grey_are_found_as_unlike_the_wall():
    """Blue glass in a red wall of one grey, segments on the left and bottom only: the top edge has
    an unmatched neighbour (the right), so neither its neighbours' step ends nor the colour
    without the grey (only between two snapped neighbours) place it; the step where the photo
    turns from unlike the wall to the wall's colour, outward, does, and then the right edge."""
    photo = _blue_glass_in_a_red_wall(12)
    segments = _rectangle_lines(200, 150, 300, 230)[2:]                         # bottom and left
    sketch = OPENING + [[-4.0, -6.0], [5.0, 5.0], [4.0, 3.0], [-5.0, -2.0]]
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all() and (refined.segment[:2] == -1).all()
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners


def test_with_the_photo_a_line_through_one_wrong_end_turns_onto_the_outline():
    """The top segment runs from the opening's top left corner to 8 px down its right side (over
    the frame and the glass): no line parallel to it has the wall outside it all along, and the
    top edge turns onto the outline (issue 10: a faint top put through one wrong step end)."""
    photo = _framed_window_photo(3, None)
    segments = np.concatenate([_rectangle_lines(200, 150, 300, 230)[1:], [[200.0, 150.5, 300.0, 158.0]]])
    sketch = OPENING + [[-4.0, 3.0], [5.0, 8.0], [4.0, 3.0], [-5.0, -2.0]]
    plain = snap_sketch(sketch, segments, distance_tolerance=12.0)
    assert np.abs(plain.corners[1] - [300.0, 158.0]).max() < 0.5
    refined = snap_sketch(sketch, segments, distance_tolerance=12.0, image=photo)
    assert refined.snapped.all()
    assert np.hypot(*(refined.corners - OPENING).T).max() < 1.0, refined.corners

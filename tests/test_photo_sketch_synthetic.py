"""Edge snapping of coarse window sketches on a synthetic photo network (issue 10, acceptance:
corners up to 10 px off snap to within 2 px of the true image corners).

The network is that of tests/test_photo_synthetic.py (the gable house, seed 1, 12 photos of
640 x 480, undistorted); the truth is each window's opening in its wall plane (the outer ring of
its reveals), projected, in every shot that sees it whole within 60 degrees of square on. That is
the outline a user sketches for a window in the facade and an edge the photo shows: on the side
whose reveal is hidden the wall's edge occludes the frame, on the other side the wall meets the
reveal (the recessed pane's own edge, 2-5 px inside, is the reveal's far edge). Each sketch moves
every corner by up to 10 px along each axis (10 seeds per sighting).

The truth is the same for every photo test that sketches a window in the facade: the outline a
user traces, the opening (tests/test_photo_synthetic.py measures its suggestions against it too).
The editor's tests (tests/test_photo_edit.py, tests/test_web_photo.py) sketch the recessed pane
instead and lift it onto the pane's own plane, so the pane is their truth, in 3D and in pixels.

Measured (python -m pytest tests/test_photo_sketch_synthetic.py -s, 2026-12-17), on the LSD
segments alone: 139 of 280 sketches (50 %) have all four corners within 2 px. Before: 17 (6 %).
Each of the two changes alone: the nested-outline rule of photo/sketch.py (the outermost of nested,
well-supported outlines that end with the edge) on the old textures 56 (20 %); the textures of
synth/textures.py (walls a mid-tone paint of the light plaster the reveals keep, so the light
frames and reveals stand out) with the old rule 42 (15 %). The same measurement on two other
networks (12 photos, 640 x 480): gable seed 2 35 -> 120 of 190 (18 % -> 63 %), hip seed 1 17 -> 163
of 260 (7 % -> 63 %). The cap of the segments alone: LSD finds a line within 1.5 px of all four
outline edges in only 17 of the 28 sightings (of 101 of the 112 edges); the misses are, mostly, a
top or bottom reveal (a soffit in shade, a sill in sun) about as bright as the mid-tone wall, so
that only its inner edge, 1.5-2.5 px inside the outline, shows, and steep views (windows 30-50 px
wide) whose short sides have broken pieces or none.

With the photo (snap_sketch(..., image=), as the editor snaps; photo/refine.py): 255 of 280
(91 %); gable seed 2 176 of 190 (93 %), hip seed 1 237 of 260 (91 %). Per pass: a snapped line
moving out over the nested steps beyond it 139 -> 227 (120 -> 149, 163 -> 207), then an edge
placed where its neighbours' steps end (a soffit as bright as the wall, a frame's top taken by LSD
9-12 px inside) -> 253 (176, 236), then the band search for edges still unmatched -> 255 (176,
237). Left: steep views
(windows 35-50 px wide seen from below) whose sides' steps stop at the frame's corners, not the
opening's, and a shaded reveal whose outer step is 0.14 of the frame's (gable seed 2, 8 of 10
sketches of one sighting).

Later the same day (issue 10, all sketches): with the photo 255 -> 264 of 280 (94 %); gable seed 2
176 -> 189 of 190 (99 %), hip seed 1 237 -> 249 of 260 (96 %); 668 -> 702 of 730 over the three.
Per change (photo/sketch.py, cumulative): the outermost step's share of the band's strongest 0.15
-> 0.1 (a shaded side reveal, gable seed 2) 676; the line through an edge's neighbour step ends
taken through the outer end along its strongest step where the ends disagree (a side's step cut
by a transom) 679; such a line allowed within 20 degrees of the opposite edge, as the sketched
edge can be 30 degrees off, 685 (686 with a guard in step_end's half-level interpolation); the
line then moved out over the nested steps (a side placed on the frame's corners) 692; the colour without its grey where the grey shows no step (blue glass
against red brick; between two snapped neighbours in the band search) 702. The other two networks
are measured by this module's loop on them, not run here (each takes about 40 s to render). What
is left (28 over the three networks, by class; crops looked at): a brick course just above the
frame's top taken for the outline (a mortar line 4 px out that runs on past the corners, hip
seed 1: 7); a transom or mullion bar 7-12 px inside taken for the outline, by the segments
(beyond the nested steps' reach, a fifth of the window) or as where both sides' steps end (9); the
eaves' line 15-17 px above a window close under them, nearer the sketched top edge than the
opening's own faint step (3); a faint top edge of a small window seen steeply from below left as
sketched, or put through one wrong step end (6); the glass's edge inside a frame wider than
NESTED_STEP (gable seed 2: 1); 2.0-2.3 px off (2). The true corners are visible in all of these:
none is occluded or outside the photo (the sightings exclude those), and the smallest window is
28 px wide; what fails is telling the outline from a parallel line nearby when the sketch is as
far off as their spacing.

Later still (issue 10, lines on the wall, photo/sketch.py pass (1)): 264 -> 265 of 280; gable seed
2 189 of 190; hip seed 1 249 -> 256 of 260; 702 -> 710 of 730 (this module's loop on all three
networks). A step that goes on past both corners with the wall inside it there as along the edge
is a wall's line, not the outline: the line starts from the nearest step inside it (the brick
course 4 px above hip seed 1's frame: all 7 sketches), or, with none within the nested depth, the
edge counts as unmatched (the eaves 15-17 px above a window: one of three put back within 2 px,
and the band search no longer takes the eaves either, so two more stay 8-10 px off, as sketched,
instead of 18-20 px). Left (20): transoms and mullions 7-12 px inside, faint tops of small steep
windows, 2.0-2.3 px off (2). Not kept: a bar test (an edge whose stripe has one colour on both
sides, a transom's glass, counts as unmatched) fixed 3 and lost 23 (690 of 730; 683 at a looser
share; 655 in grey): a frame's two sides are often of one colour too.

Later again (issue 10, the wall outside, photo/sketch.py): 265 -> 279 of 280; gable seed 2 189 ->
190 of 190; hip seed 1 256 -> 259 of 260; 710 -> 728 of 730 (this module's loop on all three
networks). An outline has the wall outside it: a line whose outside strip is about as unlike the
wall (the median colour of the ring round the sketch) as its inside, the inside itself unlike the
wall, moves out to the nearest step that has the wall outside it (the transoms and mullions 7-12
px inside, the glass's edge inside a wide frame), or turns onto one (a top put through one wrong
step end); an edge still unmatched is searched for a step where the photo turns to the wall's
colour outward (the faint tops of small steep windows: dark blue glass against dark red brick),
also where the grey's strongest step was the eaves', and a line with the wall inside it and the
roof outside is not taken. On other sketch seeds (the same loop) 10-19: 703 -> 726, 20-29: 696 ->
723, 30-39: 708 -> 726 of 730, and sketches 5 px off 709 -> 730; no sketch lost. Left (2, seeds
0-9): a top sketched 13 px off at one end (beyond the tolerance; the right side's step runs on into
the brick past the corner) on gable seed 1, and a top whose colour step stands 7.4 spreads out of
its band's lines, under SEARCH_CONTRAST, on hip seed 1.

Tried this session and not kept (rates with the nested rule, each on that experiment's textures):
ambient occlusion of reveals and panes by the recess's sky view (14 % on the old textures: it dims
the light frames and reveals to the wall's tone); mid-tone frames in plaster walls (51 %, but
tests/test_synth_photos.py needs the frame's edge against the glass to be the window's strongest
albedo step, and the sparse cloud lost the window points tests/test_photo_edit.py lifts onto);
LSD at its own scale 1.0 instead of OpenCV's 0.8 (+15 %, but the right edge of Sceaux's window
in tests/test_photo_real.py loses its segment).
"""

from __future__ import annotations

import numpy as np
import pytest

from photo_scene import perturbed
from test_photo_synthetic import HEIGHT, WIDTH, opening
from snapwright.geometry import newell_normal
from snapwright.photo.lines import detect_segments
from snapwright.photo.sketch import prepare_segments, snap_sketch
from snapwright.photo.undistort import undistort_image, undistort_shot
from snapwright.synth.photos import PhotoSettings, synthesize_network
from snapwright.synth.render import render


@pytest.fixture(scope="module")
def sightings():
    """(truth pixels (4, 2), prepared segments, undistorted photo) of every window opening seen
    whole and facing the shot within 60 degrees, nothing in front of its corners."""
    made = synthesize_network("gable", PhotoSettings(photos=12, width=WIDTH, height=HEIGHT, seed=1))
    found = []
    openings = [ring for w, group in enumerate(made.truth.groups) if group == "window"
                for ring in [opening(made.truth, w)] if ring is not None]
    for sid, shot in made.network.shots.items():
        photo = np.ascontiguousarray(render(made.scene, shot, made.lighting[sid]).image[:, :, ::-1])
        image, _ = undistort_image(shot, photo)
        pinhole = undistort_shot(shot)
        segments = None
        for ring in openings:
            pixels, depth = pinhole.project(ring)
            towards = shot.center - ring.mean(axis=0)
            if np.any(depth <= 0) or np.any(pixels < 5) or np.any(pixels > [WIDTH - 5, HEIGHT - 5]) or \
                    newell_normal(ring) @ towards < 0.5 * np.linalg.norm(towards):
                continue
            centre = ring.mean(axis=0)
            outside = ring + 0.03 * (ring - centre) / np.linalg.norm(ring - centre, axis=1, keepdims=True)
            if not made.scene.unoccluded(shot.center, outside).all():
                continue
            segments = segments if segments is not None else prepare_segments(detect_segments(image))
            found.append((pixels, segments, image))
    return found


def share_within_two_pixels(sightings, photo: bool) -> tuple[int, int]:
    """(sketches with every corner within 2 px of the truth, sketches), 10 seeds a sighting."""
    within, total = 0, 0
    for truth, segments, image in sightings:
        for seed in range(10):
            result = snap_sketch(perturbed(truth, 10.0, seed), segments, (WIDTH, HEIGHT),
                                 image=image if photo else None)
            within += bool(np.hypot(*(result.corners - truth).T).max() < 2.0)
            total += 1
    print(f"window sketches 10 px off, {'with' if photo else 'without'} the photo: {within} of {total} "
          f"({within / total:.0%}) snap within 2 px")
    return within, total


def test_ten_pixel_window_sketches_snap_within_two_pixels_on_segments(sightings):
    within, total = share_within_two_pixels(sightings, photo=False)
    assert total >= 200
    assert within >= 0.45 * total, (within, total)


def test_ten_pixel_window_sketches_snap_within_two_pixels_with_the_photo(sightings):
    within, total = share_within_two_pixels(sightings, photo=True)
    assert total >= 200
    assert within >= 0.98 * total, (within, total)

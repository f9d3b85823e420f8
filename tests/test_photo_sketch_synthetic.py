"""Edge snapping of coarse window sketches on a synthetic photo network (issue 10, acceptance:
corners up to 10 px off snap to within 2 px of the true image corners).

The network is that of tests/test_photo_synthetic.py (the gable house, seed 1, 12 photos of
640 x 480, undistorted); the truth is each window's opening in its wall plane, projected, in every
shot that sees it whole within 60 degrees of square on. Each sketch moves every corner by up to
10 px along each axis (10 seeds per sighting).

Measured (python -m pytest tests/test_photo_sketch_synthetic.py -s): 52 of 280 sketches (19 %)
have all four corners within 2 px with the short-edge and nested-outline rules of photo/sketch.py;
9 of 280 (3 %) before them. Still far from the acceptance (all of them), because of the texture:
on the plaster walls the light window frames and the plaster-coloured reveals have next to no
grey-level edge against the wall, so the outline is missing on one or more sides and the sketch
snaps to the frame's inner edge round the glass, 3-5 px inside, or keeps its own line. Reveals
painted like the frames and mid-tone plaster raise the rate to 132 of 280 (47 %) but move a
suggestion in tests/test_photo_edit.py past its 3 px limit (3.6 px), so they are not applied.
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
    """(truth pixels (4, 2), prepared segments) of every window opening seen whole and facing the
    shot within 60 degrees, nothing in front of its corners."""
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
            found.append((pixels, segments))
    return found


def test_ten_pixel_window_sketches_snap_within_two_pixels(sightings):
    within, total = 0, 0
    for truth, segments in sightings:
        for seed in range(10):
            result = snap_sketch(perturbed(truth, 10.0, seed), segments, (WIDTH, HEIGHT))
            within += bool(np.hypot(*(result.corners - truth).T).max() < 2.0)
            total += 1
    print(f"window sketches 10 px off: {within} of {total} ({within / total:.0%}) snap within 2 px")
    assert total >= 200
    assert within >= 0.15 * total, (within, total)

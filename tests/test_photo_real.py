"""Photo sketching on real networks nobody here made (issue 10, acceptance): LSD, edge snapping
and single-shot planes on crops of their photos, and a facade corner triangulated by DLT from
three sketched views of a Strecha set against the same corner from the ground-truth cameras.

The data lives in ../shared/data beside the checkout (see shared_data.py); these tests fail
when it is missing, they do not skip.

How the sketches were made: each rectangle below was drawn by eye around a window's outer frame on
a 3x or 4x enlarged crop of the photo, a few pixels off on purpose (integers, no sub-pixel care). For the
second and third views of a window, the rectangle started from where the first view's snapped
window, lifted onto the plane of the sparse points around it, projects, and was checked against
the crop by eye. Snapping then moves the corners onto LSD segments of the crop.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from shared_data import shared_data
from snapwright.io.networks import read_colmap, read_strecha_cameras
from snapwright.photo.lines import shot_segments
from snapwright.photo.network import Network, Shot
from snapwright.photo.single_shot import lift_to_plane, score_segments
from snapwright.photo.sketch import snap_sketch
from snapwright.photo.triangulate import fit_plane, reprojection_residuals, triangulate_points
from snapwright.photo.undistort import undistort_image, undistort_shot


def network(name: str) -> Network:
    folder = shared_data(name)
    assert (folder / "sparse").is_dir(), f"{folder} holds no sparse model"
    return read_colmap(folder)


def shot_named(net: Network, name: str) -> Shot:
    return next(shot for shot in net.shots.values() if shot.name == name)


def snap_on_crop(shot: Shot, sketch: np.ndarray, pad: int = 40, tolerance: float | None = None,
                 photo: bool = False):
    """The sketch snapped to the LSD segments of a crop around it (undistorted pinhole pixels);
    ``tolerance`` the snapping distance in pixels (default: snap_sketch's, 1.5% of the diagonal);
    ``photo``: with the undistorted photo, so that edges refine onto its intensity steps."""
    low = np.floor(sketch.min(axis=0) - pad).astype(int)
    high = np.ceil(sketch.max(axis=0) + pad).astype(int)
    segments = shot_segments(shot, crop=(*low, *high))
    image = undistort_image(shot)[0] if photo else None
    return snap_sketch(sketch, segments, (shot.camera.width, shot.camera.height), distance_tolerance=tolerance,
                       image=image)


def wall_plane(net: Network, shot: Shot, polygon: np.ndarray, grow: float) -> tuple[np.ndarray, np.ndarray]:
    """The least-squares plane of the sparse points that project within ``grow`` pixels of the
    polygon at about its depth (the wall around a window), and their indices."""
    pixels, depth = shot.project(net.points)
    near = shapely.contains_xy(shapely.Polygon(polygon).buffer(grow), pixels[:, 0], pixels[:, 1]) & (depth > 0)
    median = np.median(depth[near])
    near &= np.abs(depth - median) < 0.1 * median
    return fit_plane(net.points[near]), np.flatnonzero(near)


# -- Sceaux castle: SIMPLE_RADIAL (k1 = -0.16), not metric ------------------------------------------
# the ground-floor window left of the central door (100_7104.JPG): the sketch, drawn up to 10 px
# off, and the corners of the window's blue outer frame read off a 3x crop of the undistorted photo
SCEAUX_SKETCH = np.array([[1118.0, 1362.0], [1212.0, 1360.0], [1210.0, 1570.0], [1120.0, 1572.0]])
SCEAUX_FRAME = np.array([[1123.0, 1366.0], [1203.0, 1367.0], [1199.0, 1571.0], [1119.0, 1570.0]])
# the same frame's corners in the next photo (100_7105.JPG), read off a 6x crop of the undistorted photo
SCEAUX_FRAME_7105 = np.array([[1055.0, 1411.0], [1133.0, 1411.0], [1128.0, 1613.0], [1048.0, 1613.0]])


@pytest.mark.parametrize("photo", [False, True], ids=["segments", "photo"])
def test_sceaux_window_snaps_and_lifts_onto_the_facade(photo):
    net = network("sceaux_castle")
    shot = undistort_shot(shot_named(net, "100_7104.JPG"))
    snapped = snap_on_crop(shot, SCEAUX_SKETCH, photo=photo)
    assert snapped.snapped.all()
    assert np.hypot(*(snapped.corners - SCEAUX_FRAME).T).max() < 3.0       # on the frame, not the glass
    # a single-shot plane: the segments are planes fitted to the sparse points around the sketch
    # (the facade) and, as competitors, to points far behind and in front of it
    plane, rows = wall_plane(net, shot, snapped.corners, grow=150.0)
    assert len(rows) >= 30
    labels = np.full(len(net.points), -1)
    labels[rows] = 0
    # a window on a facade segment many times its size scores low: the threshold is lowered (it is
    # adjustable) rather than the segment cut down to the window
    scores = score_segments(shot, snapped.corners, (net.points, labels, [plane]), threshold=0.005, facing=False)
    assert scores.best == 0 and scores.m[0] >= 10
    corners = lift_to_plane(shot, snapped.corners, plane)
    back, _ = shot.project(corners)
    assert np.abs(back - snapped.corners).max() < 1e-6
    # the lifted window seen from the next shot lands on the window there. Its projection is a start,
    # not the answer: the plane of the wall points around the window is not exactly the window's
    # (the frame sits in a reveal, and 429 sparse points over a 300 px ring carry some tilt), so the
    # projected bottom corners fall about 6 px left of the frame (top corners 1-2 px). Snapping within
    # 10 px (the default 53 px tolerance of a 2832 px photo reaches the central mullion) puts all four
    # corners on the frame as read by eye off a 6x crop of 100_7105 (measured 1.6-2.4 px), and the two
    # snapped views agree: DLT through both reprojects within 1 px (measured 0.26-0.81 px).
    other = undistort_shot(shot_named(net, "100_7105.JPG"))
    projected, _ = other.project(corners)
    there = snap_on_crop(other, projected, tolerance=10.0, photo=photo)
    assert there.snapped.all()
    assert np.hypot(*(there.corners - projected).T).max() < 10.0, (projected, there.corners)
    assert np.hypot(*(there.corners - SCEAUX_FRAME_7105).T).max() < 3.0, there.corners
    both = triangulate_points([shot, other], [snapped.corners, there.corners])
    assert reprojection_residuals([shot, other], [snapped.corners, there.corners], both).max() < 1.0


# -- Strecha castle_p19: half-resolution photos, ground-truth cameras in gt_cameras_fullres ---------
# a window of the facade in 0004.jpg (white frame in a pink stone surround): the sketch was drawn by
# eye around the surround on a 4x crop (integers, a few pixels off). Snapped, its top and left edges
# lie on the surround's outer edges, its right edge on the white frame's right edge (the surround's
# outer right edge, about 10 px further right, gives LSD no long segment). The point compared below
# is its top-right corner, where the surround's top edge meets the frame's right edge: not a corner
# of one piece of stone, but a point the three views place consistently (DLT residuals 0.22-0.39 px);
# the other three corners snap 2-6 px apart between the views (frame, sill and shadow give LSD
# competing edges there)
STRECHA_SKETCH = np.array([[520.0, 696.0], [602.0, 698.0], [600.0, 832.0], [520.0, 832.0]])
STRECHA_CORNER = 1


@pytest.mark.parametrize("photo", [False, True], ids=["segments", "photo"])
def test_strecha_corner_from_three_sketched_views_matches_the_true_cameras(photo):
    folder = shared_data("strecha_castle_p19")
    net = network("strecha_castle_p19")
    truth = read_strecha_cameras(folder / "gt_cameras_fullres", downscale=2.0)
    by_name = {shot.name: shot for shot in net.shots.values()}
    true_by_name = {shot.name: shot for shot in truth.shots.values()}
    first = by_name["0004.jpg"]
    snapped = snap_on_crop(first, STRECHA_SKETCH, photo=photo)
    assert snapped.snapped.all()
    # the second and third views: the first view's window lifted onto the plane of the sparse wall
    # points around it, projected into 0003 and 0005 and snapped there (no pixel typed by hand)
    pixels, depth = first.project(net.points)
    near = shapely.contains_xy(shapely.Polygon(snapped.corners).buffer(60.0), pixels[:, 0], pixels[:, 1]) & (depth > 0)
    near &= np.abs(depth - np.median(depth[near])) < 1.0
    assert near.sum() >= 30
    lifted = lift_to_plane(first, snapped.corners, fit_plane(net.points[near]))
    names, views = ["0003.jpg", "0004.jpg", "0005.jpg"], []
    for name in names:
        if name == "0004.jpg":
            views.append(snapped.corners)
            continue
        shot = by_name[name]
        guess, _ = shot.project(lifted)
        there = snap_on_crop(shot, guess, photo=photo)
        assert there.snapped.all(), name
        views.append(there.corners)
    corner = [view[STRECHA_CORNER:STRECHA_CORNER + 1] for view in views]
    shots = [by_name[name] for name in names]
    true_shots = [true_by_name[name] for name in names]
    from_network = triangulate_points(shots, corner)
    from_truth = triangulate_points(true_shots, corner)
    # the three sketched views agree on this corner (measured 0.22-0.39 px)
    assert reprojection_residuals(shots, corner, from_network).max() < 1.0
    # metres: the sparse model was solved with the ground-truth poses held fixed, so this checks the
    # importers' camera and pixel conventions against each other more than the bundle adjustment
    gap = float(np.linalg.norm(from_network - from_truth))
    assert gap < 0.02, gap

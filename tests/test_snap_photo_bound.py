"""The snap moves a polygon placed from photos no further than the photos allow (snap.bounds).

A window triangulated from two shots 8 m away (about 1 cm standard deviation, photo.accuracy)
lies below an eave edge, within r_max of it. Placed 0.5 m below the edge (about 40 standard
deviations) the re-snap leaves it where the photos put it; without the photos' information the
same placement is pulled onto the edge (the roof, free too, meets it halfway), which shows the
bound is what holds it. Placed 1.5 cm below the edge (within three standard deviations) it still
snaps onto the edge, moved less than the bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from photo_scene import look_at, pinhole
from snapwright.model import PlanarPolygon, Plane
from snapwright.model.adjacency import snap_after_edit, snap_settings
from snapwright.model.model import Change
from snapwright.model.ops import new_plane, new_polygon
from snapwright.model.project import Project
from snapwright.photo.accuracy import placement_information
from snapwright.photo.triangulate import triangulate_points
from snapwright.snap.bounds import BOUND_SIGMAS

EAVE = 6.0          # m: the roof's front edge runs from x = 2 to 6 at y = 0, z = EAVE
R_MAX = 0.8


def _roof() -> PlanarPolygon:
    plane = Plane(np.array([0.0, 0.0, 1.0]), EAVE)
    corners = np.array([[2.0, 0.0, EAVE], [6.0, 0.0, EAVE], [6.0, 4.0, EAVE], [2.0, 4.0, EAVE]])
    return PlanarPolygon(plane, plane.to_2d(corners), segment=-1)


def _window(gap: float) -> np.ndarray:
    """(4, 3) a 2 m window on the facade plane y = 0, its top ``gap`` below the eave."""
    top = EAVE - gap
    return np.array([[3.0, 0.0, top - 2.0], [5.0, 0.0, top - 2.0], [5.0, 0.0, top], [3.0, 0.0, top]])


def _information(corners: np.ndarray) -> np.ndarray:
    """How well two shots 8 m away fix the corners when triangulated from their pixels."""
    camera = pinhole(1280, 960, 1100.0)
    shots = [look_at([2.0, -8.0, 2.0], [4.0, 0.0, 4.0], camera, 1),
             look_at([6.5, -7.5, 2.5], [4.0, 0.0, 4.0], camera, 2)]
    return placement_information(lambda views: triangulate_points(shots, views),
                                 [shot.project(corners)[0] for shot in shots])


def _placed(tmp_path, gap: float, informed: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """(window corners before, after) the re-snap of the window added below the roof, and how far
    its top corners are from the roof's front edge then."""
    project = Project.from_polygons(tmp_path / f"bound-{gap}-{informed}.snapwright", [_roof()], r_max=R_MAX)
    try:
        roof = next(iter(project.model.polygons))
        corners = _window(gap)
        information = _information(corners) if informed else None
        change = Change(project.model)
        plane = new_plane(change, np.array([0.0, -1.0, 0.0]), 0.0)
        pid = new_polygon(change, plane, [project.model.plane(plane).to_2d(corners).tolist()], label="window",
                          information=information)
        snap_after_edit(change, {pid}, snap_settings(project.store.meta("snap")), move=True)
        after = project.model.rings_3d(pid)[0]
        start, end = project.model.rings_3d(roof)[0][:2]
        along = (end - start) / np.linalg.norm(end - start)
        tops = after[2:] - start
        gaps = np.linalg.norm(tops - np.outer(tops @ along, along), axis=1)
        return corners, after, float(gaps.max())
    finally:
        project.close()


def test_the_information_is_about_a_centimetre():
    information = _information(_window(0.5))
    sigmas = np.sqrt(np.linalg.eigvalsh(np.linalg.inv(information)))
    assert 0.002 < sigmas.min() and sigmas.max() < 0.03, sigmas


@pytest.mark.parametrize("informed", [True, False], ids=["placed from photos", "without the photos' bound"])
def test_a_window_beyond_its_accuracy_is_not_pulled_onto_the_eave(tmp_path, informed):
    before, after, apart = _placed(tmp_path, 0.5, informed)
    if informed:
        assert np.abs(after - before).max() < 1e-6, after
        assert abs(apart - 0.5) < 1e-6
    else:
        assert apart < 1e-3, after   # the control: the eave is within reach of the snap


def test_a_window_within_its_accuracy_still_snaps_onto_the_eave(tmp_path):
    before, after, apart = _placed(tmp_path, 0.015, informed=True)
    assert apart < 1e-3, after
    moves = after - before
    reach = np.sqrt(np.einsum("ki,ij,kj->k", moves, _information(before), moves))
    assert 0 < reach.max() <= BOUND_SIGMAS, reach

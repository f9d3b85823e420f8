"""How well the photos fix a polygon placed from them (photo.accuracy): the first-order covariance
against the spread of real DLT triangulations (photo.triangulate) and plane liftings
(photo.single_shot) of pixels with that noise; the sketch's noise; bad input named."""

from __future__ import annotations

import numpy as np
import pytest

from photo_scene import WALL_PLANE, look_at, pinhole, window_corners
from snapwright.errors import SnapwrightError
from snapwright.photo.accuracy import corner_covariances, placement_information, sketch_sigma
from snapwright.photo.single_shot import lift_to_plane
from snapwright.photo.triangulate import triangulate_points

TRIALS = 400
SIGMA = 1.5   # px


def _shots():
    camera = pinhole(1280, 960, 1100.0)
    return [look_at([2.0, -9.0, 2.0], [4.0, 0.0, 3.0], camera, 1),
            look_at([6.0, -8.0, 2.5], [4.0, 0.0, 3.0], camera, 2),
            look_at([4.0, -12.0, 5.0], [4.0, 0.0, 3.0], camera, 3)]


def _pixels() -> list[np.ndarray]:
    return [shot.project(window_corners(0))[0] for shot in _shots()]


def _spread(place) -> np.ndarray:
    """(K, 3, 3) the covariance of the corners ``place`` makes from noisy pixels, over many trials."""
    rng, pixels = np.random.default_rng(3), _pixels()
    found = np.array([place([p + rng.normal(0, SIGMA, p.shape) for p in pixels]) for _ in range(TRIALS)])
    offsets = found - window_corners(0)
    return np.einsum("tki,tkj->kij", offsets, offsets) / TRIALS


def _agrees(predicted: np.ndarray, spread: np.ndarray) -> None:
    """Predicted and measured variances agree within sampling error (400 trials: about 7%) along
    the predicted axes, and the predicted covariance is singular where the spread is nil."""
    for corner in range(len(spread)):
        values, axes = np.linalg.eigh(predicted[corner])
        for value, axis in zip(values, axes.T):
            measured = axis @ spread[corner] @ axis
            if value < 1e-12 * values.max():
                assert measured < 1e-12 * values.max(), (corner, axis, measured)
            else:
                assert 0.8 < measured / value < 1.25, (corner, axis, measured / value)


def test_triangulated_corners_spread_as_predicted():
    shots = _shots()
    place = lambda pixels: triangulate_points(shots, pixels)
    _agrees(corner_covariances(place, _pixels(), SIGMA), _spread(place))


def test_lifted_corners_spread_within_the_plane_only():
    shot = _shots()[0]
    place = lambda pixels: lift_to_plane(shot, pixels[0], WALL_PLANE)
    predicted = corner_covariances(place, _pixels()[:1], SIGMA)
    _agrees(predicted, _spread(place))
    # the normal is the plane's business: the polygon's information has none along it
    information = placement_information(place, _pixels()[:1], SIGMA)
    assert np.abs(information @ WALL_PLANE[:3]).max() < 1e-6 * np.abs(information).max()
    assert np.linalg.matrix_rank(information, tol=1e-6 * np.abs(information).max()) == 2


def test_the_sketch_noise_comes_from_spare_observations_and_has_a_floor():
    assert sketch_sigma(np.full((3, 4), 0.1), 3) == 1.0
    # two views of four corners: 16 pixel coordinates, 12 unknowns
    assert sketch_sigma(np.full((2, 4), 3.0), 3) == pytest.approx(3.0 * np.sqrt(2.0))
    assert sketch_sigma(np.full((1, 4), 4.0), 2) == 1.0    # one shot on a plane: nothing spare


def test_bad_input_is_named():
    shot = _shots()[0]
    place = lambda pixels: lift_to_plane(shot, pixels[0], WALL_PLANE)
    with pytest.raises(SnapwrightError, match="sigma"):
        corner_covariances(place, _pixels()[:1], 0.0)

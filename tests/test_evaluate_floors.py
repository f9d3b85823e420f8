"""The mean a scan's noise allows (evaluate.floors): the unscanned ground's best height is as good
as its Cramer-Rao bound says, and the floor's ground part is the Metro mean such a ground gives
(split by truth face: evaluate.metro.mean_by_reference_face)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import CUBE_FACES, unit_cube
from snapwright.errors import SnapwrightError
from snapwright.evaluate import evaluate_against_reference, mean_by_reference_face
from snapwright.evaluate.faces import truth_regions
from snapwright.evaluate.floors import ground_fits, mean_floor, scan_noise
from snapwright.io import PointCloud, PolygonMesh
from snapwright.synth import ScanSettings, simulate_scan

CUBE = unit_cube()
BLOCK = PolygonMesh(CUBE.vertices * [10.0, 8.0, 6.0], CUBE_FACES, CUBE.groups, CUBE.objects)


def block_scan(seed: int, noise: float = 0.005) -> PointCloud:
    return simulate_scan(BLOCK, ScanSettings(density=100, noise=noise, scanners="all", seed=seed))


def test_the_best_ground_height_is_at_its_cramer_rao_bound():
    errors = []
    for seed in range(20):
        [fit] = ground_fits(BLOCK, block_scan(seed))
        assert fit.height == 0 and fit.region == truth_regions(BLOCK)[1][0]   # the bottom face's
        errors.append((fit.estimate - fit.height) / fit.bound)
    # 20 draws: the rms of a unit normal lies in [0.6, 1.4] with 99 % probability; a bound off by
    # the edge information (0.9) alone would not tell, one in the wrong power of the noise would
    assert 0.6 < np.sqrt(np.mean(np.square(errors))) < 1.4
    assert abs(np.mean(errors)) < 0.6
    # the bound shrinks with the root of the points per height: a quarter of the density, twice it
    sparse = simulate_scan(BLOCK, ScanSettings(density=25, noise=0.005, scanners="all", seed=0))
    assert ground_fits(BLOCK, sparse)[0].bound / fit.bound == pytest.approx(2, rel=0.05)


def test_the_ground_part_of_the_floor_is_the_metro_mean_of_a_ground_at_the_best_height():
    scan = block_scan(3)
    floor = mean_floor(BLOCK, scan)
    [fit] = floor.grounds
    assert fit.estimate != fit.height
    lowered = BLOCK.vertices.copy()
    lowered[lowered[:, 2] == 0, 2] = fit.estimate   # the walls follow the ground down (or up)
    model = PolygonMesh(lowered, CUBE_FACES, CUBE.groups, CUBE.objects)
    # split by the truth face nearest each sample, the Metro mean is the ground's (the walls'
    # extension lies in the walls' planes), and so is its share of the area
    shares, parts = mean_by_reference_face(model, BLOCK, samples=40_000)
    assert parts.sum() == pytest.approx(floor.ground, rel=0.03)
    assert parts[0] == pytest.approx(parts.sum(), rel=1e-3)
    assert shares[0] == pytest.approx(floor.shares[fit.region], rel=0.03)
    # the parts add up to evaluate_against_reference's mean over the same samples
    measured = evaluate_against_reference(model, BLOCK, samples=5_000)["model_to_reference"]["mean"]
    assert mean_by_reference_face(model, BLOCK, samples=5_000)[1].sum() == pytest.approx(measured, rel=1e-9)
    # the faces with points add their own least-squares offset errors, each far below the noise
    assert floor.ground < floor.mean < floor.ground + 0.005 / np.sqrt(len(scan) / 6)


def test_a_noiseless_scan_allows_an_exact_model():
    scan = block_scan(0, noise=0.0)
    assert scan_noise(BLOCK, scan) < 1e-12
    assert mean_floor(BLOCK, scan).mean < 1e-12


def test_a_scan_without_truth_faces_is_refused():
    scan = block_scan(0)
    with pytest.raises(SnapwrightError, match="'face' attribute") as error:
        mean_floor(BLOCK, PointCloud(scan.points))
    assert error.value.source == "scan"

"""Recessed panes within their wall's band as segments of their own (recon.panes): a door found
and fitted parallel to its wall without the bias of the points over it, no pane on walls of pure
noise, and hip seed 2's door (1% of the points) getting its one polygon in a soup that partitions
the points: the walls holed where their panes are, every other polygon as it was."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.evaluate.faces import compare_faces, truth_regions
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.panes import recessed_panes
from snapwright.synth import ScanSettings, make_building, simulate_scan

WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)    # y = 0, facing -y; u = x, v = z
SIGMA = 0.075       # the accuracy acceptance's noise (0.005 D) on the hip house
DENSITY = 300.0     # points per square metre on its walls
DEPTH = 0.1         # the synthetic houses' doors and panes, about 1.3 sigma behind the wall
DOOR = (3.0, 0.12, 4.1, 2.22)                     # x0, z0, x1, z1: the hip house's door
BAND = 0.157 + 3 * SIGMA                          # the openings' band: epsilon (0.01 D) + 3 sigma
MIN_POINTS = 200
SPACING = 0.056    # its mean spacing


def _wall(rng: np.random.Generator, door: bool) -> tuple[np.ndarray, np.ndarray]:
    """Noisy points of an 8 x 4 m wall (with the recessed door) and which lie on the door."""
    count = rng.poisson(DENSITY * 32.0)
    true = np.column_stack([rng.uniform(0, 8, count), np.zeros(count), rng.uniform(0, 4, count)])
    x0, z0, x1, z1 = DOOR
    on_door = door & (true[:, 0] > x0) & (true[:, 0] < x1) & (true[:, 2] > z0) & (true[:, 2] < z1)
    true[on_door, 1] = DEPTH
    return true + rng.normal(0, SIGMA, true.shape), on_door


def _panes(points: np.ndarray):
    """The panes of the wall as phase 1 leaves it: one segment of the points within its LMedS band
    (3 sigma), the far tail unclaimed."""
    labels = np.where(np.abs(points @ WALL.normal - WALL.offset) <= 3 * SIGMA, 0, -1)
    normals = np.tile(WALL.normal, (len(points), 1))
    return recessed_panes([WALL], [np.flatnonzero(labels == 0)], labels, points, normals, SIGMA, BAND,
                          MIN_POINTS, SPACING), labels


def test_a_door_within_the_band_is_a_segment_on_a_plane_parallel_to_its_wall_at_its_own_depth():
    errors, naive = [], []
    for seed in range(6):
        points, on_door = _wall(np.random.default_rng(seed), door=True)
        (pane,), labels = _panes(points)
        assert np.allclose(pane.plane.normal, WALL.normal)
        mine = np.zeros(len(points), dtype=bool)
        mine[pane.members] = True
        # the door's points, the far tail the wall's band left unclaimed included, less a rim of half a
        # noise deviation left to the wall; the noise carries a few wall points in over the edges
        assert (mine & on_door).sum() >= 0.8 * on_door.sum() and (mine & ~on_door).sum() <= 0.1 * mine.sum()
        assert np.any(mine & (labels < 0))
        errors.append(pane.plane.offset + DEPTH)
        naive.append(float(np.mean(points[mine] @ WALL.normal)) + DEPTH)
    # the standard error of one door's level is sigma / sqrt(690), 0.003 m: the blurred step's level
    # is unbiased, the mean of the pane's points lies about 0.005 m too near the wall
    assert abs(np.mean(errors)) <= 2 * 0.003 / np.sqrt(6) and np.max(np.abs(errors)) <= 3 * 0.003
    assert np.mean(naive) >= 0.004


def test_walls_of_pure_noise_give_no_pane():
    # find_recesses lets FALSE_OPENINGS = 0.01 regions per wall through (both signs): 0.2 expected here
    found = sum(len(_panes(_wall(np.random.default_rng(100 + seed), door=False)[0])[0]) for seed in range(20))
    assert found == 0


@pytest.fixture(scope="module")
def hip_seed_2():
    truth = make_building("hip", 2)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=2))
    return truth, scan, reconstruct(scan, snap=False)


def test_hip_seed_2s_door_gets_one_accurate_polygon(hip_seed_2):
    truth, scan, result = hip_seed_2
    regions, _ = truth_regions(truth)
    (door,) = [r for r, region in enumerate(regions) if {truth.groups[f] for f in region.faces} == {"door"}]
    (face,) = [f for f in compare_faces(result.soup, result.segments, scan, truth) if f.region == door]
    # issue 3's criteria: its own 698 points fit a plane 0.89 degrees off; its wall's normal holds
    assert face.polygons == 1 and face.normal_degrees <= 0.2 and face.offset <= 0.0002
    assert face.corner_error <= 0.01


def test_the_soup_is_a_partition_the_walls_holed_where_their_panes_are(hip_seed_2):
    _, scan, result = hip_seed_2
    without = reconstruct(scan, snap=False, openings=False)
    walls = len(without.planes)
    # each pane's points came from a wall's segment or were unclaimed, the other points stay put
    moved = result.segments >= walls
    assert np.all(result.segments[~moved] == without.segments[~moved])
    holed = set(without.segments[moved].tolist()) - {-1}
    assert holed and all(abs(without.planes[k].normal[2]) < 0.1 for k in holed)
    panes = [p for p in result.soup if p.segment >= walls]
    assert len(panes) == result.segments.max() + 1 - walls   # one polygon per pane
    for mine in result.soup:
        if mine.segment >= walls:
            continue
        (theirs,) = [p for p in without.soup if p.segment == mine.segment]
        if mine.segment not in holed:
            assert np.array_equal(mine.exterior, theirs.exterior) and len(mine.holes) == len(theirs.holes)
            continue
        # a wall keeps its outline and gets a hole where each of its panes is (a pane's frame is its
        # wall's: the planes are parallel)
        own = [p for p in panes if p.plane.normal @ mine.plane.normal > 1 - 1e-9
               and abs(p.plane.offset - mine.plane.offset) < 0.5 and p.shape.intersects(theirs.shape)]
        # (its edges balance the mass of its own points: the door's gone, its foot moves by a little)
        assert shapely.hausdorff_distance(shapely.Polygon(mine.exterior), shapely.Polygon(theirs.exterior)) < SIGMA
        assert len(mine.holes) == len(theirs.holes) + len(own)
        holes = [shapely.Polygon(h) for h in mine.holes]
        for pane in own:
            (hole,) = [h for h in holes if h.contains(pane.shape.centroid)]
            assert abs(hole.area - pane.area) <= 0.25 * pane.area

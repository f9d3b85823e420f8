"""Openings on bare walls: the region test's false rate on pure noise is the one FALSE_OPENINGS
means, and a shallow pane still stands out of it (recon.recesses, recon.region_null)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from snapwright.model import Plane
from snapwright.recon import recesses
from snapwright.recon.planes import CELL_POINTS, CELL_Z
from snapwright.recon.recesses import FALSE_OPENINGS, GROW_Z, find_recesses
from snapwright.recon import region_null
from snapwright.recon.region_null import grown_region_bound

WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)
SIGMA = 0.1        # 0.005 x the diagonal of a house of about 20 m: the accuracy acceptance's noise
DENSITY = 300.0    # points per square metre on a wall of such a scan


def _noise_wall(rng: np.random.Generator, width: float, height: float) -> np.ndarray:
    count = rng.poisson(DENSITY * width * height)
    return np.column_stack([rng.uniform(0, width, count), rng.normal(0, SIGMA, count), rng.uniform(0, height, count)])


def test_flat_walls_of_noise_pass_the_region_test_at_the_intended_rate(monkeypatch):
    # the regions passing the test reach recesses._merged, each sign's in one call
    passed = []

    def counting(boxes):
        passed.append(len(boxes))
        return merged(boxes)

    merged = recesses._merged
    monkeypatch.setattr(recesses, "_merged", counting)
    rng = np.random.default_rng(11)
    walls, found = 300, 0
    for _ in range(walls):
        found += len(find_recesses(WALL, _noise_wall(rng, rng.uniform(3, 13), rng.uniform(3, 8)), SIGMA))
    # FALSE_OPENINGS x 300 = 3 expected (Poisson: above 9 once in a thousand); a Bonferroni bound
    # over the cells, blind to their being picked for standing out, passes 18 of these walls' regions
    assert sum(passed) <= 3 * FALSE_OPENINGS * walls
    assert found <= sum(passed)


def test_the_calibrated_bound_is_above_bonferroni_and_grows_with_the_wall():
    sizes = (100, 1000, 10000)
    bounds = [grown_region_bound(cells, FALSE_OPENINGS / 2, CELL_Z, GROW_Z, CELL_POINTS) for cells in sizes]
    assert np.all(np.diff(bounds) > 0)
    # the regions are picked for standing out: their bound lies well beyond one for a single cell
    assert all(b > norm.isf(FALSE_OPENINGS / (2 * cells)) + 0.3 for b, cells in zip(bounds, sizes))


@pytest.mark.parametrize("seed", range(6))
def test_a_shallow_small_pane_is_still_found(seed):
    # a 0.8 x 1.0 m pane 0.6 sigma deep (the synthetic houses' panes are 0.1 m, about 1 sigma):
    # its cells stand out by 2.4 standard errors on average, its 240 points pool to about 9
    rng = np.random.default_rng(seed)
    points = _noise_wall(rng, 10.0, 6.0)
    pane = (np.abs(points[:, 0] - 4.0) < 0.4) & (np.abs(points[:, 2] - 3.0) < 0.5)
    points[pane, 1] += 0.6 * SIGMA
    (found,) = find_recesses(WALL, points, SIGMA)
    assert found.depth > 0
    # its centre within 1.5 sigma: each edge rests on a step of 0.6 sigma blurred by sigma
    assert np.abs(found.box.mean(axis=0) - [4.0, 3.0]).max() <= 1.5 * SIGMA


def test_the_simulation_kept_on_disk_gives_the_same_bound_and_a_read_only_cache_is_no_error(monkeypatch, tmp_path):
    bounds = [grown_region_bound(cells, FALSE_OPENINGS / 2, CELL_Z, GROW_Z, CELL_POINTS) for cells in (60, 6000)]
    for folder in (tmp_path / "cache", tmp_path / "cache", tmp_path / "file" / "below"):
        (tmp_path / "file").write_text("a file where the cache folder would be")
        monkeypatch.setenv("XDG_CACHE_HOME", str(folder))
        region_null._noise_regions.cache_clear()   # a new process
        again = [grown_region_bound(cells, FALSE_OPENINGS / 2, CELL_Z, GROW_Z, CELL_POINTS) for cells in (60, 6000)]
        assert again == bounds
    assert len(list((tmp_path / "cache" / "snapwright").glob("region_null-*.npy"))) == 1
    region_null._noise_regions.cache_clear()

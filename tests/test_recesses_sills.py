"""A balcony door's sill over its slab (issue 4: on the balconies house the sills came out 0.05 to
0.09 m low, the slab's top 0.1 m below them within the noise)."""

from __future__ import annotations

import numpy as np

from door_scene import DEPTH, DOOR, SIGMA, WALL, door_scene

from snapwright.recon.recesses import find_recesses, reveal_share

SLAB = (0.4, 2.6, 1.4, 0.8, 1.0)                  # x0, x1, how far out, bottom, top: 0.1 m under the sill


def _scene(seed: int) -> tuple[np.ndarray, tuple]:
    """The door with the slab's top and underside running on in front of the wall under it."""
    sx0, sx1, out, bottom, top = SLAB
    along, forth = np.array([sx1 - sx0, 0.0, 0.0]), np.array([0.0, out, 0.0])
    return door_scene(seed, [(np.array([sx0, -out, top]), along, forth, [0, 0, 1]),
                             (np.array([sx0, -out, bottom]), along, forth, [0, 0, -1])], (sx0, sx1, bottom, top))


def test_a_sill_over_a_slab_is_placed_without_the_slabs_pull():
    # the slab's noise tail behind the wall is about half as many points as the sill's reveal and
    # 0.1 m lower, and the wall the slab hides leaves fewer wall points below the sill than pane
    # points above it: taken as the reveal's and a full wall, they put the sill some 0.05 m low
    # on average; modeled, a sill is off by about 0.04 m either way, so the mean of eight is
    # within 0.025 m and none beyond 0.1 m
    errors = []
    for seed in range(8):
        points, across = _scene(seed)
        (door,) = [r for r in find_recesses(WALL, points, SIGMA, across) if r.depth > 0]
        errors.append(door.box[0, 1] - DOOR[1])
    errors = np.array(errors)
    assert abs(errors.mean()) < 0.025 and np.abs(errors).max() < 0.1, errors


def test_the_reveal_share_is_the_share_of_reveal_points_at_each_height():
    # a reveal DEPTH deep and a slab 1.4 m deep scanned alike per area, both blurred by the noise:
    # at each height off the wall, the share of the points that are the reveal's
    rng = np.random.default_rng(0)
    reveal = -rng.uniform(0, DEPTH, 100_000)
    slab = rng.uniform(0, 1.4, 1_400_000)
    height = np.concatenate([reveal, slab]) + rng.normal(0, SIGMA, 1_500_000)
    is_reveal = np.arange(len(height)) < len(reveal)
    for low in np.arange(-0.4, 0.4, 0.05):
        inside = (height >= low) & (height < low + 0.05)
        assert abs(is_reveal[inside].mean() - reveal_share(np.array([low + 0.025]), DEPTH, SIGMA)[0]) < 0.03, low
    # the slab's tail outnumbers the reveal's points half its depth behind the wall (sigma > DEPTH)
    assert reveal_share(np.array([-DEPTH / 2]), DEPTH, SIGMA)[0] < 0.5

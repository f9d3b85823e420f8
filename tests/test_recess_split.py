"""A door and a window beside it with a wall strip narrower than two cells between them are two
openings, not one at the mean depth of both panes and the strip (issue 4: the dormer house's
front door and window were one opening, max 0.0035 of the diagonal; recon.recess_split)."""

from __future__ import annotations

import numpy as np
import pytest

from test_recesses_alignment import DEPTH, SIGMA, WALLS, _facade

from snapwright.recon.recesses import find_recesses

DOOR, WINDOW = (1.0, 0.1, 2.1, 2.2), (2.5, 0.9, 3.8, 2.1)   # 0.4 m of wall between: about 1.7 cells


@pytest.mark.parametrize("seed", [0, 3, 5])   # 3 and 5: the strip's cells join them into one region
def test_a_door_and_a_window_a_narrow_strip_apart_are_two_openings_at_their_depth(seed):
    plane = WALLS[0]
    points, reveals = _facade(np.random.default_rng(seed), plane, [DOOR, WINDOW])
    found = sorted((r for r in find_recesses(plane, points, SIGMA, reveals) if r.depth > 0),
                   key=lambda r: r.box[0, 0])
    assert len(found) == 2
    for recess, truth in zip(found, (DOOR, WINDOW)):
        assert np.abs(recess.box - np.reshape(truth, (2, 2))).max() < SIGMA
        assert recess.depth == pytest.approx(DEPTH, abs=SIGMA / 4)


@pytest.mark.parametrize("seed", range(3))
def test_one_wide_opening_stays_one(seed):
    # a shop window 3.6 m wide and a ribbon window 3.5 x 0.7 m: the lines across them stand out
    # unevenly by noise, but two parts never explain their points better than one box
    openings = [(1.0, 0.1, 4.6, 2.3), (9.0, 0.9, 12.5, 1.6)]
    points, reveals = _facade(np.random.default_rng(seed), WALLS[0], openings)
    found = sorted((r for r in find_recesses(WALLS[0], points, SIGMA, reveals) if r.depth > 0),
                   key=lambda r: r.box[0, 0])
    assert len(found) == 2
    for recess, truth in zip(found, openings):
        assert np.abs(recess.box - np.reshape(truth, (2, 2))).max() < SIGMA

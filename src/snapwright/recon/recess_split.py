"""Two openings side by side that recon.recesses would fit as one: a door and a window beside it,
or two windows one above the other, with a wall strip between them narrower than about two cells.

recesses grows its regions through cells beyond GROW_Z and unites cell boxes that touch (one
opening whose cells noise split), and the noise blurs the strip's points across it, so the strip
joins both openings' cells. Their one box would be fitted as one opening with its pane at the mean
depth of both panes and the wall between them (beyond the thesis, whose openings are sketched one
by one, 5.6.5). A box is cut at the inner line of cells (pooled across the box, each side keeping
two cells) whose mean stands out least against the box's, where it falls short by more than
CELL_Z standard errors (a cheap first test: one opening's lines rarely dip that far); the two
parts, each fitted as an opening, replace the box where they explain its points better than the
box as one opening by more than chance explains five more parameters (a likelihood-ratio test at
SPLIT_LEVEL); parts are tried again in turn.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.stats import chi2

from snapwright.recon.planes import CELL_Z

SPLIT_LEVEL = 0.01   # the test level at which one opening's box is taken for two openings
EXTRA_PARAMETERS = 5  # two openings' four edges and depth each, against one opening's


@dataclass(frozen=True)
class ResidualMap:
    """recesses' map of a wall: its points in the wall's frame (``flat``) and their residuals
    (``offset``, positive in front), cells of side ``cell`` from ``low`` with per-cell sums of the
    residuals (``total``) and point counts (``count``), the noise ``sigma``."""
    flat: np.ndarray
    offset: np.ndarray
    low: np.ndarray
    cell: float
    total: np.ndarray
    count: np.ndarray
    sigma: float

    def metres(self, cell_box: np.ndarray) -> np.ndarray:
        return cell_box * self.cell + self.low

    def squared_residuals(self, recesses: list, cell_box: np.ndarray) -> float:
        """Sum of squares of the points within a cell of ``cell_box`` about the wall with
        ``recesses`` (each at its depth inside its box) cut into it."""
        box = self.metres(cell_box)
        near = np.all((self.flat > box[0] - self.cell) & (self.flat < box[1] + self.cell), axis=1)
        flat, expected = self.flat[near], np.zeros(int(near.sum()))
        for recess in recesses:
            expected[np.all((flat >= recess.box[0]) & (flat < recess.box[1]), axis=1)] = -recess.depth
        return float(np.sum((self.offset[near] - expected) ** 2))


def split_openings(box: np.ndarray, cells: ResidualMap, sign: float, fitted: Callable) -> list[np.ndarray]:
    """The cell box [[row0, col0], [row1, col1]] (end exclusive) on the map ``cells`` as the cell
    boxes of the openings it holds, standing out on ``sign``'s side; ``fitted(metre box)`` is the
    opening fitted from a box, or None."""
    cut = _weakest_line(box, cells.total, cells.count, sign, cells.sigma)
    if cut is None:
        return [box]
    axis, line = cut
    parts = [box.copy(), box.copy()]
    parts[0][1, axis], parts[1][0, axis] = line, line + 1
    one, two = fitted(cells.metres(box)), [fitted(cells.metres(part)) for part in parts]
    if None in two:
        return [box]
    gain = cells.squared_residuals([one] if one is not None else [], box) - cells.squared_residuals(two, box)
    if gain / cells.sigma ** 2 < chi2.isf(SPLIT_LEVEL, EXTRA_PARAMETERS):
        return [box]
    return [piece for part in parts for piece in split_openings(part, cells, sign, fitted)]


def _weakest_line(box: np.ndarray, total: np.ndarray, count: np.ndarray, sign: float,
                  sigma: float) -> tuple[int, int] | None:
    """(axis, cell line) of the box's inner line that stands out least on ``sign``'s side, with
    two lines of the box on each side of it; None where the box is too small for one or where
    that line's mean lies within CELL_Z of its standard errors of the box's mean: the noise's
    dip in one opening's lines, not worth fitting its parts for."""
    window = tuple(slice(box[0, k], box[1, k]) for k in (0, 1))
    mean = total[window].sum() / max(count[window].sum(), 1)
    best = None
    for axis in (0, 1):
        sums, counts = total[window].sum(axis=1 - axis), count[window].sum(axis=1 - axis)
        with np.errstate(invalid="ignore", divide="ignore"):
            dip = np.where(counts > 0, sign * (mean * counts - sums) / np.sqrt(counts) / sigma, -np.inf)
        if len(dip) < 5:
            continue
        line = 2 + int(np.argmax(dip[2:-2]))
        if dip[line] > CELL_Z and (best is None or dip[line] > best[0]):
            best = (dip[line], axis, box[0, axis] + line)
    return None if best is None else best[1:]

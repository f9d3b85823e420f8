"""How far a region grown from the cells of pure noise stands out: the bound its test must use.

Regions of a residual map (``recon.recesses``, step 2) are picked because their cells stand out:
seeded by a cell beyond ``seed_z`` standard errors, grown through neighbours beyond ``grow_z``,
two cells wide each way. Their pooled z is then far from standard normal (three cells just past
the seed bound pool to beyond 4), so a Bonferroni bound over the cells, which takes it for one,
lets through up to ten times the false regions it means to. The bound here is calibrated for the
picking: the pooled z of such regions on a seeded map of pure noise (cells of Poisson counts
round ``cell_points``, those under half of it left empty as the residual map leaves them), their
rate per cell, and the pooled z whose expected count on a map of ``cells`` cells is ``level``.
Beyond the simulated regions' tail the rate is extrapolated as an exponential (peaks over a
threshold): the pooled z of the few largest minus the threshold's, whose mean is its scale.
The simulation is seeded, so its result is kept on disk (the user's cache folder) for the next
process: it takes a third of a 100k-point house's reconstruction.
"""

from __future__ import annotations

import os
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy import ndimage

SIDE = 2000       # the simulated map is SIDE x SIDE cells (0.4-1 s, once per machine and setting)
TAIL = 25         # the largest regions the exponential tail is fitted to
SEED = 20240917   # the simulation's fixed seed: the bound is the same on every run
VERSION = 1       # of the simulation: a change to it must change this, so old cached results go unused


def grown_region_bound(cells: int, level: float, seed_z: float, grow_z: float, cell_points: int) -> float:
    """The pooled z a grown region of a noise map of ``cells`` filled cells exceeds with expected
    count ``level`` (one sign: a region of cells standing out one way)."""
    pooled, simulated_cells = _noise_regions(seed_z, grow_z, cell_points)
    # the number of simulated regions beyond the bound: level per ``cells`` cells
    beyond = level * simulated_cells / max(cells, 1)
    if beyond >= len(pooled):
        return float(pooled[-1]) if len(pooled) else -np.inf   # fewer regions than that anywhere: each passes
    tail = min(TAIL, len(pooled) - 1)
    if beyond >= tail:
        return float(pooled[int(beyond)])
    scale = float(np.mean(pooled[:tail] - pooled[tail]))
    return float(pooled[tail] + scale * np.log(tail / beyond))


@lru_cache(maxsize=4)
def _noise_regions(seed_z: float, grow_z: float, cell_points: int) -> tuple[np.ndarray, int]:
    """The pooled z of the regions a noise map yields, largest first, and the map's filled cells,
    from the disk cache where an earlier process left them."""
    cache = _cache_folder() / f"region_null-v{VERSION}-{SIDE}-{SEED}-{seed_z!r}-{grow_z!r}-{cell_points}.npy"
    try:
        kept = np.load(cache)
        return kept[1:], int(kept[0])
    except (OSError, ValueError, IndexError):
        pass   # not there (or unreadable): simulate
    pooled, filled = _simulated_regions(seed_z, grow_z, cell_points)
    try:
        cache.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=cache.parent, suffix=".npy", delete=False) as handle:
            np.save(handle, np.concatenate([[filled], pooled]))
        os.replace(handle.name, cache)   # whole or not at all, whichever process writes first
    except OSError:
        pass       # a read-only home: the next process simulates again
    return pooled, filled


def _cache_folder() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "snapwright"


def _simulated_regions(seed_z: float, grow_z: float, cell_points: int) -> tuple[np.ndarray, int]:
    """The pooled z of the regions a seeded noise map yields, largest first, and its filled cells."""
    rng = np.random.default_rng(SEED)
    count = rng.poisson(cell_points, (SIDE, SIDE)).astype(np.float64)
    count[count < cell_points // 2] = 0
    z = rng.standard_normal((SIDE, SIDE))
    regions, number = ndimage.label((count > 0) & (z > grow_z))
    label = regions.ravel()
    member = np.flatnonzero(label)
    label = label[member]
    rows, cols = np.divmod(member, SIDE)

    def per_region(values: np.ndarray) -> np.ndarray:
        return np.bincount(label, values, minlength=number + 1)[1:]

    weight = count.ravel()[member]
    size = per_region(np.ones(len(member)))
    seeded = per_region((z.ravel()[member] > seed_z).astype(np.float64)) > 0
    # spans two cells each way: its rows (columns) are not all one, their variance is not zero
    wide = [per_region(x.astype(np.float64) ** 2) * size - per_region(x.astype(np.float64)) ** 2 > 0
            for x in (rows, cols)]
    # the pooled mean's z: cell means of z sigma / sqrt(n) weighted by their counts n
    pooled = per_region(z.ravel()[member] * np.sqrt(weight)) / np.sqrt(per_region(weight))
    return np.sort(pooled[seeded & wide[0] & wide[1]])[::-1], int(np.count_nonzero(count))

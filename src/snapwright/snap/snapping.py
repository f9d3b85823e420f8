"""O-Snap: alternate adjacency search and optimization until the soup stops changing (thesis 5.5)."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from snapwright.geometry import signed_area
from snapwright.snap.optimize import Weights, gauss_newton_step
from snapwright.snap.prune import global_prune, local_prune, vertex_edge_distance
from snapwright.snap.search import Matches, find_matches
from snapwright.snap.soup import Soup

# A final pass with the snapping weight raised this much closes the gaps the data terms leave open
# where more planes meet than a point can satisfy (e.g. four roof faces at an apex), so that
# welding matched vertices moves them by round-off only.
CLOSING_WEIGHT = 1e4
RESNAP_STEPS = 3


@dataclass(frozen=True)
class SnapSettings:
    r_max: float                     # largest gap closed
    length_unit: float               # distances in the energy are measured in this unit
    weights: Weights = Weights()
    rounds: int = 12                 # most search-optimize alternations
    steps: int = 8                   # most Gauss-Newton steps per round
    tolerance: float = 1e-3          # a step moving no vertex further than this (x unit) has converged


@dataclass
class SnapState:
    soup: Soup
    matches: Matches
    report: dict = field(default_factory=dict)


def snap(soup: Soup, settings: SnapSettings, active: np.ndarray | None = None,
         frozen: np.ndarray | None = None, fixed: Matches | None = None) -> SnapState:
    """Snap ``soup`` in place.

    For a local re-snap: ``active`` (V,) bool limits the search and the pruning to matches with
    an element there, ``fixed`` are the matches kept from before elsewhere, ``frozen`` (P,) bool
    polygons stay where they are.
    """
    seconds = {"search": 0.0, "pruning": 0.0, "optimization": 0.0}
    pruned: dict[str, int] = {}
    previous = None
    matches = Matches()
    steps = rounds = 0
    tolerance = settings.tolerance * settings.length_unit
    settled = False
    for rounds in range(1, settings.rounds + 1):
        found, counts, spent = search_and_prune(soup, settings.r_max, active, fixed)
        for stage, value in spent.items():
            seconds[stage] += value
        if settled and found.key() == previous:
            break     # the last round converged and the search finds nothing new: stable
        matches = found
        pruned = {**counts, "degenerate step": pruned.get("degenerate step", 0)}
        clock = time.perf_counter()
        moved = 0.0
        # E_cur holds the vertices near where this round found them: within a round the energy
        # is then fixed and Gauss-Newton converges in a few steps
        anchor = soup.positions()
        for _ in range(settings.steps):
            moved, matches, refused = safe_step(soup, matches, settings.weights, settings.length_unit, frozen, anchor)
            pruned["degenerate step"] = pruned.get("degenerate step", 0) + refused
            steps += 1
            if moved < tolerance:
                break
        seconds["optimization"] += time.perf_counter() - clock
        settled, previous = moved < tolerance, matches.key()
    clock = time.perf_counter()
    closing = Weights(settings.weights.snap * CLOSING_WEIGHT, settings.weights.ref, settings.weights.perp,
                      settings.weights.cur, settings.weights.right_angle_window_degrees)
    anchor = soup.positions()
    for _ in range(settings.steps):
        steps += 1
        moved, matches, refused = safe_step(soup, matches, closing, settings.length_unit, frozen, anchor)
        pruned["degenerate step"] += refused
        if moved < tolerance:
            break
    seconds["optimization"] += time.perf_counter() - clock
    report = {"matches": matches.counts(), "pruned": pruned, "rounds": rounds, "gauss_newton_steps": steps,
              "largest_gap": largest_gap(soup, matches), "seconds": seconds}
    return SnapState(soup, matches, report)


def search_and_prune(soup: Soup, r_max: float, active: np.ndarray | None = None,
                     fixed: Matches | None = None) -> tuple[Matches, dict[str, int], dict[str, float]]:
    """The pruned matches of the soup as it stands, how many each rule pruned, and the seconds spent.

    With ``active`` (V,) bool only matches there are searched and pruned; ``fixed`` are kept.
    """
    clock = time.perf_counter()
    found, radii = find_matches(soup, r_max, active)
    if fixed is not None:
        found = found | fixed
    seconds = {"search": time.perf_counter() - clock}
    clock = time.perf_counter()
    positions = soup.positions()
    if active is None:
        matches, local = local_prune(soup, found, positions)
        matches, global_ = global_prune(soup, matches, positions, reach=radii.r)
    else:
        # only matches within the polygons around the edit can change: prune those
        near = np.isin(soup.polygon, soup.polygon[active])
        judged, rest = found.touching(soup, near), found.apart_from(soup, near)
        judged, local = local_prune(soup, judged, positions)
        judged, global_ = global_prune(soup, judged, positions, active, radii.r)
        matches = judged | rest
    seconds["pruning"] = time.perf_counter() - clock
    return matches, {**local, **global_}, seconds


def resnap(soup: Soup, matches: Matches, changed: np.ndarray, settings: SnapSettings) -> SnapState:
    """Snap again after an edit of the polygons ``changed`` (indices), searching only near them.

    Vertices within 2 r_max of a changed polygon are searched and pruned anew; matches elsewhere
    are kept; polygons without such a vertex do not move.
    """
    changed = np.asarray(changed, dtype=np.int64)
    positions = soup.positions()
    seeds = np.flatnonzero(np.isin(soup.polygon, changed))
    active = np.zeros(soup.vertex_count, dtype=bool)
    if len(seeds):
        near = cKDTree(positions).query_ball_point(positions[seeds], 2 * settings.r_max, return_sorted=False)
        active[np.concatenate([np.asarray(n, dtype=np.int64) for n in near])] = True
    frozen = np.ones(soup.polygon_count, dtype=bool)
    frozen[soup.polygon[active]] = False
    # an edit moves little: a few steps per round suffice, the next round continues from there
    local = dataclasses.replace(settings, steps=min(settings.steps, RESNAP_STEPS))
    return snap(soup, local, active=active, frozen=frozen, fixed=matches.apart_from(soup, active))


def safe_step(soup: Soup, matches: Matches, weights: Weights, length_unit: float,
              frozen: np.ndarray | None, anchor: np.ndarray | None = None,
              attempts: int = 8) -> tuple[float, Matches, int]:
    """A Gauss-Newton step that never leaves a polygon folded or self-intersecting.

    Pruning keeps the matches consistent, but real data can still hold a pair of matches that
    pulls a polygon through itself. If a step does that, it is undone, the matches of the vertex
    that moved furthest in each broken polygon are dropped, and the step is retried.
    Returns (largest move, the matches kept, how many were dropped).
    """
    dropped = 0
    for _ in range(attempts):
        saved = (soup.origins.copy(), soup.axes1.copy(), soup.axes2.copy(), soup.xy.copy())
        before = soup.positions()
        moved = gauss_newton_step(soup, matches, weights, length_unit, frozen, anchor)
        moving = range(soup.polygon_count) if frozen is None else np.flatnonzero(~frozen)
        broken = [i for i in moving if not _intact(soup, i, saved[3])]
        if not broken:
            return moved, matches, dropped
        displacement = np.linalg.norm(soup.positions() - before, axis=1)
        soup.origins[:], soup.axes1[:], soup.axes2[:], soup.xy[:] = saved
        culprits = [max(np.concatenate(soup.rings_of(i)), key=lambda v: displacement[v]) for i in broken]
        matches, count = matches.without_vertices(soup, np.array(culprits))
        dropped += count
        if count == 0:
            return 0.0, matches, dropped
    return 0.0, matches, dropped


def _intact(soup: Soup, polygon: int, xy_before: np.ndarray) -> bool:
    """Is the polygon still a valid region with the orientation it had?"""
    shape = soup.shape(polygon)
    if not shape.is_valid or shape.area <= 0:
        return False
    ring = soup.rings_of(polygon)[0]
    return signed_area(soup.xy[ring]) * signed_area(xy_before[ring]) > 0


def largest_gap(soup: Soup, matches: Matches) -> float:
    """The largest distance between matched elements."""
    positions = soup.positions()
    gaps = [0.0]
    if len(matches.vv):
        gaps.append(np.linalg.norm(positions[matches.vv[:, 0]] - positions[matches.vv[:, 1]], axis=1).max())
    if len(matches.ve):
        gaps.append(vertex_edge_distance(soup, positions, matches.ve).max())
    if len(matches.vf):
        face = matches.vf[:, 1]
        gaps.append(np.abs(np.einsum("ij,ij->i", soup.normals()[face], positions[matches.vf[:, 0]])
                           - soup.offsets()[face]).max())
    return float(max(gaps))

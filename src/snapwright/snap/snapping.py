"""O-Snap: alternate adjacency search and optimization until the soup stops changing (thesis 5.5)."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.snap.bounds import within_bounds
from snapwright.snap.optimize import PointReference, Weights, gauss_newton_step
from snapwright.snap.prune import global_prune, local_prune, vertex_edge_distance
from snapwright.snap.search import Matches, find_matches, polygons_in_reach
from snapwright.snap.soup import Soup

# The polish (a last pass with the matches of the settled rounds) raises the snapping weight this
# much: it closes the gaps the data terms leave open where more planes meet than a point can
# satisfy (e.g. four roof faces at an apex), so that welding matched vertices moves them by
# round-off only.
CLOSING_WEIGHT = 1e4
# The polish squares only angles within this many degrees of 90: what the plane fits' errors
# (milliradians) explain; a roof pitched 8 degrees is not a wall a fit turned by 8 degrees, and
# squaring it turned the walls below it. A wall whose few points fix its normal by degrees gets the
# window its uncertainty explains beside a well-determined neighbour (snap.optimize._pair_windows).
POLISH_RIGHT_ANGLE_DEGREES = 5.0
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
         frozen: np.ndarray | None = None, fixed: Matches | None = None,
         points: np.ndarray | None = None, point_segments: np.ndarray | None = None) -> SnapState:
    """Snap ``soup`` in place.

    Rounds of search and optimization (thesis 5.5; E_cur holds each round near where it began,
    which keeps E_perp2 from collapsing edges and the rounds stable) run until the matches stop
    changing. A polish with those matches then closes every gap (:data:`CLOSING_WEIGHT`) at the
    minimum of the data terms, E_cur only damping each step: the rounds close centimetre gaps
    partly by turning planes, the polish turns them back and moves vertices along the planes.
    With ``points`` (N, 3) and their ``point_segments`` (N,), the polish measures E_ref at the
    points of each polygon's segment (:class:`snapwright.snap.optimize.PointReference`).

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
        kept = matches.key()
        # the steps refused what the search found again and converged where the last round
        # left off: every further round would repeat this one
        repeated = kept == previous
        settled, previous = moved < tolerance, kept
        if settled and repeated:
            break
    clock = time.perf_counter()
    reference = None if points is None or point_segments is None else PointReference.of(soup, points, point_segments)
    polish = dataclasses.replace(settings.weights, snap=settings.weights.snap * CLOSING_WEIGHT,
                                 right_angle_window_degrees=POLISH_RIGHT_ANGLE_DEGREES)
    for _ in range(settings.steps):
        steps += 1
        # E_cur anchored where each step starts (no anchor) only damps the step: the polish
        # converges to the minimum of the data terms, whatever the rounds' E_cur left behind
        moved, matches, refused = safe_step(soup, matches, polish, settings.length_unit, frozen,
                                            point_reference=reference)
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
    Found matches that would move a polygon placed from photos beyond its bound are refused
    (:mod:`snapwright.snap.bounds`).
    """
    clock = time.perf_counter()
    found, radii = find_matches(soup, r_max, active)
    positions = soup.positions()
    found, beyond = within_bounds(soup, found, positions)
    if fixed is not None:
        found = found | fixed
    seconds = {"search": time.perf_counter() - clock}
    clock = time.perf_counter()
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
    bound = {"photo bound": beyond} if soup.information is not None else {}
    return matches, {**local, **global_, **bound}, seconds


def resnap(soup: Soup, matches: Matches, changed: np.ndarray, settings: SnapSettings) -> SnapState:
    """Snap again after an edit of the polygons ``changed`` (indices), searching only near them.

    Vertices within 2 r_max of a changed polygon are searched and pruned anew; matches elsewhere
    are kept; polygons without such a vertex do not move. Only the neighbourhood (see
    :func:`neighbourhood`) takes part, as a soup of its own: the cost of a re-snap does not grow
    with the model. ``report["polygons"]`` counts the neighbourhood's polygons.
    """
    positions = soup.positions()
    active, frozen, fixed = edit_scope(soup, positions, matches, changed, settings.r_max)
    # the snap runs on the neighbourhood as a soup of its own, so that no step of it costs what
    # the whole model costs; numbered in the same order, it finds and solves exactly the same
    part = soup.part(neighbourhood(soup, positions, active, ~frozen, fixed, settings.r_max))
    held, elsewhere = fixed.split(soup, part.polygon_number >= 0)
    state = snap(part.soup, resnap_settings(settings), active=active[part.vertices], frozen=frozen[part.polygons],
                 fixed=held.renumbered(part.vertex_number, part.polygon_number))
    part.write_back(soup)
    result = state.matches.renumbered(part.vertices, part.polygons) | elsewhere
    # largest_gap stays the neighbourhood's: nothing else moved
    report = {**state.report, "matches": result.counts(), "polygons": len(part.polygons)}
    return SnapState(soup, result, report)


def edit_scope(soup: Soup, positions: np.ndarray, matches: Matches, changed: np.ndarray,
               r_max: float) -> tuple[np.ndarray, np.ndarray, Matches]:
    """What a re-snap after an edit of the polygons ``changed`` works on: (V,) bool the vertices
    within 2 r_max of them (searched and pruned anew), (P,) bool the polygons without such a
    vertex (frozen), and the matches kept (those with no element at an active vertex)."""
    seeds = np.flatnonzero(np.isin(soup.polygon, np.asarray(changed, dtype=np.int64)))
    active = np.zeros(soup.vertex_count, dtype=bool)
    if len(seeds):
        near = cKDTree(positions).query_ball_point(positions[seeds], 2 * r_max, return_sorted=False)
        active[np.concatenate([np.asarray(n, dtype=np.int64) for n in near])] = True
    frozen = np.ones(soup.polygon_count, dtype=bool)
    frozen[soup.polygon[active]] = False
    return active, frozen, matches.apart_from(soup, active)


def resnap_settings(settings: SnapSettings) -> SnapSettings:
    """An edit moves little: a few steps per round suffice, the next round continues from there."""
    return dataclasses.replace(settings, steps=min(settings.steps, RESNAP_STEPS))


def neighbourhood(soup: Soup, positions: np.ndarray, active: np.ndarray, moving: np.ndarray, fixed: Matches,
                  r_max: float) -> np.ndarray:
    """The polygons a re-snap around ``active`` (V,) bool reads (ascending): those the search can
    find partners in, the ``moving`` (P,) bool ones, and every polygon a kept match ties to a
    moving one (pruning follows those chains, the optimizer holds those partners where they are)."""
    pairs = fixed.polygon_pairs(soup)
    tied = np.r_[pairs[moving[pairs[:, 0]], 1], pairs[moving[pairs[:, 1]], 0]]
    return np.union1d(np.union1d(polygons_in_reach(soup, positions, active, r_max), tied), np.flatnonzero(moving))


def safe_step(soup: Soup, matches: Matches, weights: Weights, length_unit: float,
              frozen: np.ndarray | None, anchor: np.ndarray | None = None,
              point_reference: PointReference | None = None, attempts: int = 8) -> tuple[float, Matches, int]:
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
        moved = gauss_newton_step(soup, matches, weights, length_unit, frozen, anchor, point_reference)
        moving = np.arange(soup.polygon_count) if frozen is None else np.flatnonzero(~frozen)
        broken = moving[~_intact(soup, moving, saved[3])]
        if not len(broken):
            return moved, matches, dropped
        displacement = np.linalg.norm(soup.positions() - before, axis=1)
        soup.origins[:], soup.axes1[:], soup.axes2[:], soup.xy[:] = saved
        culprits = [max(np.concatenate(soup.rings_of(i)), key=lambda v: displacement[v]) for i in broken]
        matches, count = matches.without_vertices(soup, np.array(culprits))
        dropped += count
        if count == 0:
            return 0.0, matches, dropped
    return 0.0, matches, dropped


def _intact(soup: Soup, polygons: np.ndarray, xy_before: np.ndarray) -> np.ndarray:
    """Which of ``polygons`` are still valid regions with the orientation they had?"""
    shapes = soup.shapes(polygons)
    kept_turn = soup.exterior_areas()[polygons] * soup.exterior_areas(xy_before)[polygons] > 0
    return shapely.is_valid(shapes) & (shapely.area(shapes) > 0) & kept_turn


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

"""Recessed openings (windows, doors) found in the points of a closed model's walls and cut into it.

A pane set back by about the noise level lies inside the RANSAC band, so its wall's segment claims
its points and phase 1 gives one flat wall (thesis 5.4.1, Figure 5.2: LMedS keeps the facade's
plane, but the panes stay in its segment). The thesis separates such parallel structures by hand
(5.6.6, k-means on the distances) and models them as child polygons whose side faces run to the
parent's plane, with the child's outline cut out of the parent (5.6.5, Hierarchies; the editor's
``model.ops.connect``). Here the same result is found automatically, per wall polygon:

1. The residual map: the wall's points (and the unclaimed or other segments' points facing its way
   within the RANSAC band of it, which may be the pane's) binned on a grid in the wall's frame.
   A cell of n points has a mean residual with standard error sigma / sqrt(n), so a 0.1 m recess
   stands out at a noise of 0.08 m once a cell holds about 16 points.
2. Cells more than ``CELL_Z`` standard errors behind the wall's trend (an affine fit to the other
   cells, so a slightly tilted snapped plane flags nothing) are grown into 4-connected regions
   through their neighbours beyond ``GROW_Z`` (a thinly scanned wall's panes stand out by little
   more than ``CELL_Z`` per cell, and noise leaves their flagged cells apart); a region is an
   opening when it spans two cells each way and its pooled mean is beyond the bound that such
   grown regions of pure noise pass ``FALSE_OPENINGS`` times per wall of its cell count: their
   cells were picked for standing out, so a Bonferroni bound (which takes the pooled z for a
   standard normal one) would pass up to ten times that (:mod:`snapwright.recon.region_null`).
3. Its outline is a rectangle along the wall's frame (u is horizontal on a wall, v runs up it: the
   axes of facade openings), its four edges placed by least squares on the points: a step of the
   region's depth blurred by the noise (which moves points along the wall as much as off it), and
   the points of the reveal facing into the opening, which lie on the edge, and those of the two
   reveals that cross it (a side's sill and head), which end there blurred by the noise (on a small
   wall the step and the edge's own reveal leave it to a few points): all are terms of one sum of
   squares (the last as minus twice sigma squared its log-likelihood), so edges are not quantized
   to cells and do not drift inwards where the reveals hide the pane's rim from the scanner. The
   depth is the mean residual of the points inside. Edges that line up (a storey's sills and
   heads, windows above one another, one width per window type) are placed together where a
   likelihood ratio test accepts it and each edge's own points agree with the line
   (:func:`align_edges`). Rectangles
   that overlap once placed are one opening found twice, placed again from their joint box. A
   surface facing like a reveal that runs on in front of the wall (a balcony's slab under a door,
   its parapet beside it) is not one, but within the noise of one: behind the wall its noise
   tail mixes with the reveal's points, each weighed by how likely its height off the wall makes
   it the reveal's, and the wall it hides (from its top to its underside) sends no points across
   the edge (:meth:`Edge.cost`). An edge sees the points within reach of where it stands, so the edges are
   placed again in rounds until the box settles.
4. Each opening becomes a hole loop in its wall (all of a wall's holes in one triangulation, as
   ``snap.close._open_face_under`` cuts a chimney's loop into its roof), four reveals from the
   hole's edges to the pane and the pane, on the wall's vertices by index, so the closed model
   stays closed. Panes reaching down near the wall's bottom are doors (the export's rule,
   ``DOOR_BAND``), the others windows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy import ndimage
from scipy.special import ndtr
from scipy.stats import chi2, norm

from snapwright.export.semantics import DOOR_BAND, ROOF_SINE
from snapwright.geometry import closed_by_index, convex_pieces, drop_cyclic_repeats, newell_normal, signed_area
from snapwright.io.mesh import PolygonMesh
from snapwright.model import Plane
from snapwright.recon.planes import CELL_POINTS, CELL_Z, fit_plane
from snapwright.recon.recess_split import ResidualMap, split_openings
from snapwright.recon.region_null import grown_region_bound
from snapwright.snap.close import boundary_loops
from snapwright.snap.soup import Soup

FALSE_OPENINGS = 0.01     # expected false openings on a flat wall of pure noise (both signs)
FACING = np.cos(np.radians(25.0))   # points whose normal is within this of the wall's may be a pane's
GROW_Z = 1.5             # cells this many standard errors behind join a region grown from one beyond CELL_Z
TREND_ROUNDS = 3          # affine trend refitted without the flagged cells
EDGE_ROUNDS = 5           # at most this many rounds of edges and depth re-estimated in turn, until no edge moves
ALIGN_LEVEL = 0.01        # the test level at which edges that line up are placed together
REVEAL_SPILL = 0.1        # a reveal's points beyond 3 sigma in front of the wall, as a share of those behind it
NOISE_FLOOR = 0.1         # the least noise assumed, as a share of the rim (the point spacing)
SIZE_Z = 4.0              # openings are of one type where their sizes differ by at most this many standard errors


@dataclass
class Edge:
    """One side of a recess's rectangle and the points that place it: their coordinates across
    the edge (in the wall's frame), their offsets off the wall, the pane's depth, which way is in."""

    across: np.ndarray
    offset: np.ndarray
    depth: float
    inward: float          # +1: the inside lies towards larger coordinates
    sigma: float
    position: float = 0.0
    reveal: np.ndarray = field(default_factory=lambda: np.zeros(0))   # across coordinates of its reveal's points
    # where a surface facing like the reveal runs on in front of the wall outside the edge (a
    # balcony's slab under a door): the across coordinate it meets the wall at (None: no such
    # surface), each reveal point's prior probability of being the reveal's rather than that
    # surface's scatter, and where the surface's underside meets the wall (None: not scanned)
    front: float | None = None
    share: np.ndarray | None = None
    under: float | None = None
    # the points of the two reveals that cross this edge's end (a side's sill and head) within the
    # across coordinates ``window`` (low, high) taken: they run up to the edge and thin out across
    # it as the noise blurs their end, so they place it too (None: not used, a surface runs on in
    # front of one)
    ends: np.ndarray | None = None
    window: tuple[float, float] = (0.0, 0.0)

    def cost(self, trials: np.ndarray) -> np.ndarray:
        """Sum of squares with the edge at each of ``trials``: the offsets from the blurred step,
        and the reveal's points from the edge (they lie on it, scattered by the same noise).

        With a surface in front, the wall outside the edge runs only to where that surface meets
        it (and on again from its underside), so fewer wall points blur across the edge than the
        pane's; and the reveal's points are a mixture of the reveal's and the surface's noise
        tail behind the wall: their term is minus twice sigma squared the log-likelihood, which
        is the sum of squares where all are the reveal's."""
        inside = (self.across[None, :] - trials[:, None]) * self.inward / self.sigma
        pane = ndtr(inside)
        if self.front is not None:
            beyond = (self.front - self.across[None, :]) * self.inward / self.sigma
            wall = np.maximum(ndtr(-inside) - ndtr(beyond), 0.0)
            if self.under is not None:
                wall = wall + ndtr((self.under - self.across[None, :]) * self.inward / self.sigma)
            pane = pane / np.maximum(pane + wall, np.finfo(float).tiny)
        step = ((self.offset[None, :] + self.depth * pane) ** 2).sum(axis=1) + self._ends_cost(trials)
        apart = self.reveal[None, :] - trials[:, None]
        if self.front is None:
            return step + (apart ** 2).sum(axis=1)
        likelihood = np.logaddexp(np.log(self.share) - apart ** 2 / (2 * self.sigma ** 2),
                                  np.log1p(-self.share) - (self.reveal - self.front) ** 2 / (2 * self.sigma ** 2))
        return step - 2 * self.sigma ** 2 * likelihood.sum(axis=1)

    def _ends_cost(self, trials: np.ndarray) -> np.ndarray:
        """Minus twice sigma squared the log-likelihood of :attr:`ends`: spread evenly up to the
        edge, their end blurred by the noise (a density falling as the normal distribution's tail
        across the edge), normalized over the :attr:`window` they were taken from (the integral of
        the normal distribution function is x ndtr(x) + pdf(x))."""
        if self.ends is None or not len(self.ends):
            return np.zeros(len(trials))
        inside = (self.ends[None, :] - trials[:, None]) * self.inward / self.sigma
        low, high = ((np.asarray(self.window)[:, None] - trials[None, :]) * self.inward / self.sigma)
        length = self.sigma * np.abs(low * ndtr(low) + norm.pdf(low) - high * ndtr(high) - norm.pdf(high))
        tiny = np.finfo(float).tiny
        density = np.log(np.maximum(ndtr(inside), tiny)).sum(axis=1)
        likelihood = density - len(self.ends) * np.log(np.maximum(length, tiny))
        return -2 * self.sigma ** 2 * likelihood

    def standard_error(self) -> float:
        """The position's standard error from the curvature of :meth:`cost` there: a sum of
        squares rising as (x - x0)^2 sigma^2 / s^2 has second derivative 2 sigma^2 / s^2."""
        step = self.sigma / 8
        left, mid, right = self.cost(self.position + np.array([-step, 0.0, step]))
        curvature = (left - 2 * mid + right) / step ** 2
        return float(self.sigma * np.sqrt(2 / curvature)) if curvature > 0 else np.inf


@dataclass
class Recess:
    """A rectangular opening in a wall's frame: box [[u0, v0], [u1, v1]], the pane's depth behind
    the wall (negative: in front of it), its four edges by (axis, side)."""

    box: np.ndarray
    depth: float
    edges: dict
    own_box: np.ndarray      # the box by its own points alone, before :func:`align_edges`

    @property
    def corners(self) -> np.ndarray:
        """(4, 2) counter-clockwise."""
        return _corners(self.box)


def _corners(box: np.ndarray) -> np.ndarray:
    (u0, v0), (u1, v1) = box
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])


def find_recesses(plane: Plane, points: np.ndarray, sigma: float, reveals: tuple | None = None) -> list[Recess]:
    """The recessed and protruding rectangles in (N, 3) ``points`` near ``plane`` (a wall's
    candidates, see :func:`wall_candidates`) at noise ``sigma``.

    ``reveals``, (M, 3) points and their (M, 3) normals across the wall (:func:`reveal_candidates`),
    may be the reveals' points: those facing into an opening help to place its edges.
    """
    if len(points) < 4 * CELL_POINTS or not sigma > 0:
        return []
    sides = None
    if reveals is not None and len(reveals[0]):
        sides = (plane.to_2d(reveals[0]), np.column_stack([reveals[1] @ plane.u, reveals[1] @ plane.v]),
                 reveals[0] @ plane.normal - plane.offset)
    flat = plane.to_2d(points)
    residual = points @ plane.normal - plane.offset
    low = flat.min(axis=0)
    extent = np.ptp(flat, axis=0)
    # cells of CELL_POINTS points on average: the candidates' bounding box over-counts empty area
    # (gables, cut corners), which only makes cells fuller
    cell = float(np.sqrt(max(extent[0] * extent[1], 1e-12) * CELL_POINTS / len(points)))
    key = np.floor((flat - low) / cell).astype(np.int64)
    shape = tuple(key.max(axis=0) + 1)
    count = np.zeros(shape)
    np.add.at(count, (key[:, 0], key[:, 1]), 1)
    filled = count >= CELL_POINTS // 2
    cells = int(filled.sum())
    if cells < 4:
        return []
    # region_null's bound lies above Bonferroni's over the cells; its simulation (once per machine,
    # then read from the cache folder) runs only when a region passes this cheaper one
    bonferroni = norm.isf(FALSE_OPENINGS / (2 * cells))
    flagged = np.zeros(shape, dtype=bool)
    for _ in range(TREND_ROUNDS):
        keep = ~flagged[key[:, 0], key[:, 1]]
        trend = _affine(flat[keep], residual[keep])
        offset = residual - _apply(trend, flat)
        total = np.zeros(shape)
        np.add.at(total, (key[:, 0], key[:, 1]), offset)
        with np.errstate(invalid="ignore", divide="ignore"):
            z = np.where(filled, total / np.maximum(count, 1) * np.sqrt(count) / sigma, 0.0)
        now = filled & (np.abs(z) > CELL_Z)
        if np.array_equal(now, flagged):
            break
        flagged = now
    found = []
    for sign in (-1.0, 1.0):
        # grown from the cells beyond CELL_Z through their neighbours beyond GROW_Z: on a sparse
        # wall a pane's cells stand out by little more than CELL_Z, and noise leaves them apart
        regions, number = ndimage.label(filled & (sign * z > GROW_Z))
        boxes = []
        for region in range(1, number + 1):
            mask = regions == region
            seeds = mask & (sign * z > CELL_Z)
            if not seeds.any():
                continue
            rows, cols = np.nonzero(mask)
            if np.ptp(rows) < 1 or np.ptp(cols) < 1:
                continue   # narrower than two cells: its edges cannot be placed
            members = mask[key[:, 0], key[:, 1]]
            pooled = sign * offset[members].mean() * np.sqrt(members.sum()) / sigma
            if pooled >= bonferroni and pooled >= grown_region_bound(cells, FALSE_OPENINGS / 2, CELL_Z, GROW_Z,
                                                                     CELL_POINTS):
                # the edges start from the seeds' box where it spans two cells each way: a path
                # of cells grown through noise may run on past the opening's edge
                seed_rows, seed_cols = np.nonzero(seeds)
                if np.ptp(seed_rows) >= 1 and np.ptp(seed_cols) >= 1:
                    rows, cols = seed_rows, seed_cols
                boxes.append(np.array([[rows.min(), cols.min()], [rows.max() + 1, cols.max() + 1]]))

        def fitted(box: np.ndarray) -> Recess | None:
            inside = np.all((flat >= box[0]) & (flat < box[1]), axis=1)
            return _fitted(box, flat, offset, -sign * abs(offset[inside].mean()), cell, sigma,
                           sides if sign < 0 else None)

        residual_map = ResidualMap(flat, offset, low, cell, total, count, sigma)
        found += _united(fitted, [residual_map.metres(part) for box in _merged(boxes)
                                  for part in split_openings(box, residual_map, sign, fitted)])
    return found


def _united(fitted, boxes: list[np.ndarray]) -> list[Recess]:
    """The recesses ``fitted`` from ``boxes``, those that overlap fitted again from their joint
    box until none do: a row of cells that noise left unflagged parts one opening's cells into
    regions apart, and each region's edges then move out to the same opening's."""
    recesses = [r for r in map(fitted, boxes) if r is not None]
    while True:
        pair = next(((i, j) for i in range(len(recesses)) for j in range(i + 1, len(recesses))
                     if np.all(np.minimum(recesses[i].box[1], recesses[j].box[1]) >
                               np.maximum(recesses[i].box[0], recesses[j].box[0]))), None)
        if pair is None:
            return recesses
        a, b = (recesses.pop(k) for k in sorted(pair, reverse=True))
        joint = fitted(np.array([np.minimum(a.box[0], b.box[0]), np.maximum(a.box[1], b.box[1])]))
        recesses.append(joint if joint is not None else max(a, b, key=lambda r: np.prod(np.ptp(r.box, axis=0))))


def _merged(boxes: list[np.ndarray]) -> list[np.ndarray]:
    """Cell boxes that overlap or touch united: one opening whose cells noise split in two."""
    boxes = list(boxes)
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                if np.all(boxes[i][0] <= boxes[j][1]) and np.all(boxes[j][0] <= boxes[i][1]):
                    boxes[i] = np.array([np.minimum(boxes[i][0], boxes[j][0]), np.maximum(boxes[i][1], boxes[j][1])])
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return boxes


def _affine(flat: np.ndarray, values: np.ndarray) -> np.ndarray:
    design = np.column_stack([np.ones(len(flat)), flat])
    return np.linalg.lstsq(design, values, rcond=None)[0]


def _apply(coefficients: np.ndarray, flat: np.ndarray) -> np.ndarray:
    return coefficients[0] + flat @ coefficients[1:]


def _fitted(box: np.ndarray, flat: np.ndarray, offset: np.ndarray, depth: float, cell: float,
            sigma: float, sides: tuple | None) -> Recess | None:
    """The rectangle ``box`` [[u0, v0], [u1, v1]] with each edge moved to its best step position
    and the depth (positive behind) from the points inside, or None when it collapses."""
    box = box.astype(np.float64).copy()
    edges = {}
    for _ in range(EDGE_ROUNDS):
        # each edge sees the points within reach of where it stands: one that started a cell off
        # sees part of its evidence only, so the rounds go on until the box settles
        start = box.copy()
        # the points an edge can reach in this round: within two moves of 1.5 cells of the box
        near = np.flatnonzero(np.all((flat > box[0] - 3 * cell) & (flat < box[1] + 3 * cell), axis=1))
        for axis in (0, 1):
            for side in (0, 1):
                edges[axis, side] = _edge(box, flat[near], offset[near], depth, axis, side, cell, sigma, sides)
                box[side, axis] = edges[axis, side].position
            if box[1, axis] - box[0, axis] < cell:
                return None
        # the depth from the points clear of the blurred edges; a box still growing from a few
        # seed cells may have too few of them yet, and keeps its depth for the next round
        inside = near[np.all((flat[near] > box[0] + 2 * sigma) & (flat[near] < box[1] - 2 * sigma), axis=1)]
        if len(inside) >= CELL_POINTS:
            depth = -float(offset[inside].mean())
        if np.abs(box - start).max() < sigma / 8:
            break
    # the settled box's pane must stand out of the wall as a flagged cell does
    if len(inside) < CELL_POINTS or abs(depth) * np.sqrt(len(inside)) / sigma < CELL_Z:
        return None
    for edge in edges.values():
        edge.depth = depth
    return Recess(box, depth, edges, box.copy())


def _edge(box: np.ndarray, flat: np.ndarray, offset: np.ndarray, depth: float, axis: int, side: int,
          cell: float, sigma: float, sides: tuple | None) -> Edge:
    """One edge of ``box`` (``axis`` 0: u, 1: v; ``side`` 0: low end) placed by least squares.

    Points within 1.5 cells of the edge (and away from the corners along it) lie on the wall
    (expected offset 0) or on the pane (expected -depth); the noise moves them across the edge as
    much as off the plane (it is isotropic), so the expected offset across the edge is the step
    blurred by a Gaussian of ``sigma`` (:meth:`Edge.cost`).
    """
    along = 1 - axis
    reach = 1.5 * cell
    middle = (box[0, axis] + box[1, axis]) / 2
    start, end = box[0, along] + cell / 2, box[1, along] - cell / 2
    position = box[side, axis]
    lo, hi = (position - reach, min(position + reach, middle)) if side == 0 else \
        (max(position - reach, middle), position + reach)
    near = (flat[:, along] > start) & (flat[:, along] < end) & (flat[:, axis] > lo) & (flat[:, axis] < hi)
    edge = Edge(flat[near, axis], offset[near], depth, 1.0 if side == 0 else -1.0, sigma, position)
    if sides is not None:
        # the reveal's points: facing into the opening, between the wall and the pane
        where, facing, height = sides
        span = (where[:, along] > start) & (where[:, along] < end)
        alike = span & (facing[:, axis] * edge.inward >= FACING)
        on = alike & (np.abs(where[:, axis] - position) < reach)
        between = on & (height > -depth - 3 * sigma) & (height < 3 * sigma)
        front = (height >= 3 * sigma) & (height < 6 * sigma)
        # a surface whose noise tail reaches the reveal's points: within 3 sigma of their window
        spread = alike & front & (np.abs(where[:, axis] - position) < reach + 3 * sigma)
        if np.sum(spread) > REVEAL_SPILL * between.sum():
            # a reveal ends at the wall: a surface facing its way runs on in front of it (a
            # balcony's slab under a door's sill, its parapet beside the door), and its noise
            # tail mixes with the reveal
            edge.front = _level(where[alike & front, axis], position, reach + 3 * sigma, sigma)
            edge.share = reveal_share(height[between], depth, sigma)
            # its underside faces the other way, outside the top by the surface's thickness
            underside = span & (facing[:, axis] * edge.inward <= -FACING) & front
            edge.under = _level(where[underside, axis], edge.front - edge.inward * reach, reach, sigma, CELL_POINTS)
        edge.reveal = where[between, axis]
        # the window ends at the wall's outline (a door's sill near the wall's foot): no reveal
        # points lie beyond it, and a window over it would take that for their blurred end
        window = (max(lo, float(flat[:, axis].min())), min(hi, float(flat[:, axis].max())))
        edge.ends, edge.window = _crossing_ends(box, sides, depth, axis, side, *window, reach, sigma), window
    if near.sum() >= CELL_POINTS:
        edge.position = best_trial(edge.cost, np.arange(position - reach, position + reach + sigma / 16, sigma / 8))
    return edge


def _crossing_ends(box: np.ndarray, sides: tuple, depth: float, axis: int, side: int, lo: float, hi: float,
                   reach: float, sigma: float) -> np.ndarray | None:
    """The across coordinates (between ``lo`` and ``hi``: this edge's half) of the points of the two
    reveals that run across ``axis`` up to this edge: facing into the opening along the other axis,
    within ``reach`` of their own edge, between the wall and the pane. None where a surface facing
    like one of them runs on in front of the wall (a balcony's slab under a door): its points
    there run on past this edge."""
    where, facing, height = sides
    along = 1 - axis
    between = (height > -depth - 3 * sigma) & (height < 3 * sigma)
    front = (height >= 3 * sigma) & (height < 6 * sigma)
    span = (where[:, axis] > lo) & (where[:, axis] < hi)
    ends = []
    for end, inward in ((0, 1.0), (1, -1.0)):
        alike = span & (facing[:, along] * inward >= FACING) & (np.abs(where[:, along] - box[end, along]) < reach)
        if np.sum(alike & front) > REVEAL_SPILL * np.sum(alike & between):
            return None
        ends.append(where[alike & between, axis])
    return np.concatenate(ends)


def _level(across: np.ndarray, position: float, reach: float, sigma: float, least: int = 1) -> float | None:
    """Where a surface meets the wall, from its points' ``across`` coordinates within two
    ``reach`` of ``position``: their mean within 3 sigma of their median (a window centred on the
    edge instead would cut the surface's scatter on one side and move it towards the edge); None
    where fewer than ``least`` are near."""
    near = across[np.abs(across - position) < 2 * reach]
    if len(near) < least:
        return None
    middle = float(np.median(near))
    kept = near[np.abs(near - middle) < 3 * sigma]
    return float(kept.mean()) if len(kept) else middle   # an even few further apart than 6 sigma


def reveal_share(height: np.ndarray, depth: float, sigma: float) -> np.ndarray:
    """The prior probability that a point at ``height`` off the wall (negative: behind it) is a
    reveal's, running ``depth`` behind the wall, rather than the noise tail of a surface facing
    the same way that runs on in front of the wall (far beyond sigma), both scanned alike per
    area: the two surfaces' spans blurred by the noise."""
    reveal = ndtr((height + depth) / sigma) - ndtr(height / sigma)
    surface = ndtr(height / sigma)
    return np.clip(reveal / np.maximum(reveal + surface, np.finfo(float).tiny), 1e-6, 1 - 1e-6)


def best_trial(cost, trials: np.ndarray) -> float:
    """The minimum of ``cost`` over the evenly spaced ``trials``, refined by a parabola."""
    return _refined(cost(trials), trials)


def _refined(values: np.ndarray, trials: np.ndarray) -> float:
    """The minimum of ``values`` at the evenly spaced ``trials``, refined by a parabola."""
    best = int(np.argmin(values))
    position = float(trials[best])
    if 0 < best < len(trials) - 1:
        left, mid, right = values[best - 1:best + 2]
        curvature = left - 2 * mid + right
        if curvature > 0:
            position += 0.5 * (left - right) / curvature * float(trials[1] - trials[0])
    return position


def align_edges(walls: list[tuple[Plane, list[Recess]]], sigma: float) -> int:
    """Edges of openings that line up are placed together; the number of edges moved.

    Facades repeat their openings: a storey's windows share sill and head heights on every wall,
    and windows above one another share their sides (the thesis leaves such repetitions to future
    work, 5.8.1). Edges of one kind (bottom, top; left and right within a wall) whose positions
    chain within 4 sigma, of openings whose sizes across them chain within ``SIZE_Z`` standard
    errors (and 4 sigma), are one candidate line; the joint least-squares position (the sum of their
    sum-of-squares curves) replaces their own when the likelihood ratio test accepts it: the rise
    of the sum of squares over each edge at its own best, in units of sigma squared, is a chi
    square with one degree of freedom per extra edge, tested at ``ALIGN_LEVEL``. Each edge must
    agree with the line on its own as well (:func:`_agreeing`): a sum over many edges that agree
    hides one whose points put it well off the line (a door's head chained to a storey's windows).
    """
    moved = 0
    kinds: dict[tuple, list] = {}
    for number, (plane, recesses) in enumerate(walls):
        for recess in recesses:
            for (axis, side), edge in recess.edges.items():
                if axis == 1:   # sill or head: the wall's v runs up it (u is horizontal), heights compare across walls
                    to_local = (lambda z, p=plane: (z - p.origin[2]) / p.v[2])
                    world = plane.origin[2] + edge.position * plane.v[2]
                    key = (axis, side)
                else:
                    to_local, world, key = (lambda x: x), edge.position, (axis, side, number)
                kinds.setdefault(key, []).append((world, to_local, edge, recess, axis, side))
    for members in kinds.values():
        axis = members[0][4]
        for alike in _chains(members, lambda m: np.ptp(m[3].box[:, axis]),
                             lambda a, b: _type_gap(a[3], b[3], axis, sigma)):
            for line in _chains(alike, lambda m: m[0], lambda *_: 4 * sigma):
                moved += _joint(line, sigma)
    everything = [recess for _, recesses in walls for recess in recesses]
    # a type's openings agree in both sizes: a door as wide as the windows is not of their type
    for tall in _chains(everything, lambda r: np.ptp(r.box[:, 1]), lambda a, b: _type_gap(a, b, 1, sigma)):
        for recesses in _chains(tall, lambda r: np.ptp(r.box[:, 0]), lambda a, b: _type_gap(a, b, 0, sigma)):
            moved += _common_width(recesses, sigma)
    return moved


def _type_gap(a: Recess, b: Recess, axis: int, sigma: float) -> float:
    """How far the sizes along ``axis`` of two openings of one type may differ: ``SIZE_Z`` standard
    errors of the difference, at most 4 sigma (a door 2.1 m high is no window 1.5 m high, though a
    storey's heights may chain both within 4 sigma)."""
    errors = [edge.standard_error() for recess in (a, b) for edge in (recess.edges[axis, 0], recess.edges[axis, 1])]
    return float(min(4 * sigma, SIZE_Z * np.sqrt(np.sum(np.square(errors)))))


def _chains(items: list, value, gap) -> list[list]:
    """``items`` sorted by ``value`` and cut where consecutive values differ by more than
    ``gap(previous, item)``."""
    items = sorted(items, key=value)
    chains = []
    for item in items:
        if chains and value(item) - value(chains[-1][-1]) <= gap(chains[-1][-1], item):
            chains[-1].append(item)
        else:
            chains.append([item])
    return chains


def _agreeing(fit, members: list) -> tuple[list, float | int | None]:
    """The ``members`` that agree with one common fit, and that fit; ([], None) where none do.

    ``fit(members)`` gives the common fit and each member's rise of its sum of squares there over
    its own best, in units of sigma squared (a chi square with one degree of freedom where the
    member shares the fit). The member rising most goes while its rise is beyond the bound for
    the largest of that many (Bonferroni at ``ALIGN_LEVEL``), and the fit is made again without
    it; the rest are placed together where the likelihood ratio test on their summed rise accepts
    it. The sum alone would let one member whose own points disagree ride on many that agree.
    """
    members = list(members)
    while len(members) >= 2:
        common, rises = fit(members)
        worst = int(np.argmax(rises))
        if rises[worst] > chi2.isf(ALIGN_LEVEL / len(members), 1):
            del members[worst]
            continue
        if float(np.sum(rises)) > chi2.isf(ALIGN_LEVEL, len(members) - 1):
            break
        return members, common
    return [], None


def _common_width(recesses: list[Recess], sigma: float) -> int:
    """One width for openings of one type, each keeping its centre (where the lines of its sides
    put it: a width chosen with the centre free would undo them), by the same tests as
    :func:`_joint`; the number of edges moved."""
    if len(recesses) < 2:
        return 0
    step = sigma / 8
    widths = [np.ptp(r.box[:, 0]) for r in recesses]
    trials = np.arange(min(widths) - 2 * sigma, max(widths) + 2 * sigma + step / 2, step)
    centres = np.array([r.box[:, 0].mean() for r in recesses])
    curves = np.array([r.edges[0, 0].cost(c - trials / 2) + r.edges[0, 1].cost(c + trials / 2)
                       for r, c in zip(recesses, centres)])
    own = np.array([float(r.edges[0, 0].cost(r.box[:1, 0])[0] + r.edges[0, 1].cost(r.box[1:, 0])[0])
                    for r in recesses])

    def fit(members: list) -> tuple[int, np.ndarray]:
        chosen = int(np.argmin(curves[members].sum(axis=0)))
        return chosen, (curves[members, chosen] - own[members]) / sigma ** 2

    members, _ = _agreeing(fit, list(range(len(recesses))))
    if not members:
        return 0
    width = _refined(curves[members].sum(axis=0), trials)
    for k in members:
        recess = recesses[k]
        recess.box[:, 0] = centres[k] - width / 2, centres[k] + width / 2
        recess.edges[0, 0].position, recess.edges[0, 1].position = recess.box[:, 0]
    return 2 * len(members)


def _joint(members: list, sigma: float) -> int:
    """One position for the edges of a candidate line where the tests accept it (those that
    disagree with it tried again as lines of their own); edges moved."""
    if len(members) < 2:
        return 0
    reach = 4 * sigma
    trials = np.arange(members[0][0] - reach, members[-1][0] + reach + sigma / 16, sigma / 8)
    own = [float(edge.cost(np.array([edge.position]))[0]) for _, _, edge, _, _, _ in members]

    def fit(chosen: list) -> tuple[float, np.ndarray]:
        common = best_trial(lambda world: sum(members[k][2].cost(members[k][1](world)) for k in chosen), trials)
        rises = [float(members[k][2].cost(members[k][1](np.array([common])))[0]) - own[k] for k in chosen]
        return common, np.array(rises) / sigma ** 2

    agreeing, common = _agreeing(fit, list(range(len(members))))
    if not agreeing:
        return 0
    for k in agreeing:
        _, to_local, edge, recess, axis, side = members[k]
        edge.position = float(to_local(np.array([common]))[0])
        recess.box[side, axis] = edge.position
    # those left out may line up among themselves (another storey's head chained in by the gap)
    rest = [m for k, m in enumerate(members) if k not in agreeing]
    return len(agreeing) + sum(_joint(line, sigma) for line in _chains(rest, lambda m: m[0], lambda *_: 4 * sigma))


@dataclass
class Openings:
    """The model with its openings cut in, and how many were found, modeled and skipped."""

    mesh: PolygonMesh
    found: int = 0
    modeled: int = 0
    skipped: int = 0       # found but not modeled: protruding, too near the wall's outline, overlapping
    aligned_edges: int = 0    # edges placed together with others in line (:func:`align_edges`)

    def report(self) -> dict:
        return {"found": self.found, "modeled": self.modeled, "skipped": self.skipped,
                "aligned_edges": self.aligned_edges}


def mesh_walls(mesh: PolygonMesh, facing_of=None) -> list[tuple[str, list, Plane, np.ndarray]]:
    """(name, faces, plane, corners) of each wall object ``polygon_i`` of a welded ``mesh``, walls
    only (roof windows sit flush with or above their roof). The plane is that of the wall's welded
    corners (welding averages them off the snapped plane by a little), so that holes cut into it lie
    as flat as the wall's own corners; it faces the way ``facing_of(name)`` says, else the way the
    wall's first face does."""
    walls = []
    for name in dict.fromkeys(mesh.objects):
        if not name.startswith("polygon_"):
            continue
        own = [f for f, o in zip(mesh.faces, mesh.objects) if o == name]
        facing = newell_normal(mesh.vertices[own[0]]) if facing_of is None else facing_of(name)
        if abs(facing[2]) > ROOF_SINE:
            continue
        corners = mesh.vertices[np.unique(np.concatenate(own))]
        normal, offset = fit_plane(corners)
        walls.append((name, own, Plane(normal, offset) if normal @ facing > 0 else Plane(-normal, -offset), corners))
    return walls


def model_openings(mesh: PolygonMesh, soup: Soup, points: np.ndarray, normals: np.ndarray | None,
                   sigma: float, band: float, rim: float) -> Openings:
    """``mesh`` (closed, welded; its objects ``polygon_i`` are ``soup``'s polygons) with the
    recessed openings of its walls modeled: a hole in the wall, four reveals and the pane.

    ``sigma`` is the points' noise, ``band`` how far from a wall a pane's points may lie (the
    RANSAC band: a deeper pane is a segment of its own), ``rim`` the narrowest wall left round an
    opening (an opening nearer the outline is skipped: cutting it would split the wall's edge).
    """
    # a noise-free scan still places points no finer than its spacing allows: without a floor the
    # edge search would step by a vanishing sigma
    sigma = max(sigma, NOISE_FLOOR * rim)
    walls = []
    facings = soup.normals()
    for name, own, plane, wall in mesh_walls(mesh, lambda name: facings[int(name.split("_")[1])]):
        outline = shapely.union_all([shapely.Polygon(plane.to_2d(mesh.vertices[f])) for f in own])
        candidates = wall_candidates(plane, outline, points, normals, sigma, band)
        reveals = None
        if normals is not None:
            across = reveal_candidates(plane, outline, points, normals, sigma, band)
            reveals = (points[across], normals[across])
        walls.append((name, plane, outline, wall, find_recesses(plane, points[candidates], sigma, reveals)))
    aligned = align_edges([(plane, recesses) for _, plane, _, _, recesses in walls], sigma)
    result = Openings(mesh, found=sum(len(w[-1]) for w in walls), aligned_edges=aligned)
    vertices = mesh.vertices
    faces, groups, objects = list(mesh.faces), list(mesh.groups), list(mesh.objects)
    for name, plane, outline, wall, recesses in walls:
        bottom = float(wall[:, 2].min())
        inner = outline.buffer(-rim)
        # per opening, its boxes to try: the aligned one, then that of its own points (edges run in
        # line with another hole's may not triangulate cleanly), each clear of the wall's outline
        choices = [[c for c in (r.corners, _corners(r.own_box)) if inner.contains(shapely.Polygon(c))]
                   if r.depth > 0 else [] for r in recesses]
        todo = [(choice, r.depth) for choice, r in zip(choices, recesses) if choice]
        result.skipped += len(recesses) - len(todo)   # standing out of the wall, or too near its outline
        model = (vertices, faces, groups, objects)
        # all at once (one triangulation of the wall), the own boxes at once, else one by one
        for boxes in ([(c[0], d) for c, d in todo], [(c[-1], d) for c, d in todo]):
            cut = _with_openings(model, name, plane, boxes, bottom, result.modeled) if boxes else None
            if cut is not None:
                model, added = cut, len(boxes)
                break
        else:
            added = 0
            for choice, depth in todo:
                for corners in choice:
                    cut = _with_openings(model, name, plane, [(corners, depth)], bottom, result.modeled + added)
                    if cut is not None:
                        model, added = cut, added + 1
                        break
        vertices, faces, groups, objects = model
        result.modeled += added
        result.skipped += len(todo) - added          # overlapping another opening, or not cut cleanly
    if result.modeled:
        result.mesh = PolygonMesh(vertices, faces, groups, objects)
    return result


def _with_openings(model: tuple, name: str, plane: Plane, openings: list[tuple[np.ndarray, float]], bottom: float,
                   number: int) -> tuple | None:
    """(vertices, faces, groups, objects) with ``openings`` (corners in ``plane``'s frame, depth)
    cut into the wall object ``name``: holes, four reveals each, panes; None unless the result is
    closed by index with proper faces.

    Like ``snap.close._open_face_under`` (a chimney's loop cut into the face under it), but with
    the wall known and all its holes in one triangulation.
    """
    vertices = model[0]
    loops = []
    for corners, depth in openings:
        rim_3d = plane.to_3d(corners)
        loops.append(np.arange(len(vertices), len(vertices) + 4))
        vertices = np.concatenate([vertices, rim_3d, rim_3d - depth * plane.normal])
    cut = with_holes((vertices, *model[1:]), name, plane, loops)
    if cut is None:
        return None
    vertices, faces, groups, objects = cut
    for offset, loop in enumerate(loops):
        heights = vertices[loop, 2]
        label = "door" if heights.min() - bottom <= DOOR_BAND * np.ptp(heights) else "window"
        ring = loop[::-1]        # the wall runs round the hole this way
        for j in range(4):
            a, b = ring[j], ring[(j + 1) % 4]
            faces.append(np.array([b, a, a + 4, b + 4]))
            groups.append("wall")
            objects.append(f"reveal_{number + offset}_{j}")
        faces.append(loop + 4)
        groups.append(label)
        objects.append(f"{label}_{number + offset}")
    if not closed_by_index(PolygonMesh(vertices, faces, groups, objects)):
        return None
    return vertices, faces, groups, objects


def with_holes(model: tuple, name: str, plane: Plane, loops: list[np.ndarray]) -> tuple | None:
    """(vertices, faces, groups, objects) with the wall object ``name`` triangulated again round
    its own rings and the new hole ``loops`` (vertex indices on ``plane``, either way round); None
    where a loop leaves the wall, crosses another or the pieces are not proper faces. Whatever
    fills the loops is the caller's to add.
    """
    vertices, faces, groups, objects = model
    own = [f for f, o in zip(faces, objects) if o == name]
    rings = boundary_loops(PolygonMesh(vertices, own))     # each as the wall runs it
    exterior = max(rings, key=lambda r: abs(signed_area(plane.to_2d(vertices[r]))))
    region = shapely.Polygon(plane.to_2d(vertices[exterior]),
                             [plane.to_2d(vertices[r]) for r in rings if r is not exterior])
    if signed_area(plane.to_2d(vertices[exterior])) <= 0 or not region.is_valid:
        return None
    holes, taken = [], shapely.Polygon()
    for loop in loops:
        # the wall runs round a hole clockwise
        loop = loop if signed_area(plane.to_2d(vertices[loop])) < 0 else loop[::-1]
        hole = shapely.Polygon(plane.to_2d(vertices[loop]))
        if not hole.is_valid or not region.contains_properly(hole) or hole.intersects(taken):
            return None
        taken = taken.union(hole)
        holes.append(loop)
    ids = np.concatenate([exterior, *[r for r in rings if r is not exterior], *holes])
    ends = np.cumsum([len(exterior), *[len(r) for r in rings if r is not exterior], *map(len, holes)]).tolist()
    flat = plane.to_2d(vertices)
    pieces = []
    for piece in convex_pieces(flat[ids], ends):
        # ear clipping between hole edges in line (aligned sills) leaves zero-length sides and
        # zero-area slivers: the sides go, the slivers go, what is left must be proper faces
        ring = np.asarray(drop_cyclic_repeats(ids[piece].tolist()), dtype=np.int64)
        area = signed_area(flat[ring]) if len(ring) >= 3 else 0.0
        if area != 0:
            pieces.append(ring if area > 0 else ring[::-1])
    if any(len(set(p.tolist())) < len(p) for p in pieces):
        return None
    keep = [k for k, o in enumerate(objects) if o != name]
    group = groups[objects.index(name)]
    return (vertices, [faces[k] for k in keep] + pieces, [groups[k] for k in keep] + [group] * len(pieces),
            [objects[k] for k in keep] + [name] * len(pieces))


def wall_candidates(plane: Plane, outline: shapely.Geometry, points: np.ndarray, normals: np.ndarray | None,
                    sigma: float, band: float) -> np.ndarray:
    """Indices of the points that may be the wall's or a pane's in it: within ``band`` of the
    plane, facing its way, over the wall's outline. Without normals the outline is taken less
    3 sigma: the neighbouring walls' points scatter that far across the corner lines (with them,
    their normals tell those points apart, and a door's sill near the wall's foot keeps the wall
    points below it)."""
    residual = points @ plane.normal - plane.offset
    near = np.abs(residual) <= band
    if normals is not None:
        near &= normals @ plane.normal >= FACING
    return _over(outline if normals is not None else outline.buffer(-3 * sigma), plane, points, np.flatnonzero(near))


def reveal_candidates(plane: Plane, outline: shapely.Geometry, points: np.ndarray, normals: np.ndarray,
                      sigma: float, band: float) -> np.ndarray:
    """Indices of the points that may be an opening's reveals: behind the wall within ``band``,
    facing across it, over its outline; and those up to 6 sigma in front, which tell a surface
    running on in front of the wall from a reveal (:func:`_edge`)."""
    residual = points @ plane.normal - plane.offset
    across = (residual >= -band) & (residual < 6 * sigma) & (np.abs(normals @ plane.normal) <= np.sqrt(1 - FACING ** 2))
    return _over(outline, plane, points, np.flatnonzero(across))


def _over(region: shapely.Geometry, plane: Plane, points: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The ``index`` entries whose points lie over ``region`` of ``plane``."""
    if region.is_empty:
        return index[:0]
    flat = plane.to_2d(points[index])
    return index[shapely.contains_xy(region, flat[:, 0], flat[:, 1])]

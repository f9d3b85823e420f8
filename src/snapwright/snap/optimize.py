"""Snapping optimization (thesis section 5.5.2): Gauss-Newton over rigid polygon motions and 2D vertices.

Unknowns per polygon i: an instantaneous motion (c_i, cbar_i), under which a point x of the
polygon's frame moves by cbar_i + c_i x (x - o_i), o_i the frame's origin; per vertex: a 2D
displacement in its polygon's frame.
Energy (squared residuals, distances in units of ``length_unit``):

    lambda_snap E_snap    matched vertex-vertex / vertex-edge / vertex-face distances
  + lambda_ref  E_ref     vertices' distances to their polygon's initial (fitted) plane, or (given a
                          PointReference) the plane's distances to it at the segment's points
  + lambda_perp (E_perp1 + E_perp2)   normals of adjacent polygons, and successive edges, that are
                          within 20 degrees of a right angle pushed to exactly 90 degrees
  + lambda_cur  E_cur     each vertex held near an anchor (where a search round began, or where
                          the step starts: then only a damping)

Each iteration solves the linearized problem with a sparse solver and moves every frame by the
helical motion of (c, cbar) (Pottmann et al. 2006), so frames stay orthonormal: a polygon is
planar at every step.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve
from threadpoolctl import ThreadpoolController

from snapwright.geometry import plane_frame
from snapwright.snap.search import Matches
from snapwright.snap.soup import Soup, cross


# Up to this many unknowns the normal equations are solved as dense matrices.
DENSE_UNKNOWNS = 600
# Given a PointReference, E_perp1 also squares a wall with a well-determined neighbour where their
# angle lies within this many standard deviations of their normals' tilts off a right angle (never
# wider than the thesis' window).
RIGHT_ANGLE_SIGMAS = 3.0


@dataclass(frozen=True)
class Weights:
    snap: float = 1.0
    ref: float = 0.5
    perp: float = 0.01
    cur: float = 0.1
    right_angle_window_degrees: float = 20.0


class _System:
    """Rows of the linearized least-squares problem J delta + r."""

    def __init__(self, soup: Soup, positions: np.ndarray) -> None:
        self.soup = soup
        self.positions = positions
        self.vertex_column0 = 6 * soup.polygon_count
        self.unknowns = self.vertex_column0 + 2 * soup.vertex_count
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []
        self.residuals: list[np.ndarray] = []
        self.row_count = 0
        # point terms by rows per term (m): each group costs one evaluation, however many terms
        self.points: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}

    def new_rows(self, residuals: np.ndarray) -> np.ndarray:
        """Register (B, m) residuals; returns their (B, m) row numbers."""
        residuals = np.asarray(residuals, dtype=np.float64)
        rows = self.row_count + np.arange(residuals.size).reshape(residuals.shape)
        self.row_count += residuals.size
        self.residuals.append(residuals.ravel())
        return rows

    def entries(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray) -> None:
        rows, cols, vals = np.broadcast_arrays(rows, cols, vals)
        self.rows.append(rows.ravel())
        self.cols.append(cols.ravel())
        self.vals.append(vals.ravel())

    def point(self, rows: np.ndarray, matrix: np.ndarray, vertices: np.ndarray) -> None:
        """Add ``matrix`` (B, m, 3) times the Jacobian of the positions of ``vertices`` (B,)."""
        self.points.setdefault(matrix.shape[1], []).append((rows, matrix, vertices))

    def _add_points(self) -> None:
        for group in self.points.values():
            self._point(*(np.concatenate(parts) for parts in zip(*group)))
        self.points = {}

    def _point(self, rows: np.ndarray, matrix: np.ndarray, vertices: np.ndarray) -> None:
        soup = self.soup
        polygon = soup.polygon[vertices]
        # the motion of polygon i turns about its own origin o_i: lever arms stay short even in
        # georeferenced coordinates, which keeps the linearization close to the rigid update
        x = self.positions[vertices] - soup.origins[polygon]
        # d(c x x)/dc = -[x]_x, and a row m times -[x]_x is x x m
        by_c = cross(x[:, None, :], matrix)
        vertex_column = self.vertex_column0 + 2 * vertices[:, None]
        # one block of 8 columns per row: c, cbar, the vertex's two frame coordinates
        columns = np.concatenate([6 * polygon[:, None] + np.arange(6), vertex_column, vertex_column + 1], axis=1)
        values = np.concatenate([by_c, matrix, np.einsum("bmk,bk->bm", matrix, soup.axes1[polygon])[..., None],
                                 np.einsum("bmk,bk->bm", matrix, soup.axes2[polygon])[..., None]], axis=2)
        self.entries(rows[..., None], columns[:, None, :], values)

    def solve(self, free: np.ndarray | None = None, damping: float = 1e-9) -> np.ndarray:
        """The least-squares step; ``free`` (unknowns,) bool solves for those only (others stay 0)."""
        self._add_points()
        delta = np.zeros(self.unknowns)
        if not self.rows:
            return delta
        rows, cols, vals = np.concatenate(self.rows), np.concatenate(self.cols), np.concatenate(self.vals)
        columns = np.arange(self.unknowns) if free is None else np.flatnonzero(free)
        if not len(columns):
            return delta
        if free is not None:
            # renumber the free unknowns before assembly: slicing a wide sparse matrix costs more
            number = np.full(self.unknowns, -1)
            number[columns] = np.arange(len(columns))
            cols = number[cols]
            keep = cols >= 0
            rows, cols, vals = rows[keep], cols[keep], vals[keep]
        residual = np.concatenate(self.residuals)
        if len(columns) <= DENSE_UNKNOWNS:
            # a re-snap's neighbourhood or a single building: dense algebra costs less than
            # building the sparse matrices
            jacobian = np.bincount(rows * len(columns) + cols, weights=vals,
                                   minlength=self.row_count * len(columns)).reshape(self.row_count, len(columns))
            # BLAS threads cost more to wake than matrices this small take, far more on a busy machine
            with _blas().limit(limits=1, user_api="blas"):
                normal = jacobian.T @ jacobian
                normal[np.diag_indices_from(normal)] += _damping(normal.diagonal(), damping)
                delta[columns] = -np.linalg.solve(normal, jacobian.T @ residual)
            return delta
        jacobian = sp.csr_matrix((vals, (rows, cols)), shape=(self.row_count, len(columns)))
        normal = (jacobian.T @ jacobian).tocsc()
        normal = normal + sp.diags(_damping(normal.diagonal(), damping))
        delta[columns] = -spsolve(normal, jacobian.T @ residual)
        return delta


@functools.cache
def _blas() -> ThreadpoolController:
    return ThreadpoolController()


def _damping(diagonal: np.ndarray, damping: float) -> np.ndarray:
    """Levenberg damping added to the normal equations' diagonal: the rotation of a polygon about
    its own normal, undone by its 2D coordinates, is a null direction of the energy."""
    return damping * max(diagonal.max(), 1e-300) + damping * diagonal + 1e-300


@dataclass(frozen=True)
class PointReference:
    """E_ref measured at a polygon's points rather than at its vertices: the squared distances
    between the polygon's plane and its reference plane at the points of its segment.

    Its minimum is the same reference plane, but its stiffness is the plane fit's own information
    (the points' count and spread, the inverse of the fit's covariance up to the noise), so where
    more planes meet than can pass through one point, the closure moves the less certain planes.
    Only the moment matrix of the points is kept, as four rows: F with F^T F = sum [p; 1][p; 1]^T.
    """
    polygons: np.ndarray   # (Q,) the polygons held this way (the others by their vertices)
    centres: np.ndarray    # (Q, 3) their points' mean, about which the moments are taken
    factors: np.ndarray    # (Q, 4, 4) F, each point weighing (held vertices) / (their points)
    tilts: np.ndarray      # (Q,) radians: the standard deviation of the points' plane's normal
                           # towards its least certain in-plane direction (sigma / sqrt(least
                           # in-plane scatter), sigma the points' robust spread off the plane)

    @classmethod
    def of(cls, soup: Soup, points: np.ndarray, point_segments: np.ndarray) -> "PointReference | None":
        """The point reference of every polygon with a reference plane and >= 3 points of its
        segment. Each point weighs as much as (held vertices) / (their points): E_ref keeps
        the total weight it has at the vertices, shared among the planes by their evidence."""
        candidates = [i for i in range(soup.polygon_count)
                      if soup.segments[i] >= 0 and np.isfinite(soup.reference[i, 0])]
        order = np.argsort(point_segments, kind="stable")
        bounds = np.searchsorted(point_segments[order], [soup.segments[candidates], soup.segments[candidates] + 1])
        polygons, centres, moments, tilts = [], [], [], []
        for i, start, end in zip(candidates, *bounds):
            if end - start < 3:
                continue
            own = points[order[start:end]]
            centre = own.mean(axis=0)
            local = own - centre
            moment = np.zeros((4, 4))
            moment[:3, :3], moment[3, 3] = local.T @ local, len(own)
            polygons.append(i)
            centres.append(centre)
            moments.append(moment)
            tilts.append(_tilt(local, soup.reference[i, :3]))
        if not polygons:
            return None
        polygons = np.array(polygons)
        moments = np.array(moments)
        scale = np.isin(soup.polygon, polygons).sum() / moments[:, 3, 3].sum()
        values, vectors = np.linalg.eigh(moments * scale)
        factors = np.sqrt(np.maximum(values, 0))[..., None] * np.swapaxes(vectors, 1, 2)
        return cls(polygons, np.array(centres), factors, np.array(tilts))


def _tilt(local: np.ndarray, normal: np.ndarray) -> float:
    """The standard deviation (radians) of the normal of a plane fitted to points ``local`` (about
    their mean) towards its least certain in-plane direction: sigma^2 S^-1 for in-plane scatter S,
    sigma the robust spread (1.4826 x median absolute deviation) of their heights along ``normal``."""
    height = local @ normal
    sigma = 1.4826 * float(np.median(np.abs(height - np.median(height))))
    frame = np.column_stack(plane_frame(normal))
    least = float(np.linalg.eigvalsh(frame.T @ (local.T @ local) @ frame)[0])
    return sigma / np.sqrt(least) if least > 0 else np.pi / 2


def gauss_newton_step(soup: Soup, matches: Matches, weights: Weights, length_unit: float,
                      frozen: np.ndarray | None = None, anchor: np.ndarray | None = None,
                      point_reference: PointReference | None = None) -> float:
    """One linearize-solve-update step; returns the largest vertex displacement.

    ``anchor`` (V, 3) are the positions E_cur holds the vertices near (default: where they are
    now, which makes E_cur a damping of this step only). ``point_reference`` measures E_ref of
    its polygons at their points (:class:`PointReference`) instead of at their vertices.

    ``frozen`` (P,) bool keeps those polygons and their vertices where they are (a local re-snap).
    """
    positions = soup.positions()
    system = _System(soup, positions)
    normals = soup.normals()
    if frozen is not None and np.any(frozen):
        # terms among frozen elements only are constants: leave them out
        moving = ~frozen[soup.polygon]
        matches = Matches(matches.vv[moving[matches.vv].any(axis=1)],
                          matches.ve[moving[matches.ve[:, 0]] | moving[matches.ve[:, 1]]],
                          matches.vf[moving[matches.vf[:, 0]] | ~frozen[matches.vf[:, 1]]], matches.ee)
    else:
        moving = np.ones(soup.vertex_count, dtype=bool)
    scale = 1.0 / length_unit
    s_snap, s_ref, s_perp, s_cur = (np.sqrt(w) for w in (weights.snap, weights.ref, weights.perp, weights.cur))

    if len(matches.vv):
        a, b = matches.vv[:, 0], matches.vv[:, 1]
        rows = system.new_rows(s_snap * scale * (positions[a] - positions[b]))
        eye = np.broadcast_to(np.eye(3), (len(a), 3, 3)) * (s_snap * scale)
        system.point(rows, eye, a)
        system.point(rows, -eye, b)

    if len(matches.ve):
        v, e = matches.ve[:, 0], matches.ve[:, 1]
        start, end = positions[e], positions[soup.succ[e]]
        along = end - start
        length2 = np.maximum(np.einsum("ij,ij->i", along, along), 1e-300)
        t = np.clip(np.einsum("ij,ij->i", positions[v] - start, along) / length2, 0, 1)
        direction = along / np.sqrt(length2)[:, None]
        project = (np.eye(3) - direction[:, :, None] * direction[:, None, :]) * (s_snap * scale)
        gap = positions[v] - (1 - t)[:, None] * start - t[:, None] * end
        rows = system.new_rows(np.einsum("bij,bj->bi", project, gap))
        system.point(rows, project, v)
        system.point(rows, -(1 - t)[:, None, None] * project, e)
        system.point(rows, -t[:, None, None] * project, soup.succ[e])

    if len(matches.vf):
        v, face = matches.vf[:, 0], matches.vf[:, 1]
        n = normals[face]
        w = s_snap * scale
        rows = system.new_rows((w * (np.einsum("ij,ij->i", n, positions[v] - soup.origins[face])))[:, None])
        system.point(rows, w * n[:, None, :], v)
        system.entries(rows, 6 * face[:, None] + np.arange(3), w * cross(n, positions[v] - soup.origins[face]))
        system.entries(rows, 6 * face[:, None] + 3 + np.arange(3), -w * n)

    by_vertices = np.isfinite(soup.reference[:, 0])
    if point_reference is not None:
        by_vertices[point_reference.polygons] = False
        _point_reference_rows(system, soup, normals, point_reference, s_ref * scale, frozen)
    held = np.flatnonzero(by_vertices[soup.polygon] & moving)
    if len(held):
        reference = soup.reference[soup.polygon[held]]
        w = s_ref * scale
        rows = system.new_rows((w * (np.einsum("ij,ij->i", reference[:, :3], positions[held]) - reference[:, 3]))[:, None])
        system.point(rows, w * reference[:, None, :3], held)

    everyone = np.flatnonzero(moving)
    offset = np.zeros((len(everyone), 3)) if anchor is None else positions[everyone] - anchor[everyone]
    rows = system.new_rows(s_cur * scale * offset)
    system.point(rows, np.broadcast_to(np.eye(3), (len(everyone), 3, 3)) * (s_cur * scale), everyone)

    window = np.sin(np.radians(weights.right_angle_window_degrees))
    pairs = matches.polygon_pairs(soup)
    if frozen is not None and len(pairs):
        pairs = pairs[~(frozen[pairs[:, 0]] & frozen[pairs[:, 1]])]
    if len(pairs):
        cosine = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])
        within = np.abs(cosine) < _pair_windows(weights, pairs, normals, point_reference)
        pairs, cosine = pairs[within], cosine[within]
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            rows = system.new_rows((s_perp * cosine)[:, None])
            system.entries(rows, 6 * i[:, None] + np.arange(3), s_perp * cross(normals[i], normals[j]))
            system.entries(rows, 6 * j[:, None] + np.arange(3), s_perp * cross(normals[j], normals[i]))

    a, b = everyone, soup.succ[everyone]
    c = soup.succ[b]
    e1, e2 = soup.xy[b] - soup.xy[a], soup.xy[c] - soup.xy[b]
    lengths = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    ok = lengths > 0
    cosine = np.where(ok, np.einsum("ij,ij->i", e1, e2) / np.where(ok, lengths, 1), 1.0)
    corner = ok & (np.abs(cosine) < window) & (c != a)
    if np.any(corner):
        a, b, c, e1, e2, lengths = a[corner], b[corner], c[corner], e1[corner], e2[corner], lengths[corner]
        rows = system.new_rows(s_perp * cosine[corner])
        w = (s_perp / lengths)[:, None]
        for vertex, gradient in ((a, -e2 * w), (b, (e2 - e1) * w), (c, e1 * w)):
            column = system.vertex_column0 + 2 * vertex
            system.entries(rows, column, gradient[:, 0])
            system.entries(rows, column + 1, gradient[:, 1])

    free = None
    if frozen is not None and np.any(frozen):
        # a local re-snap: frozen polygons are constants, only the others' unknowns are solved
        free = np.zeros(system.unknowns, dtype=bool)
        moving = np.flatnonzero(~frozen)
        free[(6 * moving[:, None] + np.arange(6)).ravel()] = True
        vertices = np.flatnonzero(~frozen[soup.polygon])
        free[system.vertex_column0 + 2 * vertices] = True
        free[system.vertex_column0 + 2 * vertices + 1] = True
    delta = system.solve(free)
    return apply_motion(soup, delta, positions)


def _pair_windows(weights: Weights, pairs: np.ndarray, normals: np.ndarray,
                  reference: PointReference | None) -> np.ndarray:
    """(K,) the sine of each pair's window for E_perp1: the weights' window, widened (up to the
    thesis' 20 degrees) to RIGHT_ANGLE_SIGMAS standard deviations of the two normals' tilts where
    ``reference`` knows them, one of the two fixes its normal within the weights' window and the
    other may be a wall (vertical within as many of its standard deviations): a 50-point gable's
    fit is degrees off the right angle with its dormer's roofs. A sloped face's angle with its
    neighbours is its pitch, and two uncertain faces are no relation for each other: squaring
    either moved a sparse airborne model off its points (city3d building_9: 0.0054 to 0.0059 D)."""
    degrees = np.full(len(pairs), weights.right_angle_window_degrees)
    if reference is not None:
        tilt = np.zeros(len(normals))
        tilt[reference.polygons] = reference.tilts
        first, second = tilt[pairs[:, 0]], tilt[pairs[:, 1]]
        spread = np.degrees(RIGHT_ANGLE_SIGMAS * np.hypot(first, second))
        anchored = np.degrees(RIGHT_ANGLE_SIGMAS * np.minimum(first, second)) <= weights.right_angle_window_degrees
        uncertain = np.where(first >= second, pairs[:, 0], pairs[:, 1])
        wall = np.abs(normals[uncertain, 2]) <= np.sin(np.minimum(RIGHT_ANGLE_SIGMAS * tilt[uncertain], np.pi / 2))
        widened = anchored & wall
        degrees[widened] = np.maximum(degrees, np.minimum(spread, Weights.right_angle_window_degrees))[widened]
    return np.sin(np.radians(degrees))


def _point_reference_rows(system: _System, soup: Soup, normals: np.ndarray, reference: PointReference,
                          weight: float, frozen: np.ndarray | None) -> None:
    """The rows F (pi - pi_ref) of :class:`PointReference`, pi = (n, -n . (o - centre)) the
    polygon's plane about its points' centre; its motion (c, cbar) turns n by c x n about the
    frame's origin o and moves o by cbar."""
    polygons, centres, factors = reference.polygons, reference.centres, reference.factors
    if frozen is not None:
        keep = ~frozen[polygons]
        polygons, centres, factors = polygons[keep], centres[keep], factors[keep]
    if not len(polygons):
        return
    n, held = normals[polygons], soup.reference[polygons]
    lever = soup.origins[polygons] - centres
    plane = np.concatenate([n, -np.einsum("ij,ij->i", n, lever)[:, None]], axis=1)
    # the reference plane about the same centre: n0 . x = d0 becomes n0 . (x - centre) = d0 - n0 . centre
    target = np.concatenate([held[:, :3], (np.einsum("ij,ij->i", held[:, :3], centres) - held[:, 3])[:, None]], axis=1)
    rows = system.new_rows(weight * np.einsum("bij,bj->bi", factors, plane - target))
    derivative = np.zeros((len(polygons), 4, 6))
    # d(c x n)/dc = -[n]_x; d(-n' . (o' - centre)) = -(n x (o - centre)) . c - n . cbar
    derivative[:, 0, 1], derivative[:, 0, 2], derivative[:, 1, 2] = n[:, 2], -n[:, 1], n[:, 0]
    derivative[:, 1, 0], derivative[:, 2, 0], derivative[:, 2, 1] = -n[:, 2], n[:, 1], -n[:, 0]
    derivative[:, 3, :3] = -cross(n, lever)
    derivative[:, 3, 3:] = -n
    system.entries(rows[..., None], 6 * polygons[:, None, None] + np.arange(6),
                   weight * np.einsum("bij,bjk->bik", factors, derivative))


def apply_motion(soup: Soup, delta: np.ndarray, before: np.ndarray) -> float:
    """Move frames by the helical motions in ``delta`` and vertices by their 2D steps."""
    motion = delta[: 6 * soup.polygon_count].reshape(-1, 6)
    index = np.flatnonzero(np.any(motion != 0, axis=1))
    if len(index):
        rotation, translation = helical_motions(motion[index, :3], motion[index, 3:])
        soup.origins[index] += translation   # the turn is about the origin itself
        axes1 = np.einsum("nij,nj->ni", rotation, soup.axes1[index])
        axes2 = np.einsum("nij,nj->ni", rotation, soup.axes2[index])
        # re-orthonormalize against round-off accumulating over many iterations
        axes1 /= np.linalg.norm(axes1, axis=1, keepdims=True)
        axes2 -= np.einsum("ij,ij->i", axes2, axes1)[:, None] * axes1
        axes2 /= np.linalg.norm(axes2, axis=1, keepdims=True)
        soup.axes1[index], soup.axes2[index] = axes1, axes2
    soup.xy += delta[6 * soup.polygon_count:].reshape(-1, 2)
    after = soup.positions()
    return float(np.max(np.linalg.norm(after - before, axis=1))) if len(after) else 0.0


def helical_motion(c: np.ndarray, cbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion x -> R x + t whose velocity field at the start is cbar + c x x."""
    rotation, translation = helical_motions(np.asarray(c, dtype=np.float64)[None],
                                            np.asarray(cbar, dtype=np.float64)[None])
    return rotation[0], translation[0]


def helical_motions(c: np.ndarray, cbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3, 3) R and (n, 3) t of the rigid motions x -> R x + t whose velocity fields at the
    start are cbar + c x x ((n, 3) each).

    The screw axis has direction c / |c|, passes through (c x cbar) / |c|^2, rotates by |c| and
    advances by the pitch (c . cbar) / |c|^2 times the angle; a motion without turn translates.
    """
    angle = np.linalg.norm(c, axis=1)
    turns = angle >= 1e-12
    safe = np.where(turns, angle, 1.0)
    axis = c / safe[:, None]
    point = cross(c, cbar) / (safe ** 2)[:, None]
    pitch = np.einsum("ij,ij->i", c, cbar) / safe ** 2
    k = np.zeros((len(c), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = axis[:, 2], -axis[:, 1], axis[:, 0]
    rotation = np.eye(3) + np.sin(angle)[:, None, None] * k + (1 - np.cos(angle))[:, None, None] * (k @ k)
    translation = point - np.einsum("nij,nj->ni", rotation, point) + (pitch * angle)[:, None] * axis
    rotation[~turns] = np.eye(3)
    translation[~turns] = cbar[~turns]
    return rotation, translation

"""Plane regularization: segments whose normals agree with a relation of the building, within their
own uncertainty, take that relation exactly (issues 3 and 4: the small faces of the dormer house).

A least-squares plane through n points of noise sigma spread over an in-plane scatter matrix S has
a normal whose covariance, in the plane's frame (u, v), is about sigma^2 S^-1 (with the noise's own
part taken out of S and its second-order term added: normal_information). A large face fixes its
normal to hundredths of a degree, a chimney's side to a few degrees: no per-face fit does better, but
the relations between faces do (in the spirit of Verdie, Lafarge and Alliez 2015 and of CGAL's
shape regularization; thesis chapter 5's orthogonality terms E_perp pull the same way during
snapping, with a small weight and only between adjacent polygons).

The relations come from the building itself:

* the vertical (z): horizontal faces, and walls (normals perpendicular to it);
* wall frames: the azimuths of the walls, modulo a right angle, averaged by their information over
  those that agree; walls take a frame's exact normal, sloped faces its azimuth;
* roof pitches: the slopes of the sloped faces (a gable's sides mirrored about the vertical share
  one), averaged alike, two groups of faces only while pooling is the better bet (_risk_limit);
  a sloped face along a frame takes one exactly.

A segment takes the most constraining relation that its own normal passes: a chi-square test of the
normal's departure under its covariance (CONFIDENCE), and an absolute cap (CAP_DEGREES) for what
the noise model does not cover. Large faces then barely move and small ones move a lot; a face
that is really off (a wall a few degrees out of square with many points) fails the test and keeps
its fit. The offset is then refitted with the normal held: the plane turns about the projection of
its points' centroid, the least-squares offset for the points the fit used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from snapwright.errors import SnapwrightError
from snapwright.model import Plane
from snapwright.recon.planes import median_deviation

CONFIDENCE = 0.9973   # the chi-square test's level: three standard deviations of a normal variable
CAP_DEGREES = 8.0     # no relation turns a normal further, however uncertain it is (a chimney top of a
                      # hundred points fit 5.7 degrees off level on the dormer house, two of its deviations)
SEED_DEGREES = 0.2    # a wall sets a frame when it fixes its azimuth to this standard deviation (and
                      # a pitch's move under this is too small to keep a part's own pitch: _clusters)
UP = np.array([0.0, 0.0, 1.0])
CLEAN_SPREAD_FLOOR = 1e-3   # the least share of a face's scatter taken as its points' own, not noise
FRAME_TILT = 1e-7     # radians a levelled face keeps off the vertical, so its 2D frame stays its fit's


@dataclass(frozen=True)
class Regularization:
    planes: list[Plane]          # one per segment, regularized where a relation passed
    relations: list[str | None]  # the relation each segment took ("horizontal", "frame wall",
                                 # "vertical", "frame pitch", "frame azimuth"); None: its own fit


@dataclass(frozen=True)
class _Face:
    """One segment's plane with the information (inverse covariance) of its normal."""

    plane: Plane
    centre: np.ndarray       # the points' centroid projected onto the plane
    information: np.ndarray  # (2, 2) in the frame (u, v): about S / sigma^2 (normal_information)

    def tangent(self, direction: np.ndarray) -> np.ndarray:
        return np.array([direction @ self.plane.u, direction @ self.plane.v])

    def angle_information(self, direction: np.ndarray) -> float:
        """Information of the normal's turn towards the in-plane ``direction`` (1 / its variance)."""
        g = self.tangent(direction)
        return float(g @ self.information @ g)

    def full_test(self, normal: np.ndarray) -> tuple[float, np.ndarray]:
        """(chi-square with 2 degrees of freedom, the normal turned the plane's way) of ``normal``."""
        normal = normal if normal @ self.plane.normal >= 0 else -normal
        e = self.tangent(normal)
        return float(e @ self.information @ e), normal

    def perpendicular_test(self, axis: np.ndarray) -> tuple[float, np.ndarray] | None:
        """(chi-square with 1 degree of freedom, the most likely normal perpendicular to ``axis``).

        To first order the normal n + e_u u + e_v v meets axis . n' = 0 along a line in (e_u, e_v);
        the point of that line nearest under the information is the likeliest normal.
        """
        g = self.tangent(axis)
        covariance = np.linalg.pinv(self.information)
        spread = float(g @ covariance @ g)
        if spread <= 0 or g @ g < 1e-12:
            return None    # the normal is (nearly) along the axis: no turn makes them perpendicular
        miss = float(axis @ self.plane.normal)
        step = -miss * (covariance @ g) / spread
        normal = self.plane.normal + step[0] * self.plane.u + step[1] * self.plane.v
        normal -= (normal @ axis) * axis          # the first-order step, made exact
        return miss ** 2 / spread, normal / np.linalg.norm(normal)


def regularize_planes(planes: list[Plane], members: list[np.ndarray], points: np.ndarray) -> Regularization:
    """``planes`` (one per segment, ``members[k]`` the indices of its points in ``points``), each
    replaced by the plane of the most constraining relation its normal passes."""
    if len(planes) != len(members):
        raise SnapwrightError(f"{len(planes)} planes but {len(members)} members lists", "regularize_planes")
    if any(len(index) < 3 for index in members):
        raise SnapwrightError("every segment needs at least 3 points", "regularize_planes")
    faces = [_face(plane, points[index]) for plane, index in zip(planes, members)]
    cap = np.radians(CAP_DEGREES)
    limits = {dof: stats.chi2.ppf(CONFIDENCE, dof) for dof in (1, 2)}
    frames = _wall_frames(faces, cap, limits[1])
    pitches = _pitches(faces, cap, limits[1])
    regular, relations = [], []
    for k, face in enumerate(faces):
        best = None   # (degrees of freedom, chi-square, normal, relation)
        for dof, relation, test in _candidates(face, frames, pitches.get(k)):
            if test is None:
                continue
            chi2, normal = test
            if chi2 > limits[dof] or normal @ face.plane.normal < np.cos(cap):
                continue
            if best is None or (dof, -chi2) > (best[0], -best[1]):
                best = (dof, chi2, normal, relation)
        if best is None:
            regular.append(face.plane)
            relations.append(None)
        else:
            normal = _level_in_frame(best[2], face.plane) if best[3] == "horizontal" else best[2]
            regular.append(Plane(normal, float(normal @ face.centre)))
            relations.append(best[3])
    return Regularization(regular, relations)


def _level_in_frame(normal: np.ndarray, fitted: Plane) -> np.ndarray:
    """The vertical ``normal`` kept FRAME_TILT off the vertical along ``fitted``'s own tilt.

    A plane's 2D frame (geometry.plane_frame) has u across its tilt, and along x only when it is
    exactly level: levelled exactly, a near-level face gets a frame turned by an arbitrary angle,
    and its outline, extracted in that frame, does not come out the same (city3d building_39: one
    26-point roof levelled by 0.12 degrees turned a model of 33 polygons into one of 27, points to
    model 0.0114 D into 0.0194 D). The tilt left is far below any tolerance downstream.
    """
    tilt = _horizontal(fitted.normal)
    if not tilt.any():
        return normal      # the fit is level already: its frame is the level one
    kept = normal + FRAME_TILT * np.sign(normal[2]) * tilt
    return kept / np.linalg.norm(kept)


def _face(plane: Plane, points: np.ndarray) -> _Face:
    centroid = points.mean(axis=0)
    centre = centroid - plane.distance(centroid[None])[0] * plane.normal
    local = plane.to_2d(points) - plane.to_2d(centroid[None])
    sigma = 1.4826 * median_deviation(plane.distance(points))
    # rounding floor: a noise-free face is certain, not infinitely so
    sigma = max(sigma, 1e-9 * float(np.ptp(points, axis=0).max()), 1e-300)
    return _Face(plane, centre, normal_information(local, sigma))


def normal_information(local: np.ndarray, sigma: float) -> np.ndarray:
    """(2, 2) information (inverse covariance) of a least-squares normal through the centred in-plane
    coordinates ``local`` of points with isotropic noise ``sigma``.

    The noise is in the points' in-plane coordinates too (errors in variables): it widens their
    scatter by sigma^2 per point and axis, and it adds a second-order term to the normal's variance.
    Along each principal axis of the noise-free scatter lam, the variance is sigma^2 / lam
    (1 + n sigma^2 / lam). Both terms matter only where a face is a few noise widths across: a
    chimney side 0.9 m wide under noise 0.09 m (dormer house, seed 6) fixes its azimuth to 2.3
    degrees, not the 1.75 that sigma^2 S^-1 says, as 2000 redrawn noises confirm; it fit 6.1 degrees
    off and failed the frame's test under the first-order covariance. Noise along the normal only
    has no in-plane part: there the correction errs on the side of a little less certainty.
    """
    count = len(local)
    spread, axes = np.linalg.eigh(local.T @ local)
    noise = count * sigma ** 2
    # a face no wider than its noise barely fixes its normal: the clean spread stays positive
    clean = np.maximum(np.maximum(spread - noise, CLEAN_SPREAD_FLOOR * spread), 1e-300)
    variance = sigma ** 2 / clean * (1 + noise / clean)
    return (axes / variance) @ axes.T


def _horizontal(direction: np.ndarray) -> np.ndarray:
    """The unit horizontal direction of ``direction`` (zero where it is vertical)."""
    flat = np.array([direction[0], direction[1], 0.0])
    length = np.linalg.norm(flat)
    return flat / length if length > 1e-12 else flat


def _azimuth(direction: np.ndarray) -> float:
    return float(np.arctan2(direction[1], direction[0]))


def _wall_frames(faces: list[_Face], cap: float, limit: float) -> list[float]:
    """Azimuths (modulo 90 degrees) of the frames the well-determined walls make.

    Only walls that fix their azimuth within SEED_DEGREES make frames: small faces can share a
    bias that pooling does not average out (on the dormer house, seed 1, the chimney's three
    scanned sides fit 2.2 to 2.6 degrees turned the same way), and a building's small walls are
    far more often aligned with its frame than not.
    """
    walls = []
    for face in faces:
        normal = face.plane.normal
        if abs(normal[2]) < np.sin(cap):
            # the normal turns in azimuth towards the horizontal direction in the plane
            information = face.angle_information(np.cross(UP, _horizontal(normal)))
            if information >= 1 / np.radians(SEED_DEGREES) ** 2:
                walls.append((information, _azimuth(normal)))
    means, _ = _clusters(walls, np.pi / 2, cap, limit)
    return list(means)


def _pitches(faces: list[_Face], cap: float, limit: float) -> dict[int, float]:
    """The slope (the normal's angle from the vertical) each sloped face shares with the faces whose
    slopes agree with it, by face index; faces whose slope agrees with no other's are left out."""
    sloped, index = [], []
    for k, face in enumerate(faces):
        normal = face.plane.normal
        slope = float(np.arccos(min(abs(normal[2]), 1.0)))
        if cap < slope < np.pi / 2 - cap:
            # the slope changes along the plane's fall line
            fall = UP - (UP @ normal) * normal
            sloped.append((face.angle_information(fall / np.linalg.norm(fall)), slope))
            index.append(k)
    means, cluster = _clusters(sloped, None, cap, limit, least_risk=True)
    shared = np.bincount(cluster, minlength=len(means)) > 1   # a face alone shares its slope with none
    return {k: float(means[c]) for k, c in zip(index, cluster) if shared[c]}


def _clusters(weighted: list[tuple[float, float]], period: float | None, cap: float,
              limit: float, least_risk: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(information-weighted mean angle per cluster, cluster per item) of (information, angle) items.

    Agglomerative: the two clusters whose means agree best merge, as long as their difference,
    under the variance of both means, passes the chi-square ``limit`` (1 degree of freedom) and the
    ``cap``. Two poorly known faces that agree (a dormer's two roof sides) pool their information
    first, and then tell a slightly different pitch of the main roof apart better than either would.
    Angles are taken modulo ``period`` where one is given.

    With ``least_risk`` two clusters merge only where pooling is expected to bring both means
    nearer the truth (_risk_limit), a stricter bound than the test's, when both hold two or more
    faces and the test would let the less informed move by more than SEED_DEGREES: faces that agree
    with each other and depart together are a roof part of their own (the dormer's sides, 2.5 of
    their pair's deviations steeper than the main roof on the dormer house, seed 0, pooled into it
    by the test). A lone face departing is more often its own fit's bias, and clusters known to a
    few hundredths of a degree lose nothing by an exact shared pitch: under the stricter bound a
    hip's triangles (hip, seed 1) and an L's wing (l-shaped, seed 1), 0.05 and 0.08 degrees off the
    main roof, went their own way and the snapped models' largest distance to the truth grew from
    0.00019 to 0.00024 D and from 0.00013 to 0.00019 D.
    """
    weights = np.array([max(w, 1e-300) for w, _ in weighted])
    means = np.array([a for _, a in weighted])
    cluster = np.arange(len(weighted))
    faces = np.ones(len(weighted), dtype=int)   # per cluster
    while len(means) > 1:
        gap = means[None, :] - means[:, None]
        if period is not None:
            gap = (gap + period / 2) % period - period / 2
        chi2 = gap ** 2 / (1 / weights[:, None] + 1 / weights[None, :])
        bound = limit
        if least_risk:
            # parts of their own, the less informed known so poorly that the test would move it
            # by more than SEED_DEGREES
            loose = np.sqrt(limit / np.minimum(weights[:, None], weights[None, :])) > np.radians(SEED_DEGREES)
            parts = (np.minimum(faces[:, None], faces[None, :]) >= 2) & loose
            bound = np.where(parts, _risk_limit(weights[:, None], weights[None, :], limit), limit)
        chi2[(np.abs(gap) > cap) | np.eye(len(means), dtype=bool) | (chi2 > bound)] = np.inf
        i, j = np.unravel_index(np.argmin(chi2), chi2.shape)
        if not np.isfinite(chi2[i, j]):
            break
        total = weights[i] + weights[j]
        means[i] += gap[i, j] * weights[j] / total   # j's mean unwrapped next to i's
        weights[i] = total
        faces[i] += faces[j]
        means, weights, faces = np.delete(means, j), np.delete(weights, j), np.delete(faces, j)
        cluster[cluster == j] = i
        cluster[cluster > j] -= 1
    return means, cluster


def _risk_limit(first: np.ndarray, second: np.ndarray, limit: float) -> np.ndarray:
    """The chi-square below which pooling two means of information ``first`` and ``second`` is
    expected to bring each nearer the truth (no further than the test's ``limit``).

    Pooled, the less informed mean (information a, the other b, W = a + b) moves by the gap g times
    b / W; g^2 less its variance 1/a + 1/b is an unbiased estimate of the true difference squared,
    so the pooled mean's expected squared error is (b / W)^2 (g^2 - 1/a - 1/b), against 1/a kept
    apart. Pooling is the better bet while chi2 = g^2 a b / W <= 1 + W / b, which lies between 2
    (a pair beside a roof it cannot move: Mallows' Cp, or AIC, for one parameter) and 3 (equals).
    """
    return np.minimum(1 + (first + second) / np.maximum(first, second), limit)


def _candidates(face: _Face, frames: list[float], pitch: float | None):
    """(degrees of freedom, relation, test) of every relation that may hold for ``face``; ``pitch``
    is the slope its cluster of sloped faces shares (None: not sloped)."""
    normal = face.plane.normal
    yield 2, "horizontal", face.full_test(UP)
    yield 1, "vertical", face.perpendicular_test(UP)
    heading = _azimuth(_horizontal(normal))
    rise = 1.0 if normal[2] >= 0 else -1.0
    for frame in frames:
        # the frame's axis nearest the face's heading
        azimuth = frame + np.pi / 2 * np.round((heading - frame) / (np.pi / 2))
        along = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
        yield 2, "frame wall", face.full_test(along)
        yield 1, "frame azimuth", face.perpendicular_test(np.cross(UP, along))
        if pitch is not None:
            yield 2, "frame pitch", face.full_test(np.sin(pitch) * along + rise * np.cos(pitch) * UP)

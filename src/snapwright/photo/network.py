"""A photogrammetric network: cameras (intrinsics + lens distortion), shots (a photo with its pose)
and sparse points with their observations — what COLMAP, Bundler and Metashape export, in one form.

Conventions (COLMAP's, which the other importers convert to):
- world to camera: x_cam = R @ X + t; the camera looks along +z, x right, y down;
- pixel coordinates with the centre of the top-left pixel at (0.5, 0.5), so a principal point at
  (width / 2, height / 2) is the image centre;
- distortion is applied to normalised coordinates (x/z, y/z) before the intrinsics, per camera model
  (parameter lists in COLMAP's order, see CAMERA_MODELS).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError

#: camera model -> parameter names, in COLMAP's order
CAMERA_MODELS: dict[str, tuple[str, ...]] = {
    "SIMPLE_PINHOLE": ("f", "cx", "cy"),
    "PINHOLE": ("fx", "fy", "cx", "cy"),
    "SIMPLE_RADIAL": ("f", "cx", "cy", "k"),
    "RADIAL": ("f", "cx", "cy", "k1", "k2"),
    "OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"),
    "FULL_OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
}


@dataclass(frozen=True)
class Camera:
    """Intrinsics of one physical camera (several shots may share it)."""

    id: int
    model: str
    width: int
    height: int
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.model not in CAMERA_MODELS:
            raise SnapwrightError(f"camera model {self.model!r} is not supported; use one of "
                                  f"{', '.join(CAMERA_MODELS)}", f"camera {self.id}")
        if len(self.params) != len(CAMERA_MODELS[self.model]):
            raise SnapwrightError(f"{self.model} takes {len(CAMERA_MODELS[self.model])} parameters "
                                  f"({' '.join(CAMERA_MODELS[self.model])}), got {len(self.params)}",
                                  f"camera {self.id}")
        if self.width <= 0 or self.height <= 0:
            raise SnapwrightError(f"image size must be positive, got {self.width} x {self.height}", f"camera {self.id}")

    @property
    def named(self) -> dict[str, float]:
        return dict(zip(CAMERA_MODELS[self.model], self.params))

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 intrinsic matrix (distortion aside)."""
        p = self.named
        fx, fy = (p["f"], p["f"]) if "f" in p else (p["fx"], p["fy"])
        return np.array([[fx, 0.0, p["cx"]], [0.0, fy, p["cy"]], [0.0, 0.0, 1.0]])

    def distort(self, xy: np.ndarray) -> np.ndarray:
        """Normalised (N, 2) image coordinates through the lens distortion of the model."""
        p = self.named
        x, y = xy[:, 0], xy[:, 1]
        r2 = x * x + y * y
        if self.model in ("SIMPLE_PINHOLE", "PINHOLE"):
            return xy.copy()
        if self.model == "SIMPLE_RADIAL":
            radial = 1 + p["k"] * r2
            return xy * radial[:, None]
        if self.model == "RADIAL":
            radial = 1 + p["k1"] * r2 + p["k2"] * r2 * r2
            return xy * radial[:, None]
        radial = 1 + p["k1"] * r2 + p["k2"] * r2 * r2   # OPENCV
        if self.model == "FULL_OPENCV":                  # OpenCV's rational model
            r6 = r2 * r2 * r2
            radial = (radial + p["k3"] * r6) / (1 + p["k4"] * r2 + p["k5"] * r2 * r2 + p["k6"] * r6)
        dx = 2 * p["p1"] * x * y + p["p2"] * (r2 + 2 * x * x)
        dy = p["p1"] * (r2 + 2 * y * y) + 2 * p["p2"] * x * y
        return np.column_stack([x * radial + dx, y * radial + dy])

    def undistort(self, xy: np.ndarray, iterations: int = 30) -> np.ndarray:
        """The inverse of :meth:`distort` (fixed-point iteration; the models here are mild enough)."""
        undistorted = xy.copy()
        for _ in range(iterations):
            undistorted = undistorted + (xy - self.distort(undistorted))
        return undistorted

    def pixels(self, xy: np.ndarray) -> np.ndarray:
        """Normalised, already distorted (N, 2) coordinates to pixels."""
        K = self.K
        return np.column_stack([K[0, 0] * xy[:, 0] + K[0, 2], K[1, 1] * xy[:, 1] + K[1, 2]])

    def normalised(self, pixels: np.ndarray) -> np.ndarray:
        """Pixels to normalised coordinates (still distorted)."""
        K = self.K
        return np.column_stack([(pixels[:, 0] - K[0, 2]) / K[0, 0], (pixels[:, 1] - K[1, 2]) / K[1, 1]])


@dataclass
class Shot:
    """One photo: its camera, its pose (world to camera: x = R X + t) and its image file."""

    id: int
    name: str
    camera: Camera
    R: np.ndarray
    t: np.ndarray
    image: Path | None = None    # None when the file is not at hand (the network still works)

    def __post_init__(self) -> None:
        self.R = np.asarray(self.R, dtype=np.float64).reshape(3, 3)
        self.t = np.asarray(self.t, dtype=np.float64).reshape(3)
        if not np.allclose(self.R @ self.R.T, np.eye(3), atol=1e-6) or np.linalg.det(self.R) < 0:
            raise SnapwrightError("its rotation is not a rotation matrix", f"shot {self.name}")

    @property
    def center(self) -> np.ndarray:
        """The camera centre in world coordinates."""
        return -self.R.T @ self.t

    @property
    def direction(self) -> np.ndarray:
        """The viewing direction (the camera's +z axis) in world coordinates."""
        return self.R[2].copy()

    @property
    def P(self) -> np.ndarray:
        """The 3 x 4 projection matrix K [R | t] (distortion aside)."""
        return self.camera.K @ np.column_stack([self.R, self.t])

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World (N, 3) points to pixels (N, 2), lens distortion included, and their depths (N,)."""
        cam = np.asarray(points, dtype=np.float64).reshape(-1, 3) @ self.R.T + self.t
        depth = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = cam[:, :2] / depth[:, None]
        return self.camera.pixels(self.camera.distort(xy)), depth

    def ray(self, pixels: np.ndarray) -> np.ndarray:
        """Unit world directions (N, 3) of the rays through (N, 2) pixels, distortion removed."""
        xy = self.camera.undistort(self.camera.normalised(np.asarray(pixels, dtype=np.float64).reshape(-1, 2)))
        directions = np.column_stack([xy, np.ones(len(xy))]) @ self.R
        return directions / np.linalg.norm(directions, axis=1, keepdims=True)


@dataclass
class Network:
    """Shots and sparse points. ``observations[k]`` lists point k's (shot id, x, y) pixel observations."""

    shots: dict[int, Shot]
    points: np.ndarray                                   # (N, 3)
    colors: np.ndarray | None = None                     # (N, 3) uint8
    observations: list[list[tuple[int, float, float]]] = field(default_factory=list)
    source: str = ""                                     # the file or folder it came from

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=np.float64).reshape(-1, 3)
        if self.observations and len(self.observations) != len(self.points):
            raise SnapwrightError(f"{len(self.observations)} observation lists for {len(self.points)} points",
                                  self.source or None)

    @property
    def cameras(self) -> dict[int, Camera]:
        """The cameras the shots use, by camera id."""
        return {shot.camera.id: shot.camera for shot in self.shots.values()}

    def observation_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All observations as flat arrays: point index (M,) int64, shot id (M,) int64 and pixel
        (M, 2) float64, in point order and, within a point, in the order of its list."""
        counts = np.fromiter((len(seen) for seen in self.observations), dtype=np.int64, count=len(self.observations))
        total = int(counts.sum()) if len(counts) else 0
        point_index = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        flat = np.fromiter((value for seen in self.observations for entry in seen for value in entry),
                           dtype=np.float64, count=3 * total).reshape(total, 3)
        return point_index, flat[:, 0].astype(np.int64), flat[:, 1:].copy()

    def reprojection_errors(self, *, offset: float = 0.0) -> np.ndarray:
        """The pixel distance of every observation from its point's projection (all observations, in
        :meth:`observation_table` order). ``offset`` is added to both pixel coordinates of the
        observations first (+0.5 reads pixels whose top-left centre is at (0, 0) in COLMAP's
        convention; used by the convention check)."""
        point_index, shot_ids, xy = self.observation_table()
        errors = np.empty(len(shot_ids))
        unknown = set(np.unique(shot_ids).tolist()) - set(self.shots)
        if unknown:
            raise SnapwrightError(f"observations refer to shots {sorted(unknown)[:5]} the network does not have",
                                  self.source or None)
        for shot_id in np.unique(shot_ids):
            rows = np.flatnonzero(shot_ids == shot_id)
            pixel, _ = self.shots[int(shot_id)].project(self.points[point_index[rows]])
            errors[rows] = np.hypot(pixel[:, 0] - xy[rows, 0] - offset, pixel[:, 1] - xy[rows, 1] - offset)
        return errors

    def depths(self) -> np.ndarray:
        """Depth of every observed point in the camera of each observation (observation_table order);
        positive means in front of the camera."""
        point_index, shot_ids, _ = self.observation_table()
        depths = np.empty(len(shot_ids))
        for shot_id in np.unique(shot_ids):
            rows = np.flatnonzero(shot_ids == shot_id)
            shot = self.shots[int(shot_id)]
            depths[rows] = self.points[point_index[rows]] @ shot.R[2] + shot.t[2]
        return depths

    def point_errors(self) -> np.ndarray:
        """Mean reprojection error per point (N,) in pixels; NaN for a point nobody observes."""
        point_index, _, _ = self.observation_table()
        errors = self.reprojection_errors()
        counts = np.bincount(point_index, minlength=len(self.points)).astype(np.float64)
        sums = np.bincount(point_index, weights=errors, minlength=len(self.points))
        with np.errstate(divide="ignore", invalid="ignore"):
            return sums / counts

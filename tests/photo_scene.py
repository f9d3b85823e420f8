"""A small synthetic photo scene for the photo-sketching tests and benchmarks: a plastered wall with
dark windows (mullion crosses inside) photographed by pinhole cameras, rendered by warping the
wall's texture with the exact homography, and a point cloud sampled on labelled planes."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from snapwright.photo.network import Camera, Shot

WALL_WIDTH, WALL_HEIGHT = 10.0, 6.0          # metres; the wall is y = 0, x in [0, W], z in [0, H]
TEXEL = 0.01                                 # metres per texture pixel
WINDOWS = [(3.0, 2.0, 5.0, 4.0), (6.5, 2.0, 8.5, 4.0)]   # (a0, b0, a1, b1) in wall metres
WALL_PLANE = np.array([0.0, -1.0, 0.0, 0.0])             # facing the cameras at y < 0
DIAGONAL = float(np.hypot(WALL_WIDTH, WALL_HEIGHT))


def look_at(centre, target, camera: Camera, shot_id: int = 1) -> Shot:
    """A shot at ``centre`` looking at ``target`` (z up, image y down)."""
    centre, target = np.asarray(centre, float), np.asarray(target, float)
    forward = (target - centre) / np.linalg.norm(target - centre)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    R = np.array([right, down, forward])
    return Shot(shot_id, f"shot{shot_id}", camera, R, -R @ centre)


def pinhole(width: int = 1280, height: int = 960, focal: float = 1100.0, camera_id: int = 1) -> Camera:
    return Camera(camera_id, "PINHOLE", width, height, (focal, focal, width / 2, height / 2))


def window_corners(index: int = 0) -> np.ndarray:
    """(4, 3) world corners of a window, counter-clockwise seen from the cameras."""
    a0, b0, a1, b1 = WINDOWS[index]
    return np.array([[a0, 0.0, b0], [a1, 0.0, b0], [a1, 0.0, b1], [a0, 0.0, b1]])


def wall_texture(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rows, columns = int(WALL_HEIGHT / TEXEL), int(WALL_WIDTH / TEXEL)
    noise = cv2.GaussianBlur(rng.normal(0.0, 1.0, (rows, columns)).astype(np.float32), (0, 0), 3.0)
    texture = 175.0 + 40.0 * noise
    for a0, b0, a1, b1 in WINDOWS:
        c0, c1 = int(round(a0 / TEXEL)), int(round(a1 / TEXEL))
        r0, r1 = int(round((WALL_HEIGHT - b1) / TEXEL)), int(round((WALL_HEIGHT - b0) / TEXEL))
        texture[r0:r1, c0:c1] = 55.0 + 8.0 * noise[r0:r1, c0:c1]
        mid_c, mid_r = (c0 + c1) // 2, (r0 + r1) // 2
        texture[r0:r1, mid_c - 3:mid_c + 3] = 140.0                       # mullion cross, 6 cm
        texture[mid_r - 3:mid_r + 3, c0:c1] = 140.0
    return np.clip(texture, 0, 255).astype(np.uint8)


def render(shot: Shot, texture: np.ndarray | None = None, seed: int = 0) -> np.ndarray:
    """The wall seen by a pinhole ``shot`` (grayscale uint8), sky 225 around it, a little noise."""
    texture = wall_texture(seed) if texture is None else texture
    U, V = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    # texture pixel (x, y), OpenCV centres at integers -> wall point (a, b)
    M = np.column_stack([shot.R @ U * TEXEL, -(shot.R @ V) * TEXEL,
                         shot.R @ U * 0.5 * TEXEL + shot.R @ V * (WALL_HEIGHT - 0.5 * TEXEL) + shot.t])
    shift = np.array([[1.0, 0.0, -0.5], [0.0, 1.0, -0.5], [0.0, 0.0, 1.0]])
    H = shift @ shot.camera.K @ M
    image = cv2.warpPerspective(texture, H, (shot.camera.width, shot.camera.height), flags=cv2.INTER_LINEAR,
                                borderMode=cv2.BORDER_CONSTANT, borderValue=225)
    rng = np.random.default_rng(seed + 1)
    return np.clip(image + rng.normal(0.0, 2.0, image.shape), 0, 255).astype(np.uint8)


@dataclass
class Cloud:
    points: np.ndarray
    labels: np.ndarray
    planes: np.ndarray           # (S, 4)


def sample_plane(origin, u, v, extent_u, extent_v, count, rng, noise, normal, hole=None) -> np.ndarray:
    ab = rng.uniform(0.0, 1.0, (count, 2)) * [extent_u, extent_v]
    if hole is not None:                     # (a0, b0, a1, b1) left empty
        a0, b0, a1, b1 = hole
        ab = ab[~((ab[:, 0] > a0) & (ab[:, 0] < a1) & (ab[:, 1] > b0) & (ab[:, 1] < b1))]
    points = np.asarray(origin) + ab[:, :1] * np.asarray(u) + ab[:, 1:] * np.asarray(v)
    return points + rng.normal(0.0, noise, (len(points), 1)) * np.asarray(normal)


def wall_cloud(seed: int = 0, count: int = 6000, noise: float = 0.005, with_wall: bool = True) -> Cloud:
    """Segment 0 the wall (absent when ``with_wall`` is False), 1 the ground in front of it, 2 a side
    wall at x = W coming forward (an L-shaped court); planes fitted by least squares to the noisy points."""
    rng = np.random.default_rng(seed)
    parts = [sample_plane([0, 0, 0], [1, 0, 0], [0, 0, 1], WALL_WIDTH, WALL_HEIGHT, count if with_wall else 0,
                          rng, noise, [0, 1, 0]),
             sample_plane([0, -10, 0], [1, 0, 0], [0, 1, 0], WALL_WIDTH, 10.0, count // 2, rng, noise, [0, 0, 1]),
             sample_plane([WALL_WIDTH, -8.0, 0], [0, 1, 0], [0, 0, 1], 8.0, WALL_HEIGHT, count // 2, rng, noise,
                          [1, 0, 0])]
    labels = np.concatenate([np.full(len(p), i) for i, p in enumerate(parts)])
    points = np.concatenate(parts)
    planes = []
    outward = ([0, -1, 0], [0, 0, 1], [-1, 0, 0])            # towards the cameras, as reconstruct orients
    for i, p in enumerate(parts):
        if len(p) < 3:
            planes.append([*outward[i], 0.0])
            continue
        centre = p.mean(axis=0)
        normal = np.linalg.svd(p - centre)[2][2]
        normal = normal if normal @ outward[i] > 0 else -normal
        planes.append([*normal, normal @ centre])
    return Cloud(points, labels, np.array(planes))


def front_shot(offset_x: float = 0.0, distance: float = 12.0, camera: Camera | None = None, shot_id: int = 1) -> Shot:
    """A shot in front of the wall, looking at the first window from slightly below."""
    return look_at([4.0 + offset_x, -distance, 1.6], [4.0, 0.0, 3.0], camera or pinhole(), shot_id)


def perturbed(corners_px: np.ndarray, size: float, seed: int) -> np.ndarray:
    """Pixel corners moved by up to ``size`` pixels along each axis."""
    rng = np.random.default_rng(seed)
    return corners_px + rng.uniform(-size, size, corners_px.shape)

"""Undistorted pinhole copies of shots: the image (OpenCV's remap) and pixels (the model's own
inverse), so that straight lines in the world are straight in the image, as LSD and sketching
on a photo need.

The undistorted camera keeps the size and the intrinsic matrix K of the original and drops the
distortion (a PINHOLE camera); pixels that map outside the original image are black. OpenCV puts
pixel centres at integers and COLMAP at +0.5, so K is shifted by half a pixel on the way in and
out of OpenCV.
"""

from __future__ import annotations

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.photo.network import Camera, Network, Shot


def pinhole_camera(camera: Camera) -> Camera:
    """The PINHOLE camera with ``camera``'s size and K, without distortion."""
    K = camera.K
    return Camera(camera.id, "PINHOLE", camera.width, camera.height,
                  (float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2])))


def opencv_distortion(camera: Camera) -> np.ndarray:
    """The camera's distortion as OpenCV's coefficient vector (k1 k2 p1 p2 [k3 k4 k5 k6])."""
    p = camera.named
    if camera.model in ("SIMPLE_PINHOLE", "PINHOLE"):
        return np.zeros(4)
    if camera.model == "SIMPLE_RADIAL":
        return np.array([p["k"], 0.0, 0.0, 0.0])
    if camera.model == "RADIAL":
        return np.array([p["k1"], p["k2"], 0.0, 0.0])
    if camera.model == "OPENCV":
        return np.array([p["k1"], p["k2"], p["p1"], p["p2"]])
    return np.array([p[name] for name in ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")])


def _opencv_K(camera: Camera) -> np.ndarray:
    K = camera.K.copy()
    K[0, 2] -= 0.5
    K[1, 2] -= 0.5
    return K


def undistort_pixels(camera: Camera, pixels: np.ndarray) -> np.ndarray:
    """(N, 2) pixels of ``camera`` to the pixels of :func:`pinhole_camera` (same rays)."""
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    return camera.pixels(camera.undistort(camera.normalised(pixels)))


def distort_pixels(camera: Camera, pixels: np.ndarray) -> np.ndarray:
    """The inverse of :func:`undistort_pixels`: pinhole pixels back to ``camera``'s pixels."""
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    return camera.pixels(camera.distort(camera.normalised(pixels)))


def undistort_image(shot: Shot, image: np.ndarray | None = None, *,
                    interpolation: int | None = None) -> tuple[np.ndarray, Camera]:
    """The shot's photo resampled for the undistorted PINHOLE camera, and that camera. ``image``
    (H, W[, C]) is the photo when already loaded; otherwise ``shot.image`` is read now."""
    import cv2

    if image is None:
        image = read_image(shot)
    if image.shape[1] != shot.camera.width or image.shape[0] != shot.camera.height:
        raise SnapwrightError(f"the image is {image.shape[1]} x {image.shape[0]} px but its camera is "
                              f"{shot.camera.width} x {shot.camera.height}", shot.image or f"shot {shot.name}")
    pinhole = pinhole_camera(shot.camera)
    if shot.camera.model in ("SIMPLE_PINHOLE", "PINHOLE"):
        return image.copy(), pinhole
    K = _opencv_K(shot.camera)
    map_x, map_y = cv2.initUndistortRectifyMap(K, opencv_distortion(shot.camera), None, K,
                                               (shot.camera.width, shot.camera.height), cv2.CV_32FC1)
    undistorted = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR if interpolation is None else interpolation,
                            borderMode=cv2.BORDER_CONSTANT)
    return undistorted, pinhole


def undistort_shot(shot: Shot) -> Shot:
    """The same shot with the undistorted camera (the image path is kept: the file is unchanged)."""
    return Shot(shot.id, shot.name, pinhole_camera(shot.camera), shot.R, shot.t, shot.image)


def undistort_network(network: Network) -> Network:
    """Every shot with its PINHOLE camera and every observation undistorted to match."""
    shots = {sid: undistort_shot(shot) for sid, shot in network.shots.items()}
    point_index, shot_ids, xy = network.observation_table()
    undistorted = np.empty_like(xy)
    for sid in np.unique(shot_ids):
        rows = shot_ids == sid
        undistorted[rows] = undistort_pixels(network.shots[int(sid)].camera, xy[rows])
    observations: list[list[tuple[int, float, float]]] = [[] for _ in range(len(network.points))]
    for p, s, (x, y) in zip(point_index.tolist(), shot_ids.tolist(), undistorted.tolist()):
        observations[p].append((s, x, y))
    return Network(shots, network.points.copy(), None if network.colors is None else network.colors.copy(),
                   observations if network.observations else [], source=network.source)


def read_image(shot: Shot, *, grey: bool = False) -> np.ndarray:
    """The shot's photo (BGR uint8, or grey) read now; a SnapwrightError when it is not there."""
    import cv2

    if shot.image is None:
        raise SnapwrightError("its image file is not at hand", f"shot {shot.name}")
    image = cv2.imread(str(shot.image), cv2.IMREAD_GRAYSCALE if grey else cv2.IMREAD_COLOR)
    if image is None:
        raise SnapwrightError("cannot be read as an image", shot.image)
    return image

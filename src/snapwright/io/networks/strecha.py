"""Ground-truth cameras of the Strecha et al. (CVPR 2008) multi-view benchmark: one
``NAME.camera`` file per image.

Layout (26 numbers on 9 lines): K (3 x 3), radial distortion (3 numbers, zero in the published
sets: the images are undistorted), R (3 x 3, camera to world), C (the camera centre in world
coordinates), then image width and height. The projection is x = K R^T (X - C), so COLMAP's pose
is R_cam_from_world = R^T, t = -R^T C.

The benchmark puts pixel centres at integer coordinates; COLMAP at +0.5. The camera returned here is
in COLMAP's convention for an image reduced ``downscale`` times: f / downscale and
(c + 0.5) / downscale (../shared/data/strecha_*/SOURCE.md: this choice fits the sparse models
made from the half-resolution photos best).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.networks._common import checked_rotation, floats, read_lines
from snapwright.photo.network import Camera, Network, Shot

SUFFIX = ".camera"


def read_strecha_camera(path: str | os.PathLike, *, downscale: float = 1.0, shot_id: int = 1,
                        image: Path | None = None) -> Shot:
    """One ``.camera`` file as a PINHOLE shot named after the file without ``.camera``."""
    path = Path(path)
    tokens = " ".join(read_lines(path)).split()
    if len(tokens) != 26:
        raise SnapwrightError(f"a Strecha camera file holds 26 numbers (K, distortion, R, C, width height), "
                              f"found {len(tokens)}", path)
    values = np.array(floats(tokens, path, None, "camera file"))
    K, distortion, R, C = values[:9].reshape(3, 3), values[9:12], values[12:21].reshape(3, 3), values[21:24]
    width, height = values[24:26]
    if np.any(distortion != 0):
        raise SnapwrightError(f"distortion {distortion.tolist()} is not zero; only undistorted images are read", path)
    if K[0, 1] != 0 or K[1, 0] != 0 or K[2].tolist() != [0, 0, 1] or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise SnapwrightError("K is not an upper-triangular intrinsic matrix without skew", path)
    if width != int(width) or height != int(height) or width <= 0 or height <= 0:
        raise SnapwrightError(f"image size {width:g} x {height:g} is not two positive integers", path)
    if not downscale > 0:
        raise SnapwrightError(f"must be positive, got {downscale}", "downscale")
    camera = Camera(shot_id, "PINHOLE", int(round(width / downscale)), int(round(height / downscale)),
                    tuple(float(v) for v in (K[0, 0] / downscale, K[1, 1] / downscale,
                                              (K[0, 2] + 0.5) / downscale, (K[1, 2] + 0.5) / downscale)))
    R_world = checked_rotation(R, os.fspath(path)).T
    name = path.name[:-len(SUFFIX)] if path.name.endswith(SUFFIX) else path.stem
    return Shot(shot_id, name, camera, R_world, -R_world @ C, image)


def read_strecha_cameras(folder: str | os.PathLike, *, downscale: float = 1.0,
                         images: str | os.PathLike | None = None) -> Network:
    """Every ``*.camera`` file of ``folder`` as a network of shots without points (ids 1.. in name
    order). ``images`` is where the photos are (matched by name, located only)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SnapwrightError("no such folder", folder)
    files = sorted(folder.glob("*" + SUFFIX))
    if not files:
        raise SnapwrightError(f"holds no {SUFFIX} files", folder)
    shots = {}
    for k, path in enumerate(files, 1):
        name = path.name[:-len(SUFFIX)]
        image = Path(images) / name if images is not None and (Path(images) / name).is_file() else None
        shots[k] = read_strecha_camera(path, downscale=downscale, shot_id=k, image=image)
    return Network(shots, np.zeros((0, 3)), None, [], source=os.fspath(folder))

"""COLMAP sparse models: text (cameras.txt, images.txt, points3D.txt) and binary (.bin) — read
both, write both.

The layout is COLMAP's documented output format (colmap.github.io/format.html): cameras with a
model name and its parameters, images with a world-to-camera quaternion (w, x, y, z) and
translation followed by a line of keypoints (x y POINT3D_ID, -1 for an unmatched keypoint),
points with colour, error and a track of (IMAGE_ID, POINT2D_IDX) pairs. COLMAP's conventions are
those of :mod:`snapwright.photo.network`, so nothing is converted.

The network keeps observations, not keypoints: the writers emit one keypoint per observation
(in point order), so POINT2D_IDX values are renumbered in a round trip; poses, intrinsics,
points, colours and the observed pixels survive unchanged (text: shortest round-trip decimal
form; binary: bit for bit). Rigs and frames (COLMAP >= 3.12 extras) are neither read nor written.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.networks._common import (floats, image_folder, image_path, ints, matrix_to_quaternion, need,
                                            quaternion_to_matrix, read_lines, where)
from snapwright.photo.network import CAMERA_MODELS, Camera, Network, Shot

TEXT_FILES = ("cameras.txt", "images.txt", "points3D.txt")
BINARY_FILES = ("cameras.bin", "images.bin", "points3D.bin")

#: COLMAP's numeric model ids -> (name, parameter count); only the first five are supported here
MODEL_IDS: dict[int, tuple[str, int]] = {
    0: ("SIMPLE_PINHOLE", 3), 1: ("PINHOLE", 4), 2: ("SIMPLE_RADIAL", 4), 3: ("RADIAL", 5), 4: ("OPENCV", 8),
    5: ("OPENCV_FISHEYE", 8), 6: ("FULL_OPENCV", 12), 7: ("FOV", 5), 8: ("SIMPLE_RADIAL_FISHEYE", 4),
    9: ("RADIAL_FISHEYE", 5), 10: ("THIN_PRISM_FISHEYE", 12), 11: ("RAD_TAN_THIN_PRISM_FISHEYE", 16),
}
MODEL_NUMBERS = {name: number for number, (name, _) in MODEL_IDS.items()}
_KEYPOINT = np.dtype([("x", "<f8"), ("y", "<f8"), ("point", "<i8")])


# -- detection and dispatch ----------------------------------------------------------------------
def colmap_folder(path: str | os.PathLike) -> tuple[Path, str] | None:
    """(folder, "text" | "binary") of the COLMAP model at or under ``path`` (``sparse``,
    ``sparse/0``), or None when there is none. Binary wins when a folder holds both, as in COLMAP."""
    path = Path(path)
    for folder in (path, path / "sparse", path / "sparse" / "0", path / "0"):
        if all((folder / name).is_file() for name in BINARY_FILES):
            return folder, "binary"
        if all((folder / name).is_file() for name in TEXT_FILES):
            return folder, "text"
    return None


def read_colmap(path: str | os.PathLike, images: str | os.PathLike | None = None) -> Network:
    """A COLMAP sparse model, text or binary (detected), from its folder or a folder above it
    (``sparse/``, ``sparse/0/``). ``images`` is the image folder; by default ``images/`` next to
    the model or up to two levels above it. Image files are only located, never read."""
    path = Path(path)
    if not path.is_dir():
        raise SnapwrightError("no such folder" if not path.exists() else "is not a folder (a COLMAP model is "
                              "a folder with cameras, images and points3D .txt or .bin)", path)
    found = colmap_folder(path)
    if found is None:
        present = [name for name in TEXT_FILES + BINARY_FILES if (path / name).is_file()]
        if present:
            kind = TEXT_FILES if present[0].endswith(".txt") else BINARY_FILES
            missing = [name for name in kind if not (path / name).is_file()]
            raise SnapwrightError(f"incomplete COLMAP model: {', '.join(missing)} missing", path)
        raise SnapwrightError("holds no COLMAP model (cameras, images and points3D .txt or .bin)", path)
    folder, kind = found
    return (read_colmap_binary if kind == "binary" else read_colmap_text)(folder, images=images)


def _images_folder(folder: Path, images) -> Path | None:
    if images is not None:
        if not Path(images).is_dir():
            raise SnapwrightError("no such image folder", images)
        return Path(images)
    return image_folder(folder / "images", folder.parent / "images", folder.parent.parent / "images")


def _camera(camera_id: int, model: str, width: int, height: int, params, source: str) -> Camera:
    try:
        return Camera(camera_id, model, width, height, tuple(params))
    except SnapwrightError as exc:
        raise SnapwrightError(exc.reason, source) from None


def _shot(image_id, name, camera, q, t, folder, source) -> Shot:
    R = quaternion_to_matrix(*q, source)
    return Shot(image_id, name, camera, R, np.asarray(t, dtype=np.float64), image_path(folder, name))


def _assemble(shots: dict[int, Shot], keypoints: dict[int, np.ndarray], point_ids: list[int],
              xyz: list, rgb: list, tracks: list, track_sources: list[str], source: Path) -> Network:
    """Points and tracks resolved against the images' keypoints into observations."""
    observations = []
    for point_id, track, at in zip(point_ids, tracks, track_sources):
        seen = []
        for image_id, index in track:
            if image_id not in shots:
                raise SnapwrightError(f"point {point_id} is seen by image {image_id}, which the model does not "
                                      f"have", at)
            kp = keypoints[image_id]
            if not 0 <= index < len(kp):
                raise SnapwrightError(f"point {point_id}: image {image_id} has {len(kp)} keypoints, no index "
                                      f"{index}", at)
            x, y, owner = kp[index]
            if owner != point_id:
                raise SnapwrightError(f"point {point_id}: keypoint {index} of image {image_id} belongs to point "
                                      f"{int(owner)}", at)
            seen.append((image_id, float(x), float(y)))
        observations.append(seen)
    colors = np.asarray(rgb, dtype=np.uint8).reshape(-1, 3)
    return Network(shots, np.asarray(xyz, dtype=np.float64).reshape(-1, 3), colors, observations,
                   source=os.fspath(source))


# -- text ----------------------------------------------------------------------------------------
def _data_lines(path: Path) -> list[tuple[int, str]]:
    """(line number, text) of every line that is not a comment."""
    return [(number, line.strip()) for number, line in enumerate(read_lines(path), 1)
            if not line.lstrip().startswith("#")]


def read_colmap_text(folder: str | os.PathLike, images: str | os.PathLike | None = None) -> Network:
    """cameras.txt, images.txt and points3D.txt of ``folder``."""
    folder = Path(folder)
    for name in TEXT_FILES:
        if not (folder / name).is_file():
            raise SnapwrightError("no such file (a COLMAP text model needs cameras.txt, images.txt, points3D.txt)",
                                  folder / name)
    pictures = _images_folder(folder, images)

    cameras: dict[int, Camera] = {}
    path = folder / "cameras.txt"
    for number, line in _data_lines(path):
        if not line:
            continue
        fields = line.split()
        need(fields, 4, path, number, "a camera line (CAMERA_ID MODEL WIDTH HEIGHT PARAMS...)")
        camera_id, width, height = ints([fields[0], fields[2], fields[3]], path, number, "camera id and size")
        model = fields[1]
        if model not in CAMERA_MODELS:
            raise SnapwrightError(f"camera {camera_id}: camera model {model!r} is not supported; use one of "
                                  f"{', '.join(CAMERA_MODELS)}", where(path, number))
        if camera_id in cameras:
            raise SnapwrightError(f"camera id {camera_id} appears twice", where(path, number))
        cameras[camera_id] = _camera(camera_id, model, width, height,
                                     floats(fields[4:], path, number, f"camera {camera_id} parameters"),
                                     where(path, number))

    shots: dict[int, Shot] = {}
    keypoints: dict[int, np.ndarray] = {}
    path = folder / "images.txt"
    lines = _data_lines(path)
    k = 0
    while k < len(lines):
        number, line = lines[k]
        k += 1
        if not line:
            continue
        fields = line.split(maxsplit=9)
        need(fields, 10, path, number, "an image line (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME)")
        image_id, camera_id = ints([fields[0], fields[8]], path, number, "image and camera id")
        pose = floats(fields[1:8], path, number, f"image {image_id} pose")
        if camera_id not in cameras:
            raise SnapwrightError(f"image {image_id} uses camera {camera_id}, which cameras.txt does not have",
                                  where(path, number))
        if image_id in shots:
            raise SnapwrightError(f"image id {image_id} appears twice", where(path, number))
        # the keypoint line follows at once (it may be empty; at the end of the file it may be missing)
        points_line = ""
        points_number = number + 1
        if k < len(lines):
            points_number, points_line = lines[k]
            k += 1
        values = points_line.split()
        if len(values) % 3:
            raise SnapwrightError(f"image {image_id}: keypoints come in triples (X Y POINT3D_ID), found "
                                  f"{len(values)} values (truncated line?)", where(path, points_number))
        kp = np.zeros(len(values) // 3, dtype=_KEYPOINT)
        if len(kp):
            try:
                table = np.array(values, dtype=np.float64).reshape(-1, 3)
            except ValueError:
                bad = next(v for v in values if not _is_number(v))
                raise SnapwrightError(f"image {image_id} keypoints: {bad!r} is not a number",
                                      where(path, points_number)) from None
            if not np.all(np.isfinite(table[:, :2])) or np.any(table[:, 2] != np.round(table[:, 2])):
                raise SnapwrightError(f"image {image_id} keypoints: non-finite pixel or non-integer point id",
                                      where(path, points_number))
            kp["x"], kp["y"], kp["point"] = table[:, 0], table[:, 1], table[:, 2].astype(np.int64)
        keypoints[image_id] = kp
        shots[image_id] = _shot(image_id, fields[9].strip(), cameras[camera_id], pose[:4], pose[4:],
                                pictures, where(path, number))

    path = folder / "points3D.txt"
    point_ids, xyz, rgb, tracks, sources = [], [], [], [], []
    seen_ids: set[int] = set()
    for number, line in _data_lines(path):
        if not line:
            continue
        fields = line.split()
        need(fields, 8, path, number, "a point line (POINT3D_ID X Y Z R G B ERROR TRACK...)")
        (point_id,) = ints(fields[:1], path, number, "point id")
        xyz.append(floats(fields[1:4], path, number, f"point {point_id} position"))
        colour = ints(fields[4:7], path, number, f"point {point_id} colour")
        if not all(0 <= c <= 255 for c in colour):
            raise SnapwrightError(f"point {point_id}: colour {colour} is outside 0..255", where(path, number))
        floats(fields[7:8], path, number, f"point {point_id} error")
        track = ints(fields[8:], path, number, f"point {point_id} track")
        if len(track) % 2:
            raise SnapwrightError(f"point {point_id}: the track holds (IMAGE_ID POINT2D_IDX) pairs, found "
                                  f"{len(track)} values (truncated line?)", where(path, number))
        if point_id in seen_ids:
            raise SnapwrightError(f"point id {point_id} appears twice", where(path, number))
        seen_ids.add(point_id)
        point_ids.append(point_id)
        rgb.append(colour)
        tracks.append(list(zip(track[0::2], track[1::2])))
        sources.append(where(path, number))
    return _assemble(shots, keypoints, point_ids, xyz, rgb, tracks, sources, folder)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _observation_layout(network: Network):
    """Per shot, its keypoints (x, y, point id) in point order; per point, its track of
    (image id, keypoint index). Point ids are 1-based positions in ``network.points``."""
    point_index, shot_ids, xy = network.observation_table()
    order = np.lexsort((np.arange(len(shot_ids)), shot_ids))      # by shot, then point order
    local = np.empty(len(shot_ids), dtype=np.int64)
    keypoints = {}
    if len(order):
        sorted_ids = shot_ids[order]
        starts = np.flatnonzero(np.r_[True, sorted_ids[1:] != sorted_ids[:-1]])
        ends = np.r_[starts[1:], len(order)]
        for start, end in zip(starts, ends):
            rows = order[start:end]
            local[rows] = np.arange(end - start)
            keypoints[int(sorted_ids[start])] = (xy[rows], point_index[rows] + 1)
    return point_index, shot_ids, local, keypoints


def _cameras_of(network: Network) -> dict[int, Camera]:
    cameras: dict[int, Camera] = {}
    for shot in network.shots.values():
        known = cameras.setdefault(shot.camera.id, shot.camera)
        if known != shot.camera:
            raise SnapwrightError(f"two different cameras share the id {shot.camera.id}", network.source or None)
    return cameras


def _check_writable(network: Network) -> None:
    unknown = {shot for seen in network.observations for shot, _, _ in seen} - set(network.shots)
    if unknown:
        raise SnapwrightError(f"observations refer to shots {sorted(unknown)[:5]} the network does not have",
                              network.source or None)


def _folder_for_writing(folder: str | os.PathLike) -> Path:
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SnapwrightError(f"cannot make the folder ({exc.strerror or exc})", folder) from None
    return folder


def write_colmap_text(network: Network, folder: str | os.PathLike) -> Path:
    """Write ``network`` as a COLMAP text model (cameras.txt, images.txt, points3D.txt) into
    ``folder`` (made if missing). Point ids are 1..N in ``network.points`` order; each point's
    ERROR is its mean reprojection error. Returns the folder."""
    folder = _folder_for_writing(folder)
    _check_writable(network)
    cameras = _cameras_of(network)
    point_index, shot_ids, local, keypoints = _observation_layout(network)
    point_errors = network.point_errors()
    try:
        with open(folder / "cameras.txt", "w", encoding="utf-8") as out:
            out.write("# Camera list with one line of data per camera:\n"
                      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                      f"# Number of cameras: {len(cameras)}\n")
            for camera in sorted(cameras.values(), key=lambda c: c.id):
                out.write(f"{camera.id} {camera.model} {camera.width} {camera.height} "
                          + " ".join(repr(float(p)) for p in camera.params) + "\n")
        with open(folder / "images.txt", "w", encoding="utf-8") as out:
            out.write("# Image list with two lines of data per image:\n"
                      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
                      f"# Number of images: {len(network.shots)}, mean observations per image: "
                      f"{len(shot_ids) / max(1, len(network.shots)):.6g}\n")
            for shot in sorted(network.shots.values(), key=lambda s: s.id):
                q = matrix_to_quaternion(shot.R)
                values = " ".join(repr(float(v)) for v in (*q, *shot.t))
                out.write(f"{shot.id} {values} {shot.camera.id} {shot.name}\n")
                xy, ids = keypoints.get(shot.id, (np.zeros((0, 2)), np.zeros(0, dtype=np.int64)))
                out.write(" ".join(f"{float(x)!r} {float(y)!r} {int(i)}" for (x, y), i in zip(xy, ids)) + "\n")
        tracks = _tracks(point_index, shot_ids, local, len(network.points))
        with open(folder / "points3D.txt", "w", encoding="utf-8") as out:
            out.write("# 3D point list with one line of data per point:\n"
                      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                      f"# Number of points: {len(network.points)}, mean track length: "
                      f"{len(shot_ids) / max(1, len(network.points)):.6g}\n")
            colors = _colors(network)
            for k, (point, colour, error, track) in enumerate(zip(network.points, colors, point_errors, tracks)):
                error = -1.0 if not np.isfinite(error) else float(error)
                out.write(f"{k + 1} {float(point[0])!r} {float(point[1])!r} {float(point[2])!r} "
                          f"{int(colour[0])} {int(colour[1])} {int(colour[2])} {error!r}"
                          + "".join(f" {i} {j}" for i, j in track) + "\n")
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror or exc})", folder) from None
    return folder


def _colors(network: Network) -> np.ndarray:
    if network.colors is None:
        return np.full((len(network.points), 3), 128, dtype=np.uint8)
    return np.asarray(network.colors, dtype=np.uint8).reshape(-1, 3)


def _tracks(point_index, shot_ids, local, count: int) -> list[list[tuple[int, int]]]:
    tracks: list[list[tuple[int, int]]] = [[] for _ in range(count)]
    for p, s, i in zip(point_index.tolist(), shot_ids.tolist(), local.tolist()):
        tracks[p].append((s, i))
    return tracks


# -- binary --------------------------------------------------------------------------------------
class _Reader:
    """Little-endian fields from a file's bytes, with the offset in truncation messages."""

    def __init__(self, path: Path) -> None:
        if not path.is_file():
            raise SnapwrightError("no such file", path)
        try:
            self.data = path.read_bytes()
        except OSError as exc:
            raise SnapwrightError(f"cannot read ({exc.strerror or exc})", path) from None
        self.path = path
        self.offset = 0

    def take(self, fmt: str):
        size = struct.calcsize("<" + fmt)
        if self.offset + size > len(self.data):
            raise SnapwrightError(f"truncated: ends at byte {len(self.data)} inside a record starting at byte "
                                  f"{self.offset}", self.path)
        values = struct.unpack_from("<" + fmt, self.data, self.offset)
        self.offset += size
        return values

    def array(self, dtype: np.dtype, count: int) -> np.ndarray:
        size = dtype.itemsize * count
        if count < 0 or self.offset + size > len(self.data):
            raise SnapwrightError(f"truncated: {count} records of {dtype.itemsize} bytes do not fit after byte "
                                  f"{self.offset}", self.path)
        values = np.frombuffer(self.data, dtype=dtype, count=count, offset=self.offset)
        self.offset += size
        return values

    def name(self) -> str:
        end = self.data.find(b"\0", self.offset)
        if end < 0:
            raise SnapwrightError(f"truncated: an image name starting at byte {self.offset} has no end", self.path)
        text = self.data[self.offset:end].decode("utf-8", errors="replace")
        self.offset = end + 1
        return text

    def done(self) -> None:
        if self.offset != len(self.data):
            raise SnapwrightError(f"{len(self.data) - self.offset} bytes left over after the last record "
                                  f"(not a COLMAP model of this version?)", self.path)


def _finite(values, source: str, what: str) -> None:
    if not np.all(np.isfinite(values)):
        raise SnapwrightError(f"{what} is not finite", source)


def read_colmap_binary(folder: str | os.PathLike, images: str | os.PathLike | None = None) -> Network:
    """cameras.bin, images.bin and points3D.bin of ``folder``."""
    folder = Path(folder)
    pictures = _images_folder(folder, images)

    data = _Reader(folder / "cameras.bin")
    cameras: dict[int, Camera] = {}
    (count,) = data.take("Q")
    for _ in range(count):
        at = f"{folder / 'cameras.bin'} (byte {data.offset})"
        camera_id, model_id, width, height = data.take("iiQQ")
        if model_id not in MODEL_IDS:
            raise SnapwrightError(f"camera {camera_id}: unknown camera model id {model_id}", at)
        model, n = MODEL_IDS[model_id]
        if model not in CAMERA_MODELS:
            raise SnapwrightError(f"camera {camera_id}: camera model {model!r} is not supported; use one of "
                                  f"{', '.join(CAMERA_MODELS)}", at)
        params = data.take("d" * n)
        _finite(params, at, f"camera {camera_id} parameters")
        if camera_id in cameras:
            raise SnapwrightError(f"camera id {camera_id} appears twice", at)
        cameras[camera_id] = _camera(camera_id, model, width, height, params, at)
    data.done()

    data = _Reader(folder / "images.bin")
    shots: dict[int, Shot] = {}
    keypoints: dict[int, np.ndarray] = {}
    (count,) = data.take("Q")
    for _ in range(count):
        at = f"{folder / 'images.bin'} (byte {data.offset})"
        image_id, *pose, camera_id = data.take("i7di")
        _finite(pose, at, f"image {image_id} pose")
        name = data.name()
        (n,) = data.take("Q")
        kp = data.array(_KEYPOINT, n)
        if camera_id not in cameras:
            raise SnapwrightError(f"image {image_id} uses camera {camera_id}, which cameras.bin does not have", at)
        if image_id in shots:
            raise SnapwrightError(f"image id {image_id} appears twice", at)
        keypoints[image_id] = kp
        shots[image_id] = _shot(image_id, name, cameras[camera_id], pose[:4], pose[4:], pictures, at)
    data.done()

    data = _Reader(folder / "points3D.bin")
    (count,) = data.take("Q")
    point_ids, xyz, rgb, tracks, sources = [], [], [], [], []
    seen_ids: set[int] = set()
    pair = np.dtype([("image", "<i4"), ("index", "<i4")])
    for _ in range(count):
        at = f"{folder / 'points3D.bin'} (byte {data.offset})"
        point_id, x, y, z, r, g, b, error, n = data.take("Q3d3BdQ")
        _finite((x, y, z), at, f"point {point_id} position")
        track = data.array(pair, n)
        if point_id in seen_ids:
            raise SnapwrightError(f"point id {point_id} appears twice", at)
        seen_ids.add(point_id)
        point_ids.append(point_id)
        xyz.append((x, y, z))
        rgb.append((r, g, b))
        tracks.append(list(zip(track["image"].tolist(), track["index"].tolist())))
        sources.append(at)
    data.done()
    return _assemble(shots, keypoints, point_ids, xyz, rgb, tracks, sources, folder)


def write_colmap_binary(network: Network, folder: str | os.PathLike) -> Path:
    """Write ``network`` as a COLMAP binary model (cameras.bin, images.bin, points3D.bin)."""
    folder = _folder_for_writing(folder)
    _check_writable(network)
    cameras = _cameras_of(network)
    point_index, shot_ids, local, keypoints = _observation_layout(network)
    try:
        with open(folder / "cameras.bin", "wb") as out:
            out.write(struct.pack("<Q", len(cameras)))
            for camera in sorted(cameras.values(), key=lambda c: c.id):
                out.write(struct.pack("<iiQQ", camera.id, MODEL_NUMBERS[camera.model], camera.width, camera.height))
                out.write(struct.pack("<" + "d" * len(camera.params), *camera.params))
        with open(folder / "images.bin", "wb") as out:
            out.write(struct.pack("<Q", len(network.shots)))
            for shot in sorted(network.shots.values(), key=lambda s: s.id):
                out.write(struct.pack("<i7di", shot.id, *matrix_to_quaternion(shot.R), *shot.t, shot.camera.id))
                out.write(shot.name.encode("utf-8") + b"\0")
                xy, ids = keypoints.get(shot.id, (np.zeros((0, 2)), np.zeros(0, dtype=np.int64)))
                kp = np.zeros(len(ids), dtype=_KEYPOINT)
                kp["x"], kp["y"], kp["point"] = xy[:, 0], xy[:, 1], ids
                out.write(struct.pack("<Q", len(kp)) + kp.tobytes())
        tracks = _tracks(point_index, shot_ids, local, len(network.points))
        errors = network.point_errors()
        with open(folder / "points3D.bin", "wb") as out:
            out.write(struct.pack("<Q", len(network.points)))
            for k, (point, colour, error, track) in enumerate(zip(network.points, _colors(network), errors, tracks)):
                error = float(error) if np.isfinite(error) else -1.0
                out.write(struct.pack("<Q3d3BdQ", k + 1, *point, *colour.tolist(), error, len(track)))
                out.write(np.asarray(track, dtype="<i4").reshape(-1, 2).tobytes())
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror or exc})", folder) from None
    return folder

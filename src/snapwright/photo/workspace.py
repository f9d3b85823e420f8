"""A project's photo network ready for the editor: what the shot routes of the server and the
``sketch_on_shot`` edit share.

Everything here works in the pixels of the undistorted PINHOLE shots (:mod:`snapwright.photo.undistort`):
the stored LSD segments are in them, the editor shows the undistorted photo, and sketched corners
come back in them. Prepared segments per shot, the segment cloud for scoring and downscaled JPEGs
are kept in memory once made (the network does not change while a project is open; the segment
cloud is made again when the model's segments change, e.g. after a split or its undo).
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.photo.cache import NetworkCache
from snapwright.photo.guidance import Guidance, guidance
from snapwright.photo.network import Shot
from snapwright.photo.single_shot import DEFAULT_THRESHOLD, SegmentCloud, SegmentScores, prepare_segment_cloud, \
    score_segments
from snapwright.photo.sketch import PreparedSegments, SketchSnap, prepare_segments, snap_sketch
from snapwright.photo.undistort import read_image, undistort_image, undistort_shot

IMAGE_CACHE = 48          # downscaled JPEGs kept in memory
JPEG_QUALITY = 88


class PhotoWorkspace:
    """The network of one open project with its undistorted shots. Thread-safe for the server."""

    def __init__(self, cache: NetworkCache) -> None:
        self.cache = cache
        self.shots: dict[int, Shot] = {sid: undistort_shot(shot) for sid, shot in cache.network.shots.items()}
        self._originals = cache.network.shots
        self._prepared: dict[int, PreparedSegments] = {}
        self._cloud: tuple[str, SegmentCloud, np.ndarray] | None = None
        self._images: OrderedDict[tuple[int, int | None], bytes] = OrderedDict()
        self._lock = threading.Lock()

    # -- shots ---------------------------------------------------------------------------------
    def summary(self) -> list[dict]:
        """Every shot: id, name, size, camera centre and viewing direction, neighbours, image at hand."""
        out = []
        for sid in sorted(self.shots):
            shot = self.shots[sid]
            out.append({"id": sid, "name": shot.name, "width": shot.camera.width, "height": shot.camera.height,
                        "center": shot.center.tolist(), "direction": shot.direction.tolist(),
                        "neighbours": self.cache.neighbours_of(sid),
                        "image": shot.image is not None and shot.image.is_file()})
        return out

    def camera(self, sid: int, near: float, far: float) -> dict:
        """What a three.js camera needs to show exactly what the undistorted shot shows: the
        camera-to-world matrix in three.js's convention (looking along -z, y up), row-major; the
        OpenGL projection for ``near`` / ``far`` with the principal point's offset, row-major,
        mapping the image's edges to the NDC square; intrinsics, vertical fov and aspect."""
        shot = self.shots[sid]
        K, width, height = shot.camera.K, shot.camera.width, shot.camera.height
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        right, down, forward = shot.R                      # rows: the camera's axes in the world
        world = np.eye(4)
        world[:3, 0], world[:3, 1], world[:3, 2], world[:3, 3] = right, -down, -forward, shot.center
        # pixel u in [0, W] (centres at +0.5) to NDC x in [-1, 1]; image y runs down, NDC y up
        projection = np.array([
            [2 * fx / width, 0.0, 1 - 2 * cx / width, 0.0],
            [0.0, 2 * fy / height, 2 * cy / height - 1, 0.0],
            [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)],
            [0.0, 0.0, -1.0, 0.0]])
        return {"id": sid, "position": shot.center.tolist(), "forward": forward.tolist(), "up": (-down).tolist(),
                "right": right.tolist(), "matrix_world": world.tolist(), "projection": projection.tolist(),
                "near": near, "far": far, "width": width, "height": height, "fx": fx, "fy": fy, "cx": cx, "cy": cy,
                "fov": float(np.degrees(2 * np.arctan(height / (2 * fy)))), "aspect": width / height,
                "principal_offset": [2 * cx / width - 1, 1 - 2 * cy / height]}

    def image_jpeg(self, sid: int, max_side: int | None) -> bytes:
        """The undistorted photo as JPEG, shrunk so its longer side is at most ``max_side``."""
        import cv2

        key = (sid, max_side)
        with self._lock:
            if key in self._images:
                self._images.move_to_end(key)
                return self._images[key]
        image, _ = undistort_image(self._originals[sid], read_image(self._originals[sid]))
        if max_side is not None and max(image.shape[:2]) > max_side:
            scale = max_side / max(image.shape[:2])
            size = (max(1, round(image.shape[1] * scale)), max(1, round(image.shape[0] * scale)))
            image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        ok, encoded = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            raise SnapwrightError("could not be encoded as JPEG", f"shot {sid}")
        data = encoded.tobytes()
        with self._lock:
            self._images[key] = data
            while len(self._images) > IMAGE_CACHE:
                self._images.popitem(last=False)
        return data

    # -- segments, snapping, planes ------------------------------------------------------------
    def segments(self, sid: int) -> np.ndarray:
        """(L, 5) LSD segments x1 y1 x2 y2 width of the shot, undistorted pixels."""
        return self.cache.shot_segments(sid)

    def snap(self, sid: int, points: np.ndarray) -> SketchSnap:
        """The sketch's edges snapped to the shot's segments."""
        with self._lock:
            if sid not in self._prepared:
                self._prepared[sid] = prepare_segments(self.segments(sid))
            prepared = self._prepared[sid]
        camera = self.shots[sid].camera
        return snap_sketch(points, prepared, (camera.width, camera.height))

    def segment_cloud(self, points: np.ndarray, labels: np.ndarray, segments: dict) -> tuple[SegmentCloud, np.ndarray]:
        """The project's cloud grouped by segment, and the model's segment id of each row (the model's
        ids need not run 0..S-1). Made again when the segment records change."""
        ids = np.array(sorted(segments), dtype=np.int64)
        key = json.dumps([segments[i] for i in ids.tolist()], sort_keys=True)
        with self._lock:
            if self._cloud is not None and self._cloud[0] == key:
                return self._cloud[1], self._cloud[2]
        labels = np.asarray(labels, dtype=np.int64)
        rows = np.full(len(labels), -1, dtype=np.int64)
        known = np.isin(labels, ids)
        rows[known] = np.searchsorted(ids, labels[known])
        planes = np.array([[*segments[i]["normal"], segments[i]["offset"]] for i in ids.tolist()]).reshape(-1, 4)
        cloud = prepare_segment_cloud(points, rows, planes)
        with self._lock:
            self._cloud = (key, cloud, ids)
        return cloud, ids

    def candidates(self, sid: int, points: np.ndarray, cloud: tuple[SegmentCloud, np.ndarray] | None,
                   threshold: float = DEFAULT_THRESHOLD) -> tuple[list[dict], Guidance, SegmentScores | None]:
        """The accepted segments for a polygon sketched on the shot, best first ({segment (the
        model's id), h, m, n, r, normal, offset}), the guidance indicator and the raw scores
        (None without a segmented cloud)."""
        if cloud is None:
            return [], guidance(shots=1), None
        segment_cloud, ids = cloud
        scores = score_segments(self.shots[sid], points, segment_cloud, threshold=threshold)
        ranked = [{**entry, "segment": int(ids[entry["segment"]]),
                   "normal": segment_cloud.planes[entry["segment"], :3].tolist(),
                   "offset": float(segment_cloud.planes[entry["segment"], 3])} for entry in scores.ranked()]
        return ranked, guidance(scores=scores), scores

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
from snapwright.photo.suggest import Suggestion, provisional_corners, suggest_polygons
from snapwright.photo.triangulate import triangulate_polygon
from snapwright.photo.undistort import read_image, undistort_image, undistort_shot

IMAGE_CACHE = 48          # downscaled JPEGs kept in memory
PHOTO_CACHE = 6           # undistorted full-size photos kept in memory (suggestions read two a request)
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
        self._photos: OrderedDict[int, np.ndarray] = OrderedDict()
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
        image = self.photo(sid)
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

    def photo(self, sid: int) -> np.ndarray:
        """The undistorted photo of shot ``sid`` at full size (BGR or grey, as read)."""
        with self._lock:
            if sid in self._photos:
                self._photos.move_to_end(sid)
                return self._photos[sid]
        image, _ = undistort_image(self._originals[sid], read_image(self._originals[sid]))
        with self._lock:
            self._photos[sid] = image
            while len(self._photos) > PHOTO_CACHE:
                self._photos.popitem(last=False)
        return image

    # -- segments, snapping, planes ------------------------------------------------------------
    def segments(self, sid: int) -> np.ndarray:
        """(L, 5) LSD segments x1 y1 x2 y2 width of the shot, undistorted pixels."""
        return self.cache.shot_segments(sid)

    def prepared(self, sid: int) -> PreparedSegments:
        """The shot's segments prepared for snapping, made once."""
        with self._lock:
            if sid not in self._prepared:
                self._prepared[sid] = prepare_segments(self.segments(sid))
            return self._prepared[sid]

    def snap(self, sid: int, points: np.ndarray) -> SketchSnap:
        """The sketch's edges snapped to the shot's segments and refined on its photo (read once and
        kept, as for the editor's view; without an image file, on the segments alone)."""
        camera = self.shots[sid].camera
        shot = self._originals[sid]
        photo = self.photo(sid) if shot.image is not None and shot.image.is_file() else None
        return snap_sketch(points, self.prepared(sid), (camera.width, camera.height), image=photo)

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
                   threshold: float = DEFAULT_THRESHOLD, shots: int = 1, existing_plane: bool = False
                   ) -> tuple[list[dict], Guidance, SegmentScores | None]:
        """The accepted segments for a polygon sketched on the shot, best first ({segment (the
        model's id), h, m, n, r, normal, offset}), the guidance indicator for the polygon defined
        in ``shots`` shots (on an existing polygon's plane: ``existing_plane``) and the raw scores
        (None without a segmented cloud)."""
        if cloud is None:
            return [], guidance(shots=shots, existing_plane=existing_plane), None
        segment_cloud, ids = cloud
        scores = score_segments(self.shots[sid], points, segment_cloud, threshold=threshold)
        ranked = [{**entry, "segment": int(ids[entry["segment"]]),
                   "normal": segment_cloud.planes[entry["segment"], :3].tolist(),
                   "offset": float(segment_cloud.planes[entry["segment"], 3])} for entry in scores.ranked()]
        return ranked, guidance(shots=shots, scores=scores, existing_plane=existing_plane), scores

    # -- multi-shot sketching: the views so far and suggestions in a further shot --------------
    def views(self, views: list[tuple[int, np.ndarray]], sketched: bool = False
              ) -> tuple[list[Shot], list[np.ndarray]]:
        """The shots and sketches of ``views`` [(shot id, (K, 2) pixels)], checked: known shots,
        each once, the same number of corners in each. Refusals name ``views[k]``, or with
        ``sketched`` (the first view is a request's own sketch) ``points`` and ``views[k - 1]``."""
        def name(k: int, field: str) -> str:
            if sketched:
                return ("shot" if field == "shot" else "points") if k == 0 else f"views[{k - 1}].{field}"
            return f"views[{k}].{field}"

        shots, sketches = [], []
        for k, (sid, pixels) in enumerate(views):
            if sid not in self.shots:
                raise SnapwrightError(f"no shot with id {sid}", name(k, "shot"))
            if any(shot.id == sid for shot in shots):
                raise SnapwrightError(f"shot {sid} is given twice", name(k, "shot"))
            if len(pixels) != len(views[0][1]):
                raise SnapwrightError(f"has {len(pixels)} corners, the first view {len(views[0][1])}",
                                      name(k, "points"))
            shots.append(self.shots[sid])
            sketches.append(pixels)
        return shots, sketches

    def provisional(self, views: list[tuple[int, np.ndarray]], plane=None,
                    cloud: tuple[SegmentCloud, np.ndarray] | None = None) -> tuple[np.ndarray, bool]:
        """(K, 3) corners of the polygon of ``views`` [(shot id, pixels)] to project into a further
        shot, and whether they lie on a real plane (see :func:`suggest_polygons`): on ``plane`` when
        given (an existing polygon's or the best segment's, 6.4.3 / 6.4.2); else triangulated when
        the polygon is in two or more shots (6.4.1); else on the plane of the segment around it in
        the cloud (:func:`surrounding_plane`: a window's wall, where the window has no points of its
        own or its segment would have been accepted); else, without such a segment, on a plane
        facing the first shot at the depth of the near points around it (:meth:`_depth_near`)."""
        shots, sketches = self.views(views)
        if plane is not None:
            return provisional_corners(shots[0], sketches[0], plane=plane), True
        if len(shots) >= 2:
            return triangulate_polygon(shots, sketches).corners, True
        around = None if cloud is None else surrounding_plane(shots[0], sketches[0], cloud[0])
        if around is not None:
            return provisional_corners(shots[0], sketches[0], plane=around), True
        return provisional_corners(shots[0], sketches[0], self._depth_near(shots[0], sketches[0])), False

    def _depth_near(self, shot: Shot, pixels: np.ndarray) -> float:
        """The lower quartile of the camera depths of the network's points that project into the
        polygon's bounding box grown by its size on every side (all points in front of the shot if
        none do): the near surface around the polygon, not what is seen past its edges."""
        projected, depth = shot.project(self.cache.network.points)
        near = (depth > 0) & _near_box(projected, pixels)
        chosen = depth[near] if near.any() else depth[depth > 0]
        if len(chosen) == 0:
            raise SnapwrightError("no point of the network lies in front of the shot: give a plane",
                                  f"shot {shot.name}")
        return float(np.percentile(chosen, 25))

    def suggest(self, target: int, views: list[tuple[int, np.ndarray]], plane=None,
                cloud: tuple[SegmentCloud, np.ndarray] | None = None) -> tuple[list[Suggestion], np.ndarray | None]:
        """Placements of the polygon of ``views`` (its first view is the source) in shot ``target``,
        best first (thesis 6.5.2), empty when nothing plausible is found; and the plain projection
        (K, 2) of its provisional corners there (what a sketch by hand is matched to; None when
        they lie behind the shot). ``plane`` and
        ``cloud`` (the segment cloud) as for :meth:`provisional`."""
        if target not in self.shots:
            raise SnapwrightError(f"no shot with id {target}", "shot")
        if any(sid == target for sid, _ in views):
            raise SnapwrightError(f"the polygon is already placed in shot {target}", "views")
        corners3d, on_plane = self.provisional(views, plane, cloud)
        source, pixels = views[0]
        projection, depth = self.shots[target].project(corners3d)
        if np.any(depth <= 0):
            return [], None         # behind the target shot: nothing to place, no projection
        found = suggest_polygons(self.shots[source], self.photo(source), pixels, corners3d, self.shots[target],
                                 self.photo(target), self.prepared(target), on_plane=on_plane)
        return found, projection


def _near_box(projected: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """(N,) whether each projected point lies in the polygon's bounding box grown by its size."""
    low, high = pixels.min(axis=0), pixels.max(axis=0)
    grow = high - low
    return np.all((projected >= low - grow) & (projected <= high + grow), axis=1)


def surrounding_plane(shot: Shot, pixels: np.ndarray, cloud: SegmentCloud) -> np.ndarray | None:
    """(4,) the plane of the segment with the most points in front of the shot that project near the
    polygon (its bounding box grown by its size) among those that face the shot and that every
    corner's ray meets in front of it within the segment's box grown by a tenth of its diagonal (a
    roof above a window, extended, would be met far from its points); None when none does."""
    if cloud.count == 0:
        return None
    projected, depth = shot.project(cloud.points)
    owner = np.repeat(np.arange(cloud.count), cloud.sizes)
    near = (depth > 0) & _near_box(projected, pixels)
    counts = np.bincount(owner[near], minlength=cloud.count)
    normals, offsets = cloud.planes[:, :3], cloud.planes[:, 3]
    rays = shot.ray(pixels)                                          # (K, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        along = (offsets - normals @ shot.center)[:, None] / (normals @ rays.T)   # (S, K) ray parameters
    hits = shot.center + along[:, :, None] * rays[None]                          # (S, K, 3)
    low, high = cloud.boxes[:, 0], cloud.boxes[:, 1]
    grow = (0.1 * np.linalg.norm(high - low, axis=1))[:, None, None]
    within = np.all((hits >= low[:, None] - grow) & (hits <= high[:, None] + grow), axis=(1, 2))
    usable = (normals @ shot.center - offsets > 0) & np.all(along > 0, axis=1) & within & (counts > 0)
    if not usable.any():
        return None
    return cloud.planes[int(np.argmax(np.where(usable, counts, -1)))]

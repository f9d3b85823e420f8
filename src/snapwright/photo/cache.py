"""A photo network kept in a project file, with what is computed on it at import: shot
neighbourhoods and the LSD segments of every shot.

In the store (:mod:`snapwright.model.store`): meta ``network`` (source, cameras, shots with pose
and image path, an observation summary, the detector settings) and arrays ``network_points``
(N, 3) float64, ``network_colors`` (N, 3) uint8, ``network_observations`` (M, 4) float64 rows
(point index, shot id, x, y), ``network_neighbour_ids`` (S,) int64 with ``network_neighbours``
(S, k) int64 shot ids (-1: none) and ``network_neighbour_distances`` (S, k), and
``network_segments`` (L, 5) float32 (x1 y1 x2 y2 width, undistorted pinhole pixels) with
``network_segment_shots`` (L,) int64. Images stay where they are: only their paths are stored.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from snapwright.photo.lines import MIN_LENGTH, shot_segments
from snapwright.photo.neighbours import shot_neighbours
from snapwright.photo.network import Camera, Network, Shot
from snapwright.photo.report import network_report

Advance = Callable[[int], None]


@dataclass
class NetworkCache:
    """A network with its neighbourhoods and per-shot segments, ready to store."""

    network: Network
    neighbour_ids: np.ndarray
    neighbours: np.ndarray
    neighbour_distances: np.ndarray
    segments: dict[int, np.ndarray] = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def shot_segments(self, shot_id: int) -> np.ndarray:
        return self.segments.get(shot_id, np.zeros((0, 5), dtype=np.float32))

    def neighbours_of(self, shot_id: int) -> list[int]:
        row = int(np.flatnonzero(self.neighbour_ids == shot_id)[0])
        return [int(i) for i in self.neighbours[row] if i >= 0]

    def write(self, store) -> None:
        """Into an open store, inside the caller's transaction."""
        network = self.network
        report = network_report(network)
        point_index, shot_ids, xy = network.observation_table()
        store.set_meta("network", {
            "source": network.source,
            "cameras": [{"id": c.id, "model": c.model, "width": c.width, "height": c.height,
                         "params": [float(p) for p in c.params]} for c in network.cameras.values()],
            "shots": [{"id": s.id, "name": s.name, "camera": s.camera.id, "R": s.R.tolist(), "t": s.t.tolist(),
                       "image": None if s.image is None else str(Path(s.image).resolve())}
                      for s in sorted(network.shots.values(), key=lambda s: s.id)],
            "observations": {"count": report["observations"],
                             "per_shot": {str(int(i)): int(n) for i, n in zip(*np.unique(shot_ids, return_counts=True))},
                             "mean_track_length": report["observations"] / max(1, report["points"]),
                             "reprojection_px": report["reprojection_px"], "conventions": report["conventions"]},
            "settings": self.settings,
        })
        store.put_array("network_points", network.points)
        if network.colors is not None:
            store.put_array("network_colors", np.asarray(network.colors, dtype=np.uint8))
        store.put_array("network_observations", np.column_stack([point_index, shot_ids, xy]).astype(np.float64))
        store.put_array("network_neighbour_ids", self.neighbour_ids)
        store.put_array("network_neighbours", self.neighbours)
        store.put_array("network_neighbour_distances", self.neighbour_distances)
        ids = sorted(self.segments)
        store.put_array("network_segments", np.concatenate([self.segments[i] for i in ids]) if ids
                        else np.zeros((0, 5), dtype=np.float32))
        store.put_array("network_segment_shots", np.concatenate(
            [np.full(len(self.segments[i]), i, dtype=np.int64) for i in ids]) if ids else np.zeros(0, dtype=np.int64))


def prepare_network(network: Network, *, neighbours: int = 8, max_side: int | None = None,
                    min_length: float = MIN_LENGTH, advance: Advance | None = None,
                    crop: tuple[int, int, int, int] | None = None) -> NetworkCache:
    """Neighbourhoods and LSD segments of every shot whose image is at hand (``advance(1)`` after
    each shot, for a progress bar). ``max_side`` and ``crop`` as for :func:`shot_segments`."""
    ids, near, distances = shot_neighbours(network, neighbours)
    segments = {}
    for shot in sorted(network.shots.values(), key=lambda s: s.id):
        if shot.image is not None:
            segments[shot.id] = shot_segments(shot, max_side=max_side, crop=crop, min_length=min_length)
        if advance:
            advance(1)
    settings = {"neighbours": int(near.shape[1]), "lsd_max_side": max_side, "lsd_min_length": min_length,
                "lsd_crop": None if crop is None else list(crop)}
    return NetworkCache(network, ids, near, distances, segments, settings)


def load_network(store) -> NetworkCache | None:
    """The network kept in ``store`` (a :class:`snapwright.model.store.Store`), or None."""
    meta = store.meta("network")
    if meta is None:
        return None
    cameras = {c["id"]: Camera(c["id"], c["model"], c["width"], c["height"], tuple(c["params"]))
               for c in meta["cameras"]}
    shots = {s["id"]: Shot(s["id"], s["name"], cameras[s["camera"]], np.array(s["R"]), np.array(s["t"]),
                           None if s["image"] is None else Path(s["image"])) for s in meta["shots"]}
    points = store.array("network_points")
    table = store.array("network_observations")
    observations: list[list[tuple[int, float, float]]] = [[] for _ in range(len(points))]
    for p, s, x, y in table.tolist():
        observations[int(p)].append((int(s), x, y))
    network = Network(shots, points, store.array("network_colors"), observations, source=meta["source"])
    all_segments, owners = store.array("network_segments"), store.array("network_segment_shots")
    segments = {int(i): all_segments[owners == i] for i in np.unique(owners)}
    return NetworkCache(network, store.array("network_neighbour_ids"), store.array("network_neighbours"),
                        store.array("network_neighbour_distances"), segments, meta.get("settings", {}))

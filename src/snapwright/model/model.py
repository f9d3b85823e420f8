"""The editable model: planes, polygons drawn in them, segments, and the state an edit can change.

Everything is kept as plain JSON-ready records so that an edit's before and after states can be
stored, compared and restored exactly (floats survive JSON unchanged: Python writes the shortest
repr that reads back to the same double). Records are values: an edit replaces a record by a new
one and never changes one in place, so before and after states can share what did not change
without copying.

Records, by kind:

- ``plane``: ``{"id", "normal": [x, y, z] (unit), "offset": d, "segment": k | -1}``; the frame is
  :class:`snapwright.model.Plane`'s (origin d n, axes from the normal alone).
- ``polygon``: ``{"id", "plane", "outer": [[u, v], ...] counter-clockwise, "holes": [[[u, v], ...]]
  clockwise, "parent": id | None, "label": str, "segment": k | -1, "side_of": id | None}``;
  ``side_of`` marks a side face extruded from a child polygon; a polygon placed from photos also
  has ``"information"``: [[3 x 3]] the inverse covariance (1 / m^2) of its corners as the photos
  fix them (photo.accuracy), which bounds how far the snap moves it (snap.bounds).
- ``segment``: ``{"id", "normal", "offset", "points": count}``: the plane fitted to a point-cloud
  segment, which polygons made from it are held near while snapping.
- ``texture``: keyed by polygon id: ``{"polygon", "version" (the blob id in the store's textures
  table), "origin", "u", "v" (3D: texel (i, j) is centred at origin + (i + 0.5) / t u +
  (j + 0.5) / t v), "texels_per_metre": t, "width", "height", "sources": [shot ids used],
  "shadows": bool (compensated), after a brush stroke also "unreached" (the stroke's texels its
  shot could not see)}``: the texture itself is an immutable blob, so undoing a texturing or a
  brush stroke points the record back at the old blob.
- ``state``: keyed by name: ``selection`` (``{"kind", "id"}`` or None), ``adjacency`` (matches of
  the last snap, see :mod:`snapwright.model.adjacency`), ``counters`` (next id per kind).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import shapely

from snapwright.model.plane import Plane
from snapwright.model.polygon import PlanarPolygon

KINDS = ("plane", "polygon", "segment", "texture", "state")


class Model:
    """The current records of every kind; change them through :class:`Change` so edits can be undone."""

    def __init__(self) -> None:
        self.records: dict[str, dict[Any, Any]] = {kind: {} for kind in KINDS}
        self.records["state"] = {"selection": None, "adjacency": None,
                                 "counters": {"plane": 0, "polygon": 0, "segment": 0}}
        self._planes: dict[int, tuple[tuple, Plane]] = {}   # frames cost a little: keep them per plane
        self._json: dict[tuple[str, int], tuple] = {}        # the API's view of each record, kept with it

    # -- records -------------------------------------------------------------------------------
    @property
    def planes(self) -> dict[int, dict]:
        return self.records["plane"]

    @property
    def polygons(self) -> dict[int, dict]:
        return self.records["polygon"]

    @property
    def segments(self) -> dict[int, dict]:
        return self.records["segment"]

    @property
    def textures(self) -> dict[int, dict]:
        return self.records["texture"]

    @property
    def state(self) -> dict[str, Any]:
        return self.records["state"]

    def get(self, kind: str, key) -> Any:
        return self.records[kind].get(key)

    def put(self, kind: str, key, record) -> None:
        """Set (or with None remove) one record; the record must not be changed afterwards."""
        if record is None and kind != "state":
            self.records[kind].pop(key, None)
        else:
            self.records[kind][key] = record

    def canonical(self) -> str:
        """The whole model as one JSON text with sorted keys: equal texts mean equal models."""
        return json.dumps({kind: {str(k): v for k, v in sorted(self.records[kind].items(), key=lambda i: str(i[0]))}
                           for kind in KINDS}, sort_keys=True)

    # -- geometry ------------------------------------------------------------------------------
    def plane(self, plane_id: int) -> Plane:
        record = self.planes[plane_id]
        key = (*record["normal"], record["offset"])
        cached = self._planes.get(plane_id)
        if cached is None or cached[0] != key:
            cached = (key, Plane(np.array(record["normal"]), float(record["offset"])))
            self._planes[plane_id] = cached
        return cached[1]

    def planar_polygon(self, polygon_id: int) -> PlanarPolygon:
        record = self.polygons[polygon_id]
        return PlanarPolygon(self.plane(record["plane"]), np.array(record["outer"], dtype=np.float64),
                             [np.array(h, dtype=np.float64) for h in record["holes"]],
                             int(record["segment"]), record["label"])

    def shape(self, polygon_id: int) -> shapely.Polygon:
        record = self.polygons[polygon_id]
        return shapely.Polygon(record["outer"], record["holes"])

    def rings_3d(self, polygon_id: int) -> list[np.ndarray]:
        record = self.polygons[polygon_id]
        plane = self.plane(record["plane"])
        return [plane.to_3d(np.array(r, dtype=np.float64)) for r in [record["outer"], *record["holes"]]]

    def reference_plane(self, polygon_id: int) -> np.ndarray | None:
        """(4,) n, d of the segment the polygon came from, or None when it has no data behind it."""
        segment = self.segments.get(self.polygons[polygon_id]["segment"])
        if segment is None:
            return None
        return np.r_[segment["normal"], segment["offset"]]

    def placement_information(self, polygon_id: int) -> np.ndarray | None:
        """(3, 3) how well the photos fix a polygon placed from them (inverse covariance), or None."""
        information = self.polygons[polygon_id].get("information")
        return None if information is None else np.asarray(information, dtype=np.float64)

    def polygons_on(self, plane_id: int) -> list[int]:
        return [i for i, p in self.polygons.items() if p["plane"] == plane_id]

    def children(self, polygon_id: int) -> list[int]:
        return [i for i, p in self.polygons.items() if p["parent"] == polygon_id]

    # -- the API's view ------------------------------------------------------------------------
    def to_json(self, closed: bool) -> dict:
        """The model as the API gives it (GET /api/model); the entries are shared: read, do not change."""
        planes = [self._plane_json(k) for k in sorted(self.planes)]
        polygons = [self._polygon_json(k) for k in sorted(self.polygons)]
        segments = [{"id": k, **s} for k, s in sorted(self.segments.items())]
        textures = [record for _, record in sorted(self.textures.items())]
        return {"planes": planes, "polygons": polygons, "segments": segments, "labels": self.labels(),
                "textures": textures, "selection": self.state["selection"], "closed": bool(closed)}

    def labels(self) -> dict[str, str]:
        """Every polygon's label (JSON keys: ids as text): its own, else what an export would give it."""
        from snapwright.export.semantics import derived_labels

        faces = {k: self._face(k) for k in self.polygons}
        if not faces:
            return {}
        lows = np.array([[f.low, f.high] for f in faces.values()])
        corners = np.concatenate([self._json[("face", k)][2] for k in faces])
        diagonal = float(np.linalg.norm(np.ptp(corners, axis=0)))
        labels = derived_labels(faces, float(lows.min()), diagonal)
        return {str(k): label for k, label in labels.items()}

    def _face(self, k: int):
        """What the labelling rules need of polygon ``k``, kept with its record and plane."""
        from snapwright.export.semantics import Face
        from snapwright.geometry import newell_normal

        record = self.polygons[k]
        plane_record = self.planes[record["plane"]]
        cached = self._json.get(("face", k))
        if cached is None or cached[0] is not record or cached[1] is not plane_record:
            rings = self.rings_3d(k)
            corners = np.concatenate(rings)
            face = Face(newell_normal(rings[0]), float(corners[:, 2].min()), float(corners[:, 2].max()),
                        record["parent"], record["side_of"], record["label"])
            cached = (record, plane_record, corners, face)
            self._json[("face", k)] = cached
        return cached[3]

    # records are never changed in place, so an entry made for the same record objects still holds
    def _plane_json(self, k: int) -> dict:
        record = self.planes[k]
        cached = self._json.get(("plane", k))
        if cached is None or cached[0] is not record:
            plane = self.plane(k)
            cached = (record, {"id": k, "normal": record["normal"], "offset": record["offset"],
                               "segment": record["segment"], "origin": plane.origin.tolist(),
                               "u": plane.u.tolist(), "v": plane.v.tolist()})
            self._json[("plane", k)] = cached
        return cached[1]

    def _polygon_json(self, k: int) -> dict:
        record = self.polygons[k]
        plane_record = self.planes[record["plane"]]
        cached = self._json.get(("polygon", k))
        if cached is None or cached[0] is not record or cached[1] is not plane_record:
            rings = self.rings_3d(k)
            cached = (record, plane_record,
                      {"id": k, "plane": record["plane"], "outer": record["outer"], "holes": record["holes"],
                       "vertices3d": rings[0].tolist(), "holes3d": [r.tolist() for r in rings[1:]],
                       "parent": record["parent"], "label": record["label"], "segment": record["segment"],
                       "side_of": record["side_of"]})
            self._json[("polygon", k)] = cached
        return cached[2]


class Change:
    """The records one edit touches, each with its state before and after.

    An edit writes through :meth:`put`; :meth:`diff` is what the history stores, and applying its
    ``before`` sides restores the model exactly.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        self.touched: dict[tuple[str, Any], list] = {}
        self.relabelled: list[list] = []   # [point indices, segment before, segment after]

    def relabel(self, points: np.ndarray, before: int, after: int) -> None:
        """Move cloud points from one segment to another (the project applies it to its cloud)."""
        self.relabelled.append([np.asarray(points, dtype=np.int64).tolist(), int(before), int(after)])

    def put(self, kind: str, key, record) -> None:
        entry = (kind, key)
        if entry not in self.touched:
            self.touched[entry] = [self.model.get(kind, key), None]
        self.model.put(kind, key, record)
        self.touched[entry][1] = record

    def new_id(self, kind: str) -> int:
        counters = dict(self.model.state["counters"])
        new = counters[kind]
        counters[kind] = new + 1
        self.put("state", "counters", counters)
        return new

    def rollback(self) -> None:
        for (kind, key), (before, _) in self.touched.items():
            self.model.put(kind, key, before)
        self.touched.clear()
        self.relabelled.clear()

    def diff(self) -> dict:
        """{"records": [[kind, key, before, after], ...] (records that ended as they began left out),
        "relabel": [[points, before, after], ...]}."""
        return {"records": [[kind, key, before, after] for (kind, key), (before, after) in self.touched.items()
                            if not _same(before, after)], "relabel": self.relabelled}

    def changed(self, kind: str) -> set:
        return {key for (k, key), (before, after) in self.touched.items() if k == kind and not _same(before, after)}


def _same(before, after) -> bool:
    """Equal as stored: Python's == takes -0.0 for 0.0 and 1 for 1.0, their JSON texts differ."""
    return before is after or json.dumps(before, sort_keys=True) == json.dumps(after, sort_keys=True)


def apply_diff(model: Model, diff: dict, forward: bool) -> None:
    """Put every record's after state (``forward``) or before state (the cloud's labels are the
    project's to change)."""
    entries = diff["records"] if forward else reversed(diff["records"])
    for kind, key, before, after in entries:
        model.put(kind, _key(kind, key), after if forward else before)


def _key(kind: str, key):
    """Keys read back from JSON: numbers for entities, names for state."""
    return key if kind == "state" else int(key)

"""Snapping the editable model: the soup view of its polygons, matches that outlive an edit, re-snap.

The optimizer (:mod:`snapwright.snap`) numbers vertices 0..V-1 over the whole soup; an edit
renumbers them. Matches are therefore kept in the model by stable names, (polygon id, ring,
position), so that after an edit the matches away from it carry over and only the neighbourhood
of what changed is searched, pruned and optimized again (thesis section 5.6.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from snapwright.geometry import closed_by_index
from snapwright.io.mesh import PolygonMesh
from snapwright.model.model import Change, Model
from snapwright.model.ops import place_polygon
from snapwright.snap.close import weld_soup
from snapwright.snap.optimize import Weights
from snapwright.snap.search import Matches
from snapwright.snap.snapping import SnapSettings, resnap, search_and_prune
from snapwright.snap.soup import Soup

# a polygon the optimizer moved by less than this share of r_max is left exactly as it was
STILL = 1e-9


@dataclass(frozen=True)
class ModelSoup:
    soup: Soup
    ids: list[int]                # polygon id of each soup polygon
    vertex_names: np.ndarray      # (V, 3) polygon id, ring, position of each soup vertex

    @classmethod
    def of(cls, model: Model, ids: list[int] | None = None) -> "ModelSoup":
        """The soup of the model's polygons (or of those ``ids``, in that order)."""
        ids = sorted(model.polygons) if ids is None else list(ids)
        soup = Soup.from_polygons([model.planar_polygon(i) for i in ids],
                                  [model.reference_plane(i) for i in ids],
                                  [model.placement_information(i) for i in ids])
        first_ring = np.zeros(len(soup.ring_polygon), dtype=np.int64)
        ring_start = np.zeros(len(soup.ring_polygon), dtype=np.int64)
        seen: dict[int, int] = {}
        for ring, polygon in enumerate(soup.ring_polygon.tolist()):
            first_ring[ring] = seen.setdefault(polygon, ring)
        starts = np.flatnonzero(np.r_[True, soup.ring[1:] != soup.ring[:-1]]) if soup.vertex_count else []
        ring_start[soup.ring[starts]] = starts
        names = np.column_stack([np.asarray(ids, dtype=np.int64)[soup.polygon] if ids else np.zeros(0, np.int64),
                                 soup.ring - first_ring[soup.ring],
                                 np.arange(soup.vertex_count) - ring_start[soup.ring]])
        return cls(soup, ids, names.reshape(-1, 3))

    def index_of(self) -> dict[tuple[int, int, int], int]:
        return {tuple(name): v for v, name in enumerate(self.vertex_names.tolist())}

    def encode(self, matches: Matches) -> dict:
        """The matches by stable vertex names (JSON-ready)."""
        names, ids = self.vertex_names, np.asarray(self.ids, dtype=np.int64)
        return {"vv": np.hstack([names[matches.vv[:, 0]], names[matches.vv[:, 1]]]).tolist(),
                "ve": np.hstack([names[matches.ve[:, 0]], names[matches.ve[:, 1]]]).tolist(),
                "vf": np.column_stack([names[matches.vf[:, 0]], ids[matches.vf[:, 1]]]).tolist()}

    def decode(self, stored: dict | None, dropped: set[int]) -> Matches:
        """Stored matches in this soup's numbering, less those involving ``dropped`` polygons."""
        if not stored:
            return Matches()
        index = self.index_of()
        polygon_index = {pid: i for i, pid in enumerate(self.ids)}

        def vertex(name) -> int | None:
            return None if name[0] in dropped else index.get(tuple(name))

        def pairs(rows, second) -> np.ndarray:
            kept = []
            for row in rows:
                a, b = vertex(row[:3]), second(row[3:])
                if a is not None and b is not None:
                    kept.append((a, b))
            return np.array(kept, dtype=np.int64).reshape(-1, 2)

        return Matches(pairs(stored["vv"], vertex), pairs(stored["ve"], vertex),
                       pairs(stored["vf"], lambda r: None if r[0] in dropped else polygon_index.get(r[0])))


def snap_settings(meta: dict) -> SnapSettings:
    weights = meta.get("weights", {})
    return SnapSettings(float(meta["r_max"]), float(meta["length_unit"]),
                        Weights(weights.get("snap", 1.0), weights.get("ref", 0.5), weights.get("perp", 0.01),
                                weights.get("cur", 0.1)))


def snap_after_edit(change: Change, changed: set[int], settings: SnapSettings, move: bool) -> bool:
    """Search, prune and (when ``move``) optimize again around the ``changed`` polygon ids.

    Only the neighbourhood takes part: polygons with a vertex within 2 r_max of a changed one
    (those may move) and the polygons matched to them (held where they are). Moved polygons are
    written back through ``change``; a polygon that shares its plane with others gets a plane of
    its own when it moves. The new matches there replace the old ones in the model's adjacency.
    Returns whether the model is closed now.
    """
    model = change.model
    whole = ModelSoup.of(model)
    stored = model.state["adjacency"] or {"vv": [], "ve": [], "vf": []}
    kept = whole.decode(stored, changed)
    nearby = _near(whole, [i for i, pid in enumerate(whole.ids) if pid in changed], 2 * settings.r_max)
    pairs = _polygon_pairs(whole, kept)
    partners = nearby | set(pairs[np.isin(pairs[:, 0], list(nearby)), 1].tolist())
    subset = sorted(whole.ids[i] for i in partners)
    view = whole if len(subset) == len(whole.ids) else ModelSoup.of(model, subset)
    soup = view.soup
    local = view.decode(stored, changed)
    index = np.array([i for i, pid in enumerate(view.ids) if pid in changed], dtype=np.int64)
    if move:
        before = soup.positions()
        matches = resnap(soup, local, index, settings).matches
        moved = np.linalg.norm(soup.positions() - before, axis=1)
        largest = np.zeros(soup.polygon_count)
        np.maximum.at(largest, soup.polygon, moved)
        normals, offsets = soup.normals(), soup.offsets()
        for i in np.flatnonzero(largest > STILL * settings.r_max):
            place_polygon(change, view.ids[i], normals[i], float(offsets[i]),
                          [soup.positions_of(r) for r in soup.rings_of(int(i))])
    else:
        matches = search_and_prune(soup, settings.r_max, np.isin(soup.polygon, index), local)[0]
    inside = set(subset)
    adjacency = view.encode(matches)
    for kind in ("vv", "ve", "vf"):
        adjacency[kind] += [row for row in stored[kind] if not (row[0] in inside and row[3] in inside)]
    change.put("state", "adjacency", adjacency)
    # moving keeps the rings' vertices: the whole soup's topology is the model's
    return closes(whole, whole.decode(adjacency, set()))


def coincident_matches(soup: Soup, tolerance: float) -> Matches:
    """Matches of a soup that is already welded: vertices of different polygons on one spot, and
    vertices lying on another polygon's edge (a T-junction the welding made conforming).

    A closed model read back from its own mesh keeps exactly its welds this way; the adjacency
    search would judge them afresh and, on real data with short edges, drop a few.
    """
    positions = soup.positions()
    tree = cKDTree(positions)
    pairs = tree.query_pairs(tolerance, output_type="ndarray")
    vv = pairs[soup.polygon[pairs[:, 0]] != soup.polygon[pairs[:, 1]]] if len(pairs) else np.zeros((0, 2), np.int64)
    start, end = positions, positions[soup.succ]
    half = np.linalg.norm(end - start, axis=1) / 2
    ve = []
    for edge, near in enumerate(tree.query_ball_point((start + end) / 2, half + tolerance, return_sorted=False)):
        near = np.asarray(near, dtype=np.int64)
        near = near[soup.polygon[near] != soup.polygon[edge]]
        if not len(near):
            continue
        along = end[edge] - start[edge]
        length2 = float(along @ along)
        t = (positions[near] - start[edge]) @ along / max(length2, 1e-300)
        gap = np.linalg.norm(positions[near] - start[edge] - t[:, None] * along, axis=1)
        inside = (gap <= tolerance) & (t * np.sqrt(length2) > tolerance) & ((1 - t) * np.sqrt(length2) > tolerance)
        ve += [(int(v), edge) for v in near[inside]]
    return Matches(vv.astype(np.int64), np.array(ve, dtype=np.int64).reshape(-1, 2), np.zeros((0, 2), np.int64))


def _near(view: ModelSoup, seeds: list[int], radius: float) -> set[int]:
    """Soup polygons with a vertex within ``radius`` of a vertex of the ``seeds`` polygons."""
    soup = view.soup
    if not seeds:
        return set()
    positions = soup.positions()
    mine = np.flatnonzero(np.isin(soup.polygon, seeds))
    hits = cKDTree(positions).query_ball_point(positions[mine], radius, return_sorted=False)
    vertices = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])
    return set(np.unique(soup.polygon[vertices]).tolist()) | set(seeds)


def _polygon_pairs(view: ModelSoup, matches: Matches) -> np.ndarray:
    """(K, 2) soup polygons joined by a match, both ways round."""
    soup = view.soup
    pairs = np.concatenate([soup.polygon[matches.vv], soup.polygon[matches.ve],
                            np.column_stack([soup.polygon[matches.vf[:, 0]], matches.vf[:, 1]])])
    return np.concatenate([pairs, pairs[:, ::-1]])


def closed(model: Model) -> bool:
    """Is the model watertight by its adjacency: every edge used twice once matched vertices are welded?"""
    view = ModelSoup.of(model)
    return closes(view, view.decode(model.state["adjacency"], set()))


def closes(view: ModelSoup, matches: Matches) -> bool:
    """Would welding ``matches`` make the soup watertight (every edge used twice)?"""
    if not view.ids:
        return False
    welded, rings = weld_soup(view.soup, matches)
    mesh = PolygonMesh(welded, [np.array(r) for polygon in rings for r in polygon if len(r) >= 3])
    return closed_by_index(mesh)

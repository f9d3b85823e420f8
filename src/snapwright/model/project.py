"""A project: the model, its cloud, its history and log in one file, and the edits on them.

:meth:`Project.apply` runs one operation (see :mod:`snapwright.model.ops`), re-snaps the
neighbourhood of what changed, and commits the change, its undo record and a log entry in one
transaction. :meth:`undo` and :meth:`redo` restore the stored before/after records exactly.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud
from snapwright.labels import LABELS
from snapwright.model.adjacency import ModelSoup, closed, closes, coincident_matches, snap_after_edit, snap_settings
from snapwright.model import PlanarPolygon
from snapwright.model.model import Change, Model, apply_diff
from snapwright.model.ops import OPERATIONS, EditContext, EditError, check_polygons, new_plane, new_polygon
from snapwright.model.openings import opening_hierarchy
from snapwright.model.store import Store
from snapwright.snap.close import weld_soup
from snapwright.snap.snapping import search_and_prune
from snapwright.texture.blobs import TextureBank

Progress = Callable[[str, float], None]
COINCIDENT = 1e-4   # x r_max: corners this close are one corner of a welded model


class Project:
    """An open project file. Not thread-safe on its own: the server holds :attr:`lock` around calls."""

    def __init__(self, store: Store) -> None:
        self.store = store
        self.model = store.load_model()
        self.lock = threading.RLock()
        self._cloud: dict[str, np.ndarray | None] | None = None
        self._tree: cKDTree | None = None
        self._closed = closed(self.model)
        self._photos = None      # the PhotoWorkspace once asked for; False: the project has no network
        self.textures = TextureBank(store)

    # -- opening and creating ------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike) -> "Project":
        return cls(Store(path))

    @classmethod
    def create(cls, path: str | os.PathLike, cloud: PointCloud, *, source: str | os.PathLike | None = None,
               embed_cloud: bool = True, progress: Progress | None = None, network=None, **params) -> "Project":
        """Reconstruct ``cloud`` (``params`` as for :func:`snapwright.reconstruct`) into a new project.

        ``network``, a :class:`snapwright.photo.cache.NetworkCache` whose points are ``cloud``, is
        kept in the project beside it (shots, observations, neighbourhoods, LSD segments)."""
        from snapwright.recon.pipeline import reconstruct

        if not embed_cloud and source is None:
            raise SnapwrightError("a cloud kept by reference needs the path of its file", "cloud")
        reconstruction = reconstruct(cloud, progress=progress, **params)
        if progress:
            progress("writing the project", 0.97)
        project = cls.from_reconstruction(path, cloud, reconstruction, params, source=source,
                                          embed_cloud=embed_cloud, network=network)
        if progress:
            progress("done", 1.0)
        return project

    @classmethod
    def from_reconstruction(cls, path: str | os.PathLike, cloud: PointCloud, reconstruction, params: dict,
                            *, source: str | os.PathLike | None = None, embed_cloud: bool = True,
                            network=None) -> "Project":
        """A project of a reconstruction already made from ``cloud`` with ``params``."""
        def fill(store: Store) -> None:
            _write_reconstruction(store, cloud, reconstruction, params, source, embed_cloud)
            if network is not None:
                network.write(store)
        return cls._new(path, fill)

    @classmethod
    def from_polygons(cls, path: str | os.PathLike, polygons: list[PlanarPolygon],
                      r_max: float | None = None, network=None) -> "Project":
        """A project holding a model made elsewhere (no cloud): each polygon on a plane of its own.

        ``r_max``, the largest gap snapping closes, defaults to 2% of the model's diagonal;
        ``network``, a :class:`snapwright.photo.cache.NetworkCache`, is kept beside the model (its
        photos texture it).
        """
        if not polygons:
            raise SnapwrightError("a model needs at least one polygon", path)
        corners = np.concatenate([p.exterior_3d() for p in polygons])
        diagonal = float(np.linalg.norm(corners.max(axis=0) - corners.min(axis=0)))
        if not diagonal > 0:
            raise SnapwrightError("the model has no extent", path)
        r_max = r_max or 0.02 * diagonal

        def fill(store: Store) -> None:
            store.set_meta("snap", _snap_meta(r_max, diagonal))
            _write_model(store, _initial_model([], polygons, r_max, search=True), {"polygons": len(polygons)}, 0.0)
            if network is not None:
                network.write(store)
        return cls._new(path, fill)

    @classmethod
    def _new(cls, path: str | os.PathLike, fill: Callable[[Store], None]) -> "Project":
        path = Path(path)
        store = Store(path, create=True)
        try:
            with store.transaction():
                store.set_meta("snapping", True)
                store.set_meta("created", time.time())
                fill(store)
        except BaseException:
            store.close()
            for leftover in (path, Path(f"{path}-wal"), Path(f"{path}-shm")):
                leftover.unlink(missing_ok=True)
            raise
        return cls(store)

    def close(self) -> None:
        self.store.close()

    # -- what the project holds ----------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._closed

    def model_json(self) -> dict:
        return self.model.to_json(self._closed)

    def cloud(self) -> dict[str, np.ndarray | None]:
        """{"points" (N, 3) float64, "normals", "colors", "labels" (N,) int32}; loaded once."""
        if self._cloud is None:
            points = self.store.array("points")
            normals, colors = self.store.array("normals"), self.store.array("colors")
            if points is None and self.store.meta("cloud_path"):
                from snapwright.io import read_cloud

                referenced = read_cloud(self.store.meta("cloud_path"))
                points, normals, colors = referenced.points, referenced.normals, referenced.colors
            labels = self.store.array("labels")
            if points is not None and (labels is None or len(labels) != len(points)):
                raise SnapwrightError("its cloud and its segment labels do not match in length", self.store.path)
            self._cloud = {"points": points, "normals": normals, "colors": colors, "labels": labels}
        return self._cloud

    def photos(self):
        """The project's photo network as a :class:`snapwright.photo.workspace.PhotoWorkspace`, or None."""
        if self._photos is None:
            from snapwright.photo.cache import load_network
            from snapwright.photo.workspace import PhotoWorkspace

            cache = load_network(self.store)
            self._photos = False if cache is None else PhotoWorkspace(cache)
        return self._photos or None

    def texture(self, polygon: int, version: int | None = None) -> tuple[dict, tuple[int, bytes, bytes, dict]]:
        """Polygon ``polygon``'s texture record and the raw blob (polygon, PNG, .npy mask, meta) of
        its current version or, given ``version``, of that one (an older version, for caches)."""
        record = self.model.textures.get(polygon)
        if record is None:
            raise EditError(f"polygon {polygon} has no texture", "polygon", status=404)
        try:
            blob = self.textures.raw(record["version"] if version is None else version)
        except SnapwrightError:
            raise EditError(f"there is no texture version {version}", "version", status=404) from None
        if blob[0] != polygon:
            raise EditError(f"texture version {version} is not polygon {polygon}'s", "version", status=404)
        return record, blob

    def segment_cloud(self):
        """The cloud grouped by the model's segments for scoring sketches on photos, with the model's
        segment id of each group; None without a network, a cloud or segments."""
        photos = self.photos()
        cloud = self.cloud()
        if photos is None or cloud["points"] is None or not self.model.segments:
            return None
        return photos.segment_cloud(cloud["points"], cloud["labels"], self.model.segments)

    @property
    def snapping(self) -> bool:
        return bool(self.store.meta("snapping", True))

    def set_snapping(self, on: bool) -> None:
        with self.lock, self.store.transaction():
            self.store.set_meta("snapping", bool(on))
            self.store.add_log(time.time(), "settings", {"snapping": bool(on)}, 0.0)

    # -- edits ---------------------------------------------------------------------------------
    def apply(self, request: dict, progress: Progress | None = None) -> dict:
        """Apply one operation ``{"op": NAME, ...arguments}``; returns {"seq", "changed", "seconds"}.

        ``"snap": false`` in the request skips snapping for this edit alone; ``progress(stage,
        fraction)`` hears from long operations (texturing).
        """
        if not isinstance(request, dict):
            raise EditError("must be a JSON object with an \"op\"", "request")
        name = request.get("op")
        if name not in OPERATIONS:
            raise EditError(f"unknown operation {name!r}; known: {', '.join(sorted(OPERATIONS))}", "op")
        args = {k: v for k, v in request.items() if k != "op"}
        snap = args.pop("snap", self.snapping)
        if not isinstance(snap, bool):
            raise EditError(f"must be true or false, got {snap!r}", "snap")
        with self.lock:
            started, clock = time.time(), time.perf_counter()
            change = Change(self.model)
            context = self._context()
            context.progress = progress
            try:
                touched = OPERATIONS[name](change, args, context)
                check_polygons(change, context.scale)
                closed_now = self._closed
                if touched or change.changed("polygon"):
                    around = {p for p in touched | change.changed("polygon") if p in self.model.polygons}
                    closed_now = snap_after_edit(change, around, snap_settings(self.store.meta("snap")), snap)
            except BaseException:
                change.rollback()
                self.textures.discard()
                raise
            diff = change.diff()
            seconds = time.perf_counter() - clock
            try:
                with self.store.transaction():
                    self.textures.write()
                    self._write(diff, forward=True)
                    seq = self.store.add_op(name, args, diff, started, seconds)
                    self.store.add_log(started, "op", {"op": name, "seq": seq, **_brief(args)}, seconds)
            except BaseException:
                apply_diff(self.model, diff, forward=False)
                raise
            finally:
                self.textures.discard()
            self._relabel(diff, forward=True)
            self._closed = closed_now
            return {"seq": seq, "op": name, "changed": _changed_ids(diff), "seconds": seconds}

    def undo(self) -> dict:
        return self._step(back=True)

    def redo(self) -> dict:
        return self._step(back=False)

    def _step(self, back: bool) -> dict:
        with self.lock:
            clock, started = time.perf_counter(), time.time()
            found = self.store.last_done() if back else self.store.first_undone()
            if found is None:
                raise EditError(f"nothing to {'undo' if back else 'redo'}", "undo" if back else "redo", status=409)
            seq, name, diff = found
            apply_diff(self.model, diff, forward=not back)
            try:
                with self.store.transaction():
                    self._write(diff, forward=not back)
                    self.store.set_status(seq, "undone" if back else "done")
                    self.store.add_log(started, "undo" if back else "redo", {"op": name, "seq": seq},
                                       time.perf_counter() - clock)
            except BaseException:
                apply_diff(self.model, diff, forward=back)
                raise
            self._relabel(diff, forward=not back)
            self._closed = closed(self.model)
            return {"seq": seq, "op": name, "changed": _changed_ids(diff), "seconds": time.perf_counter() - clock}

    def history(self) -> dict:
        return {"undo": self.store.ops("done"), "redo": self.store.ops("undone")[::-1]}

    def log(self, limit: int = 1000, after: int = 0) -> list[dict]:
        return self.store.log(limit, after)

    def note(self, action: str, detail: dict, seconds: float = 0.0) -> None:
        """Add an entry to the interaction log (e.g. an export, a view change reported by a client)."""
        with self.lock, self.store.transaction():
            self.store.add_log(time.time(), action, detail, seconds)

    # -- the model as a mesh ---------------------------------------------------------------------
    def mesh(self) -> PolygonMesh:
        """The model with matched vertices welded: one face per ring-free piece, labelled groups."""
        from snapwright.geometry import convex_pieces

        view = ModelSoup.of(self.model)
        welded, rings = weld_soup(view.soup, view.decode(self.model.state["adjacency"], set()))
        faces, groups, objects = [], [], []
        for index, pid in enumerate(view.ids):
            record = self.model.polygons[pid]
            plane = self.model.plane(record["plane"])
            # welding may collapse a sliver's ring to an edge (two of its corners matched to one
            # vertex): it has no area to draw or export
            own = [r for r in rings[index] if len(r) >= 3]
            if not own or len(rings[index][0]) < 3:
                continue
            flat = [plane.to_2d(welded[r]) for r in own]
            ends = np.cumsum([len(r) for r in flat]).tolist()
            ids = np.concatenate([np.asarray(r) for r in own])
            pieces = [ids[piece] for piece in convex_pieces(np.concatenate(flat), ends)] if len(flat) > 1 \
                else [np.asarray(own[0])]
            for piece in pieces:
                faces.append(piece)
                groups.append(record["label"] or "unlabelled")
                objects.append(f"polygon_{pid}")
        return PolygonMesh(welded, faces, groups, objects)

    # -- internals -------------------------------------------------------------------------------
    def _context(self) -> EditContext:
        snap = self.store.meta("snap")
        context = EditContext(scale=float(snap["r_max"]), photos=self.photos(), segment_cloud=self.segment_cloud,
                              textures=self.textures)
        polygonize = self.store.meta("polygonize")
        if polygonize and (self.store.array("points") is not None or self.store.meta("cloud_path")):
            from snapwright.recon.neighbour_corners import NeighbourLines
            from snapwright.recon.pipeline import PolygonizeSettings, segment_polygons
            from snapwright.recon.planes import lmeds_plane
            from snapwright.recon.straighten import StraightenSettings

            cloud = self.cloud()
            settings = PolygonizeSettings(StraightenSettings(polygonize["d_max"], polygonize["sigma_degrees"],
                                                             polygonize["lam"], polygonize["mu"]),
                                          int(polygonize["min_points"]), float(polygonize["alpha_factor"]),
                                          float(polygonize.get("spacing", 0.0)))   # projects before 2026-12-17: none
            seed = int(polygonize.get("seed", 0))
            context.points, context.labels = cloud["points"], cloud["labels"]
            # the outlines' edges from the neighbouring planes, as in reconstruct; the connectivity
            # cell is stored since 2026-12-18 (before: its default, 5 spacings)
            reach = float(polygonize.get("cluster_epsilon", 5 * settings.spacing))

            def polygonize_segment(plane, points, segment, labels, segments):
                lines = NeighbourLines(labels, _planes_by_segment(segments, labels), self._point_tree(),
                                       reach, settings.straighten.d_max) if reach > 0 else None
                return segment_polygons(plane, points, segment, settings, lines)[0]

            context.polygonize = polygonize_segment
            context.fit_plane = lambda points: lmeds_plane(points, np.random.default_rng(seed))[:2]
        return context

    def _point_tree(self) -> cKDTree:
        """A k-d tree of the cloud, built on the first re-polygonizing edit."""
        if self._tree is None:
            self._tree = cKDTree(self.cloud()["points"])
        return self._tree

    def _write(self, diff: dict, forward: bool) -> None:
        for kind, key, before, after in diff["records"]:
            self.store.put_record(kind, key, after if forward else before)
        if diff["relabel"]:
            labels = self.cloud()["labels"].copy()
            for points, before, after in diff["relabel"]:
                labels[np.asarray(points, dtype=np.int64)] = after if forward else before
            self.store.put_array("labels", labels.astype(np.int32))

    def _relabel(self, diff: dict, forward: bool) -> None:
        if diff["relabel"]:
            labels = self.cloud()["labels"]
            for points, before, after in diff["relabel"]:
                labels[np.asarray(points, dtype=np.int64)] = after if forward else before


def _brief(args: dict) -> dict:
    """The arguments worth a log line (long point lists shortened)."""
    return {k: (v if not isinstance(v, list) or len(v) <= 8 else f"{len(v)} items") for k, v in args.items()}


def _changed_ids(diff: dict) -> dict:
    changed: dict[str, list] = {}
    for kind, key, _, _ in diff["records"]:
        if kind != "state":
            changed.setdefault(kind, []).append(key)
    return changed


def _snap_meta(r_max: float, diagonal: float, params=None) -> dict:
    from snapwright.recon.pipeline import LENGTH_UNITS_PER_DIAGONAL, ReconstructParams

    params = params or ReconstructParams()
    return {"r_max": r_max, "length_unit": diagonal / LENGTH_UNITS_PER_DIAGONAL,
            "weights": {"snap": params.lambda_snap, "ref": params.lambda_ref, "perp": params.lambda_perp,
                        "cur": params.lambda_cur}}


def _initial_model(segment_planes: list, polygons: list[PlanarPolygon], r_max: float, search: bool) -> Model:
    """Segments with a plane each, every polygon on a plane of its own, and their matches: those
    of corners on one spot and, with ``search``, what the adjacency search finds."""
    model = Model()
    change = Change(model)
    for k, plane in enumerate(segment_planes):
        change.put("segment", k, {"id": k, "normal": plane.normal.tolist(), "offset": float(plane.offset),
                                  "points": 0})
        new_plane(change, plane.normal, plane.offset, k)
    change.put("state", "counters", {**model.state["counters"], "segment": len(segment_planes)})
    ids = []
    for polygon in polygons:
        plane_id = new_plane(change, polygon.plane.normal, polygon.plane.offset, polygon.segment)
        rings = [np.asarray(polygon.exterior).tolist()] + [np.asarray(h).tolist() for h in polygon.holes]
        ids.append(new_polygon(change, plane_id, rings, segment=polygon.segment,
                               label=polygon.label if polygon.label in LABELS else ""))
    # openings cut into walls become the hierarchy the editor's connect makes: pane and reveals
    for index, (parent, side_of) in enumerate(zip(*opening_hierarchy(polygons))):
        if parent is not None:
            change.put("polygon", ids[index], {**model.polygons[ids[index]], "parent": ids[parent],
                                               "side_of": None if side_of is None else ids[side_of]})
    view = ModelSoup.of(model)
    # corners that already meet (a welded, closed model) keep meeting; the search adds what is near
    matches = coincident_matches(view.soup, COINCIDENT * r_max)
    if search:
        searched = matches | search_and_prune(view.soup, r_max, fixed=matches)[0]
        # a welded model that its coincident corners close stays closed: the search may add a
        # match onto a short edge nearby that would pull it open (city3d block_001)
        if closes(view, searched) or not closes(view, matches):
            matches = searched
    change.put("state", "adjacency", view.encode(matches))
    return model


def model_polygons_of(reconstruction) -> list[PlanarPolygon]:
    """The polygons of what the reconstruction wrote: its LoD1 block where it fell back to one."""
    if reconstruction.snapping and reconstruction.snapping.get("lod1"):
        from snapwright.model import polygons_from_mesh
        return polygons_from_mesh(reconstruction.mesh)
    return reconstruction.polygons


def _planes_by_segment(segments: dict, labels: np.ndarray) -> list:
    """The plane of each segment id, as a list indexed by the points' labels; an id with no record
    (ids are never reused, and every id a point carries has its record) gets a placeholder."""
    from snapwright.model import Plane

    planes = [Plane(np.array([0.0, 0.0, 1.0]), 0.0)] * (max(int(labels.max(initial=-1)), *segments, -1) + 1)
    for key, record in segments.items():
        planes[int(key)] = Plane(np.asarray(record["normal"], dtype=np.float64), float(record["offset"]))
    return planes


def _write_model(store: Store, model: Model, detail: dict, seconds: float) -> None:
    store.put_model(model)
    store.add_log(time.time(), "create", detail, seconds)


def _write_reconstruction(store: Store, cloud: PointCloud, reconstruction, params: dict, source,
                          embed_cloud: bool) -> None:
    """The reconstruction as the project's first model, with the cloud and its segments."""
    from snapwright.recon.pipeline import ReconstructParams

    resolved = reconstruction.resolved
    diagonal, spacing = resolved["diagonal"], resolved["spacing"]
    r_max = resolved.get("r_max") or max(0.04 * diagonal, 5 * spacing)
    settings = ReconstructParams(**params)
    store.set_meta("snap", _snap_meta(r_max, diagonal, settings))
    store.set_meta("polygonize", {"d_max": resolved["d_max"], "min_points": resolved["min_points"],
                                  "alpha_factor": settings.alpha_factor, "sigma_degrees": settings.sigma_degrees,
                                  "lam": settings.lam, "mu": settings.mu, "seed": settings.seed,
                                  "spacing": spacing, "cluster_epsilon": resolved["cluster_epsilon"]})
    store.set_meta("cloud_path", None if source is None else os.fspath(Path(source).resolve()))
    store.set_meta("reconstruction", reconstruction.report())
    if embed_cloud:
        store.put_array("points", cloud.points)
        if cloud.normals is not None:
            store.put_array("normals", cloud.normals.astype(np.float32))
        if cloud.colors is not None:
            store.put_array("colors", cloud.colors)
    store.put_array("labels", reconstruction.segments.astype(np.int32))
    model = _initial_model(reconstruction.planes, model_polygons_of(reconstruction), r_max, search=True)
    counts = np.bincount(reconstruction.segments[reconstruction.segments >= 0], minlength=len(reconstruction.planes))
    for k in model.segments:
        model.segments[k]["points"] = int(counts[k])
    _write_model(store, model, {"points": len(cloud), "polygons": len(model.polygons),
                                "source": None if source is None else os.fspath(source)},
                 float(reconstruction.seconds.get("total", 0.0)))

"""The HTTP server: the project's model, its edits, history, log, cloud buffers, exports and jobs.

Every route validates its input and answers bad requests with 4xx and a message naming what was
wrong ({"detail": "..."}); an edit that fails leaves the model as it was. Paths from clients are
never trusted: a cloud on the server is named relative to the configured data root and must
resolve inside it; uploads are stored under names the server makes.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import os
import re
import tempfile
import threading
import zipfile
from pathlib import Path

import numpy as np
from fastapi import FastAPI, File, HTTPException, Query, Request, UploadFile, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field

from snapwright.errors import SnapwrightError
from snapwright.export import FORMATS, building_of_project, export
from snapwright.io import CLOUD_EXTENSIONS, read_cloud
from snapwright.model.ops import EditError
from snapwright.model.project import Project
from snapwright.server.jobs import Jobs, unique_path

PROJECT_SUFFIX = ".snapwright"
UPLOAD_LIMIT = 2 * 1024 ** 3          # bytes
POINT_ORDER_SEED = 20120620           # the budgeted subsample is the same on every request
SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,120}$")


class Operation(BaseModel):
    """One edit: ``op`` names it, the other fields are its arguments (see GET /api/ops)."""

    model_config = ConfigDict(extra="allow")
    op: str = Field(description="operation name, e.g. move_vertex, sketch_polygon, connect, undo-able all")
    snap: bool | None = Field(None, description="snap after this edit (default: the project's setting)")


class Settings(BaseModel):
    snapping: bool


class ReconstructRequest(BaseModel):
    path: str = Field(description="the cloud, relative to the server's data root")
    params: dict = Field(default_factory=dict, description="reconstruction parameters (as the CLI's)")


class OpenRequest(BaseModel):
    name: str = Field(description="a project file in the server's projects folder")


class Sketch(BaseModel):
    """Corners sketched on a shot, in its undistorted pixels."""

    points: list = Field(description="[[x, y], ...] undistorted pixels, at least 3 corners")
    threshold: float | None = Field(None, ge=0, description="acceptance threshold on h (planes only)")
    views: list | None = Field(None, description="planes only: the same polygon in further shots, "
                                                 "[{shot, points}], corners in the same order (multi-shot)")
    plane: int | None = Field(None, description="planes only: the plane of an existing polygon picked for "
                                                "the sketch (6.4.3)")


class SuggestRequest(BaseModel):
    """A polygon placed in one or more shots, to be suggested in another (thesis 6.5.2)."""

    views: list = Field(description="[{shot, points}]: where the polygon is placed so far, the first where it "
                                    "was sketched; undistorted pixels, corners in the same order")
    plane: int | None = Field(None, description="the model's plane it lies on (an existing polygon's), if known")
    segment: int | None = Field(None, description="or the segment whose plane it lies on (a plane candidate)")


class LogEntry(BaseModel):
    action: str = Field(min_length=1, max_length=64)
    detail: dict = Field(default_factory=dict)
    seconds: float = Field(0.0, ge=0, le=86400)


class Server:
    """The state behind the routes: the open project, the folders, the jobs."""

    def __init__(self, project: Path, data_root: Path, projects: Path) -> None:
        self.project = Project.open(project)
        self.data_root = data_root.resolve()
        self.projects = projects.resolve()
        self.jobs = Jobs()
        self.swap = threading.Lock()
        self._order: np.ndarray | None = None

    def open(self, path: Path) -> None:
        new = Project.open(path)
        with self.swap:
            old, self.project, self._order = self.project, new, None
        with old.lock:
            old.close()

    def point_order(self, count: int) -> np.ndarray:
        if self._order is None or len(self._order) != count:
            self._order = np.random.default_rng(POINT_ORDER_SEED).permutation(count)
        return self._order

    def inside_data_root(self, relative: str) -> Path:
        if not relative or Path(relative).is_absolute():
            raise HTTPException(403, f"{relative!r}: give a path relative to the data root")
        path = (self.data_root / relative).resolve()
        if not path.is_relative_to(self.data_root):
            raise HTTPException(403, f"{relative!r}: outside the data root")
        if not path.is_file():
            raise HTTPException(404, f"{relative!r}: no such file under the data root")
        return path


def create_app(project: str | Path, *, data_root: str | Path | None = None,
               projects: str | Path | None = None, static: str | Path | None = None) -> FastAPI:
    """The app serving ``project``; clouds come from ``data_root`` (default the project's folder),
    new projects go to ``projects`` (default the project's folder), ``static`` is the editor."""
    project = Path(project)
    server = Server(project, Path(data_root or project.parent), Path(projects or project.parent))
    app = FastAPI(title="Snapwright", version="0.1.0",
                  description="Edit a building model on its planes; every edit re-snaps and can be undone.")
    app.state.server = server

    @app.exception_handler(EditError)
    async def _edit_error(request: Request, exc: EditError):
        return JSONResponse({"detail": str(exc)}, status_code=exc.status)

    @app.exception_handler(SnapwrightError)
    async def _bad_input(request: Request, exc: SnapwrightError):
        return JSONResponse({"detail": str(exc)}, status_code=422)

    def current() -> Project:
        return server.project

    def model_reply(result: dict | None = None) -> Response:
        """The model as JSON, written directly: FastAPI's generic encoder costs more than the edit."""
        project = current()
        with project.lock:
            reply = dict(project.model_json())
            if result is not None:
                reply["result"] = result
            text = json.dumps(reply)
        return Response(text, media_type="application/json")

    # -- the model and its edits -----------------------------------------------------------------
    @app.get("/api/health")
    def health() -> dict:
        return {"ok": True, "project": current().store.path.name}

    @app.get("/api/model")
    def get_model() -> Response:
        return model_reply()

    @app.get("/api/ops")
    def list_ops() -> dict:
        from snapwright.model.ops import OPERATIONS
        return {name: (function.__doc__ or "").strip() for name, function in sorted(OPERATIONS.items())}

    @app.post("/api/ops")
    def post_op(operation: Operation) -> Response:
        request = operation.model_dump(exclude_none=True)
        return model_reply(current().apply(request))

    @app.post("/api/jobs/ops")
    def post_op_job(operation: Operation) -> dict:
        """The edit of POST /api/ops as a background job, for long ones (texturing): its stage and
        fraction stream over /api/jobs/{id}/progress; its result is {"op", "seq", "changed",
        "seconds"} (then GET /api/model), a refusal its error."""
        request = operation.model_dump(exclude_none=True)
        project = current()

        def work(progress) -> dict:
            return {"op": request["op"], **project.apply(request, progress)}

        return server.jobs.start("edit", work).snapshot()

    @app.post("/api/undo")
    def undo() -> Response:
        return model_reply(current().undo())

    @app.post("/api/redo")
    def redo() -> Response:
        return model_reply(current().redo())

    @app.get("/api/history")
    def history() -> dict:
        return current().history()

    @app.get("/api/log")
    def get_log(after: int = Query(0, ge=0), limit: int = Query(1000, ge=1, le=100000)) -> list[dict]:
        return current().log(limit, after)

    @app.post("/api/log")
    def post_log(entry: LogEntry) -> dict:
        current().note(f"client:{entry.action}", entry.detail, entry.seconds)
        return {"ok": True}

    @app.get("/api/settings")
    def get_settings() -> dict:
        return {"snapping": current().snapping}

    @app.post("/api/settings")
    def post_settings(settings: Settings) -> dict:
        current().set_snapping(settings.snapping)
        return {"snapping": current().snapping}

    @app.get("/api/export")
    def export_model(format: str = Query("obj", description="file type: " + ", ".join(e[1:] for e in FORMATS)),
                     crs: str | None = Query(None, description="reference system, e.g. EPSG:7415"),
                     offset: str | None = Query(None, description="x,y,z added to every coordinate")):
        """The model as a file; OBJ comes zipped with its MTL (and texture atlases)."""
        suffix = "." + format.lower()
        if suffix not in FORMATS:
            raise HTTPException(422, f"format {format!r}: use one of {', '.join(e[1:] for e in FORMATS)}")
        shift = None
        if offset is not None:
            try:
                shift = tuple(float(v) for v in offset.split(","))
            except ValueError:
                shift = ()
            if len(shift) != 3 or not all(np.isfinite(shift)):
                raise HTTPException(422, f"offset {offset!r}: give x,y,z")
        project = current()
        with project.lock:
            building = building_of_project(project)
        folder = Path(tempfile.mkdtemp(prefix="snapwright-export-"))
        path = folder / f"{building.name}{suffix}"
        export(building, path, crs=crs, offset=shift)
        project.note("export", {"format": format, "polygons": len(building.parts)})
        if suffix == ".obj":
            bundle = folder / f"{building.name}.zip"
            with zipfile.ZipFile(bundle, "w", zipfile.ZIP_DEFLATED) as archive:
                for written in (path, path.with_suffix(".mtl"), *sorted(folder.glob(f"{path.stem}_atlas*.png"))):
                    archive.write(written, written.name)
            path = bundle
        return FileResponse(path, filename=path.name, media_type="application/octet-stream")

    # -- the cloud ---------------------------------------------------------------------------------
    def budgeted(budget: int | None) -> tuple[dict, np.ndarray | None]:
        cloud = current().cloud()
        points = cloud["points"]
        if points is None:
            raise HTTPException(404, "the project holds no point cloud")
        index = None
        if budget is not None and budget < len(points):
            index = np.sort(server.point_order(len(points))[:budget])
        return cloud, index

    def buffer(array: np.ndarray, index: np.ndarray | None, dtype: str) -> Response:
        chosen = array if index is None else array[index]
        return Response(np.ascontiguousarray(chosen, dtype=np.dtype(dtype).newbyteorder("<")).tobytes(),
                        media_type="application/octet-stream", headers={"X-Count": str(len(chosen))})

    @app.get("/api/cloud")
    def cloud_info() -> dict:
        project = current()
        cloud = project.cloud()
        points = cloud["points"]
        if points is None:
            return {"points": 0}
        return {"points": int(len(points)), "offset": _offset(points).tolist(),
                "normals": cloud["normals"] is not None, "colors": cloud["colors"] is not None,
                "segments": len(project.model.segments),
                "buffers": {"points": "float32 x 3, minus offset", "normals": "float32 x 3",
                            "colors": "uint8 x 3", "labels": "int32 (segment per point, -1 unclaimed)"}}

    Budget = Query(None, ge=1, description="at most this many points (the same subset for every buffer)")

    @app.get("/api/cloud/points")
    def cloud_points(budget: int | None = Budget) -> Response:
        cloud, index = budgeted(budget)
        return buffer(cloud["points"] - _offset(cloud["points"]), index, "f4")

    @app.get("/api/cloud/normals")
    def cloud_normals(budget: int | None = Budget) -> Response:
        cloud, index = budgeted(budget)
        if cloud["normals"] is None:
            raise HTTPException(404, "the cloud has no normals")
        return buffer(cloud["normals"], index, "f4")

    @app.get("/api/cloud/colors")
    def cloud_colors(budget: int | None = Budget) -> Response:
        cloud, index = budgeted(budget)
        if cloud["colors"] is None:
            raise HTTPException(404, "the cloud has no colours")
        return buffer(cloud["colors"], index, "u1")

    @app.get("/api/cloud/labels")
    def cloud_labels(budget: int | None = Budget) -> Response:
        cloud, index = budgeted(budget)
        return buffer(cloud["labels"], index, "i4")

    # -- photos (the project's network, undistorted pinhole pixels throughout) ------------------
    def photos():
        found = current().photos()
        if found is None:
            raise HTTPException(404, "the project has no photo network")
        return found

    def shot_of(shot_id: int):
        workspace = photos()
        if shot_id not in workspace.shots:
            raise HTTPException(404, f"shot: no shot with id {shot_id}")
        return workspace

    def sketch_of(sketch: Sketch) -> np.ndarray:
        from snapwright.photo.sketch import check_sketch
        try:
            return check_sketch(np.asarray(sketch.points, dtype=np.float64), "points")
        except (TypeError, ValueError):
            raise HTTPException(422, "points: give [[x, y], ...] pixels") from None

    def views_of(views: list) -> list[tuple[int, np.ndarray]]:
        """[(shot id, pixels)] of [{shot, points}], each checked (422 naming the view otherwise)."""
        from snapwright.photo.sketch import check_sketch
        if not views:
            raise HTTPException(422, "views: give the polygon in at least one shot")
        out = []
        for k, view in enumerate(views):
            if not isinstance(view, dict) or not isinstance(view.get("shot"), int):
                raise HTTPException(422, f"views[{k}]: give {{\"shot\": id, \"points\": [[x, y], ...]}}")
            try:
                out.append((view["shot"], check_sketch(np.asarray(view.get("points"), dtype=np.float64),
                                                       f"views[{k}].points")))
            except (TypeError, ValueError):
                raise HTTPException(422, f"views[{k}].points: give [[x, y], ...] pixels") from None
        return out

    @app.get("/api/shots")
    def list_shots() -> dict:
        found = current().photos()
        return {"shots": [] if found is None else found.summary()}

    @app.get("/api/shots/{shot_id}/image")
    def shot_image(shot_id: int, max_side: int | None = Query(None, ge=16, le=16384,
                                                                description="shrink the longer side to this")) -> Response:
        workspace = shot_of(shot_id)
        shot = workspace.shots[shot_id]
        if shot.image is None or not shot.image.is_file():
            named = f" {shot.image.name}" if shot.image is not None else ""
            raise HTTPException(404, f"shot {shot_id}: its image file{named} is missing")
        return Response(workspace.image_jpeg(shot_id, max_side), media_type="image/jpeg",
                        headers={"Cache-Control": "max-age=3600"})

    @app.get("/api/shots/{shot_id}/camera")
    def shot_camera(shot_id: int, near: float = Query(0.05, gt=0), far: float = Query(5000.0, gt=0)) -> dict:
        if not far > near:
            raise HTTPException(422, f"far: must exceed near ({near}), got {far}")
        return shot_of(shot_id).camera(shot_id, near, far)

    @app.get("/api/shots/{shot_id}/segments")
    def shot_line_segments(shot_id: int) -> dict:
        lines = shot_of(shot_id).segments(shot_id)
        return {"columns": ["x1", "y1", "x2", "y2", "width"], "segments": np.round(lines, 2).tolist()}

    @app.post("/api/shots/{shot_id}/snap")
    def snap_on_shot(shot_id: int, sketch: Sketch) -> dict:
        workspace = shot_of(shot_id)
        snapped = workspace.snap(shot_id, sketch_of(sketch))
        return {"corners": snapped.corners.tolist(), "sketch": snapped.sketch.tolist(),
                "snapped": snapped.snapped.tolist(), "support": snapped.support.tolist()}

    @app.post("/api/shots/{shot_id}/planes")
    def planes_on_shot(shot_id: int, sketch: Sketch) -> dict:
        from snapwright.photo.single_shot import DEFAULT_THRESHOLD

        workspace = shot_of(shot_id)
        points = sketch_of(sketch)
        further = [] if not sketch.views else views_of(sketch.views)
        triangulated = None
        if further:      # multi-shot: the views checked and triangulated (DLT, 6.4.1)
            from snapwright.photo.triangulate import triangulate_polygon
            shots, sketches = workspace.views([(shot_id, points), *further], sketched=True)
            found = triangulate_polygon(shots, sketches)
            triangulated = {"corners": found.corners.tolist(), "residual_px": float(found.residuals.max())}
        project = current()
        with project.lock:
            cloud = project.segment_cloud()
            threshold = DEFAULT_THRESHOLD if sketch.threshold is None else sketch.threshold
            if sketch.plane is not None and sketch.plane not in project.model.planes:
                raise HTTPException(404, f"plane: no plane with id {sketch.plane}")
            ranked, verdict, _ = workspace.candidates(shot_id, points, cloud, threshold, shots=1 + len(further),
                                                      existing_plane=sketch.plane is not None)
            for entry in ranked:   # the model's plane of the segment, where it has one
                entry["plane"] = next((p for p, r in sorted(project.model.planes.items())
                                       if r["segment"] == entry["segment"]), None)
        return {"candidates": ranked, "threshold": threshold, "shots": 1 + len(further), "plane": sketch.plane,
                "triangulated": triangulated, "guidance": {"colour": verdict.colour, "reason": verdict.reason}}

    @app.post("/api/shots/{shot_id}/suggest")
    def suggest_on_shot(shot_id: int, request: SuggestRequest) -> dict:
        """Placements of the polygon of ``views`` in this shot, best first (6.5.2)."""
        workspace = shot_of(shot_id)
        views = views_of(request.views)
        project = current()
        with project.lock:
            model = project.model
            plane = None
            if request.plane is not None:
                if request.plane not in model.planes:
                    raise HTTPException(404, f"plane: no plane with id {request.plane}")
                found = model.plane(request.plane)
                plane = np.array([*found.normal, found.offset])
            elif request.segment is not None:
                if request.segment not in model.segments:
                    raise HTTPException(404, f"segment: no segment with id {request.segment}")
                record = model.segments[request.segment]
                plane = np.array([*record["normal"], record["offset"]])
            cloud = project.segment_cloud()
        suggestions, projection = workspace.suggest(shot_id, views, plane, cloud)
        return {"suggestions": [{"corners": s.corners.tolist(), "score": s.score, "colour": s.colour,
                                 "snapped": s.snapped.tolist()} for s in suggestions],
                "projection": None if projection is None else projection.tolist()}

    # -- textures (per polygon: the image, its source mask in false colour, the shots that see it) --
    def png_reply(request: Request, make_png, identity: bytes) -> Response:
        # versions are blob ids of one project, so a version alone could name another project's
        # image in the browser's cache: the content hash is the validator, revalidated every time
        tag = '"%s"' % hashlib.sha1(identity).hexdigest()
        headers = {"Cache-Control": "no-cache", "ETag": tag}
        if request.headers.get("if-none-match") == tag:
            return Response(status_code=304, headers=headers)
        return Response(make_png(), media_type="image/png", headers=headers)

    @app.get("/api/textures/{polygon}/image")
    def texture_image(request: Request, polygon: int,
                      version: int | None = Query(None, ge=1, description="a blob id: that version")) -> Response:
        project = current()
        with project.lock:
            _, blob = project.texture(polygon, version)
        return png_reply(request, lambda: blob[1], blob[1])

    @app.get("/api/textures/{polygon}/mask")
    def texture_mask(request: Request, polygon: int, version: int | None = Query(None, ge=1)) -> Response:
        from snapwright.texture.best_view import false_colour
        from snapwright.texture.blobs import decode_mask, encode_png

        project = current()
        with project.lock:
            _, blob = project.texture(polygon, version)
        return png_reply(request, lambda: encode_png(false_colour(decode_mask(blob[2]))), b"mask" + blob[2])

    @app.get("/api/textures/{polygon}/sources")
    def texture_sources(polygon: int) -> dict:
        from snapwright.texture.best_view import shot_colour
        from snapwright.texture.blobs import decode_mask

        project = current()
        with project.lock:
            record, blob = project.texture(polygon)
        ids, counts = np.unique(decode_mask(blob[2]), return_counts=True)
        texels = dict(zip(ids.tolist(), counts.tolist()))
        return {"polygon": polygon, "version": record["version"],
                "sources": [{"shot": sid, "colour": "#%02x%02x%02x" % shot_colour(sid), "texels": texels.get(sid, 0)}
                            for sid in blob[3].get("seen", [])]}

    # -- projects and jobs -----------------------------------------------------------------------
    @app.get("/api/projects")
    def list_projects() -> dict:
        return {"current": current().store.path.name,
                "projects": sorted(p.name for p in server.projects.glob(f"*{PROJECT_SUFFIX}"))}

    @app.post("/api/projects/open")
    def open_project(request: OpenRequest) -> Response:
        if not SAFE_NAME.match(request.name) or not request.name.endswith(PROJECT_SUFFIX):
            raise HTTPException(422, f"{request.name!r}: a project file name (letters, digits, . _ -) ending in "
                                     f"{PROJECT_SUFFIX}")
        path = server.projects / request.name
        if not path.is_file():
            raise HTTPException(404, f"{request.name!r}: no such project")
        server.open(path)
        return model_reply()

    def reconstruct_job(cloud_path: Path, stem: str, params: dict, cleanup: bool):
        def work(progress) -> dict:
            try:
                progress("reading the cloud", 0.0)
                cloud = read_cloud(cloud_path)
                target = unique_path(server.projects, stem, PROJECT_SUFFIX)
                created = Project.create(target, cloud, source=None if cleanup else cloud_path,
                                         progress=lambda s, f: progress(s, 0.05 + 0.95 * f), **params)
                summary = {"project": target.name, "polygons": len(created.model.polygons), "closed": created.closed}
                created.close()
                return summary
            finally:
                if cleanup:
                    cloud_path.unlink(missing_ok=True)
        return server.jobs.start("reconstruct", work)

    def checked_params(params: dict) -> dict:
        from dataclasses import fields
        from snapwright.recon.pipeline import ReconstructParams

        known = {f.name for f in fields(ReconstructParams)}
        unknown = set(params) - known
        if unknown:
            raise HTTPException(422, f"unknown reconstruction parameter(s): {', '.join(sorted(unknown))}")
        try:
            ReconstructParams(**params).check()
        except (SnapwrightError, TypeError) as exc:
            raise HTTPException(422, f"reconstruction parameters: {exc}") from None
        return params

    @app.post("/api/jobs/reconstruct")
    def reconstruct_path(request: ReconstructRequest) -> dict:
        path = server.inside_data_root(request.path)
        if path.suffix.lower() not in CLOUD_EXTENSIONS:
            raise HTTPException(422, f"{request.path!r}: not a point cloud ({' '.join(CLOUD_EXTENSIONS)})")
        job = reconstruct_job(path, _stem(path.name), checked_params(request.params), cleanup=False)
        return job.snapshot()

    @app.post("/api/jobs/upload")
    async def reconstruct_upload(file: UploadFile = File(...)) -> dict:
        suffix = Path(file.filename or "").suffix.lower()
        if suffix not in CLOUD_EXTENSIONS:
            raise HTTPException(422, f"{file.filename!r}: not a point cloud ({' '.join(CLOUD_EXTENSIONS)})")
        handle = tempfile.NamedTemporaryFile(prefix="upload-", suffix=suffix, dir=server.projects, delete=False)
        size = 0
        with handle:
            while chunk := await file.read(1 << 20):
                size += len(chunk)
                if size > UPLOAD_LIMIT:
                    handle.close()
                    Path(handle.name).unlink(missing_ok=True)
                    raise HTTPException(413, f"{file.filename!r}: larger than {UPLOAD_LIMIT // 1024 ** 2} MiB")
                handle.write(chunk)
        if size == 0:
            Path(handle.name).unlink(missing_ok=True)
            raise HTTPException(422, f"{file.filename!r}: the upload is empty")
        job = reconstruct_job(Path(handle.name), _stem(file.filename or "upload"), {}, cleanup=True)
        return job.snapshot()

    @app.get("/api/jobs")
    def list_jobs() -> list[dict]:
        return [job.snapshot() for job in server.jobs.all()]

    @app.get("/api/jobs/{job_id}")
    def job_status(job_id: int) -> dict:
        job = server.jobs.get(job_id)
        if job is None:
            raise HTTPException(404, f"no job {job_id}")
        return job.snapshot()

    @app.websocket("/api/jobs/{job_id}/progress")
    async def job_progress(socket: WebSocket, job_id: int) -> None:
        await socket.accept()
        job = server.jobs.get(job_id)
        if job is None:
            await socket.send_json({"error": f"no job {job_id}"})
            await socket.close(code=4404)
            return
        last, seen = None, 0
        try:
            while True:
                # every stage entered since the last look, then the job as it is now
                transitions = job.transitions[seen:]
                seen += len(transitions)
                for snapshot in [*transitions, job.snapshot()]:
                    if snapshot != last:
                        await socket.send_json(snapshot)
                        last = snapshot
                if job.state in ("done", "failed"):
                    break
                await asyncio.sleep(0.1)
            await socket.close()
        except WebSocketDisconnect:
            pass

    # SNAPWRIGHT_WEB_DIST serves another build of the editor (e.g. one made outside web/dist)
    static = Path(static or os.environ.get("SNAPWRIGHT_WEB_DIST") or
                  Path(__file__).resolve().parents[3] / "web" / "dist")
    if static.is_dir():
        app.mount("/", StaticFiles(directory=static, html=True), name="editor")
    return app


def _offset(points: np.ndarray) -> np.ndarray:
    """A round shift near the cloud's minimum, so float32 buffers keep millimetres."""
    return np.floor(points.min(axis=0))


def _stem(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", Path(name).stem).strip("-.") or "cloud"
    return stem[:80]

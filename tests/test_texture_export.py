"""Textures through the command line, the exporters and the server: `snapwright texture`, a
textured GLB re-read by trimesh (one image per atlas, UVs inside it), OBJ + MTL with atlases, and
the texture routes the editor uses."""

from __future__ import annotations

import contextlib
import io
import time
import zipfile

import cv2
import numpy as np
import pygltflib
import pytest
import trimesh
from fastapi.testclient import TestClient

from snapwright.cli import main
from snapwright.export import building_of_project, export
from snapwright.model import polygons_from_mesh
from snapwright.model.project import Project
from snapwright.server.app import create_app
from snapwright.synth.photos import PhotoSettings
from snapwright.texture.best_view import shot_colour
from snapwright.texture.blobs import decode_png
from tests.texture_network import truth_project
from tests.command_line import gltf_validation

SETTINGS = PhotoSettings(photos=8, width=320, height=240, seed=5)


@pytest.fixture(scope="module")
def textured(tmp_path_factory):
    """A truth project textured through the command line (here, so every test can run alone)."""
    folder = tmp_path_factory.mktemp("texture-export")
    truth = truth_project(folder, "gable", SETTINGS)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["texture", str(truth.path), "--texels-per-metre", "30"])
    assert code == 0
    (folder / "texture-command.txt").write_text(out.getvalue())
    return truth, folder


def test_the_texture_command_textures_and_saves(textured):
    truth, folder = textured
    out = (folder / "texture-command.txt").read_text()
    assert "polygons textured" in out and "30 per metre" in out
    project = truth.open()
    try:
        assert len(project.model.textures) > 40
        assert project.history()["undo"][-1]["op"] == "texture_polygons"
        record = next(iter(project.model.textures.values()))
        assert record["texels_per_metre"] == 30 and record["shadows"] is False   # no sun shadows in these photos
    finally:
        project.close()


def test_the_texture_command_refuses_bad_input(textured, tmp_path, capsys):
    truth, _ = textured
    assert main(["texture", str(truth.path), "--texels-per-metre", "5000"]) == 2
    error = capsys.readouterr().err
    assert "--texels-per-metre" in error and "GB" in error
    assert main(["texture", str(truth.path), "--polygons", "424242"]) == 2
    assert "--polygons" in capsys.readouterr().err
    bare = tmp_path / "bare.snapwright"
    Project.from_polygons(bare, polygons_from_mesh(truth.made.truth)).close()
    assert main(["texture", str(bare)]) == 2
    assert "no photo network" in capsys.readouterr().err


def _building(truth):
    project = truth.open()
    try:
        return building_of_project(project)
    finally:
        project.close()


def test_a_textured_glb_has_one_image_per_atlas_and_uvs_inside(textured):
    truth, folder = textured
    building = _building(truth)
    atlases = building.atlases()
    assert atlases is not None and len(building.textures) > 40
    path = folder / "house.glb"
    export(building, path)
    document = pygltflib.GLTF2().load(str(path))
    assert len(document.images) == len(atlases.images)
    scene = trimesh.load(path)
    textured_meshes = 0
    for name, mesh in scene.geometry.items():
        uv = getattr(mesh.visual, "uv", None)
        if uv is None:
            continue
        textured_meshes += 1
        assert np.all((uv >= 0) & (uv <= 1)), name
        image = np.asarray(mesh.visual.material.baseColorTexture.convert("RGB"))
        assert any(image.shape == a.shape for a in atlases.images)
    assert textured_meshes == len(building.textures)
    # the UVs address the right texels: a triangle's centroid reads the colour its texture has there
    part = max((p for p in building.parts if p.id in building.textures), key=building.area)
    corners = building.vertices[part.triangles[0]]
    centre = corners.mean(axis=0, keepdims=True)
    texture = building.textures[part.id]
    texel = np.floor(texture.grid.to_texels(centre)[0]).astype(int)
    u, v = atlases.uv(part.id, texture.grid.to_texels(centre))[0]
    atlas = atlases.images[atlases.placements[part.id].atlas]
    pixel = atlas[int(v * atlas.shape[0]), int(u * atlas.shape[1])]
    assert np.array_equal(pixel, texture.image[texel[1], texel[0]])


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_a_textured_gltf_passes_the_khronos_validator(textured, suffix):
    truth, folder = textured
    building = _building(truth)
    path = folder / f"validated{suffix}"
    export(building, path)
    report = gltf_validation(path)
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]


def test_a_textured_obj_reads_back_with_its_atlases(textured):
    truth, folder = textured
    building = _building(truth)
    path = folder / "house.obj"
    export(building, path)
    atlases = sorted(folder.glob("house_atlas*.png"))
    assert len(atlases) == len(building.atlases().images)
    assert all(cv2.imread(str(a)) is not None for a in atlases)
    assert "map_Kd house_atlas0.png" in path.with_suffix(".mtl").read_text()
    loaded = trimesh.load(path, group_material=False)
    meshes = list(loaded.geometry.values()) if isinstance(loaded, trimesh.Scene) else [loaded]
    uvs = [m.visual.uv for m in meshes if getattr(m.visual, "uv", None) is not None]
    assert uvs and all(np.all((uv >= 0) & (uv <= 1)) for uv in uvs)


def test_the_server_gives_textures_their_masks_and_sources(textured):
    truth, _ = textured
    client = TestClient(create_app(truth.path))
    model = client.get("/api/model").json()
    assert len(model["textures"]) > 40
    record = max(model["textures"], key=lambda r: r["width"] * r["height"])
    pid = record["polygon"]
    image = client.get(f"/api/textures/{pid}/image")
    assert image.status_code == 200 and image.headers["content-type"] == "image/png"
    assert decode_png(image.content).shape == (record["height"], record["width"], 3)
    cached = client.get(f"/api/textures/{pid}/image", params={"version": record["version"]})
    assert cached.content == image.content and cached.headers["etag"] == image.headers["etag"]
    # the browser revalidates (versions are per project): an unchanged image is a 304
    again = client.get(f"/api/textures/{pid}/image", params={"version": record["version"]},
                       headers={"If-None-Match": image.headers["etag"]})
    assert again.status_code == 304 and not again.content
    mask = decode_png(client.get(f"/api/textures/{pid}/mask").content)
    sources = client.get(f"/api/textures/{pid}/sources").json()
    assert sources["version"] == record["version"] and set(record["sources"]) <= {s["shot"] for s in sources["sources"]}
    best = sources["sources"][0]
    assert best["colour"] == "#%02x%02x%02x" % shot_colour(best["shot"])
    assert (mask.reshape(-1, 3) == shot_colour(best["shot"])).all(axis=1).sum() == best["texels"]
    assert client.get("/api/textures/424242/image").status_code == 404
    other = next(r for r in model["textures"] if r["polygon"] != pid)
    assert client.get(f"/api/textures/{pid}/image", params={"version": other["version"]}).status_code == 404
    grid_centre = (np.asarray(record["origin"]) + record["width"] / 2 / record["texels_per_metre"] * np.asarray(record["u"])
                   + record["height"] / 2 / record["texels_per_metre"] * np.asarray(record["v"]))
    brushed = client.post("/api/ops", json={"op": "brush_texture", "polygon": pid, "shot": sources["sources"][-1]["shot"],
                                            "points": [grid_centre.tolist()], "radius": 0.5})
    assert brushed.status_code == 200, brushed.text
    after = next(r for r in brushed.json()["textures"] if r["polygon"] == pid)
    assert after["version"] != record["version"]
    refused = client.post("/api/ops", json={"op": "brush_texture", "polygon": pid, "shot": 1,
                                            "points": [grid_centre.tolist()], "radius": -1})
    assert refused.status_code == 422 and "radius" in refused.json()["detail"]
    assert client.post("/api/undo").status_code == 200
    bundle = client.get("/api/export", params={"format": "obj"})
    names = zipfile.ZipFile(io.BytesIO(bundle.content)).namelist()
    assert any(n.endswith("_atlas0.png") for n in names)


def test_texturing_runs_as_a_job_with_progress_and_reports_a_refusal(textured):
    truth, _ = textured
    client = TestClient(create_app(truth.path))
    before = {r["polygon"]: r["version"] for r in client.get("/api/model").json()["textures"]}
    pid = max(before)
    job = client.post("/api/jobs/ops", json={"op": "texture_polygons", "polygons": [pid], "texels_per_metre": 20})
    assert job.status_code == 200 and job.json()["kind"] == "edit"
    for _ in range(600):
        state = client.get(f"/api/jobs/{job.json()['id']}").json()
        if state["state"] in ("done", "failed"):
            break
        time.sleep(0.05)
    assert state["state"] == "done", state
    assert state["result"]["op"] == "texture_polygons" and pid in state["result"]["changed"]["texture"]
    after = {r["polygon"]: r for r in client.get("/api/model").json()["textures"]}
    assert after[pid]["version"] != before[pid] and after[pid]["texels_per_metre"] == 20
    assert client.get("/api/history").json()["undo"][-1]["op"] == "texture_polygons"
    refused = client.post("/api/jobs/ops", json={"op": "texture_polygons", "texels_per_metre": -3}).json()
    for _ in range(200):
        refused = client.get(f"/api/jobs/{refused['id']}").json()
        if refused["state"] in ("done", "failed"):
            break
        time.sleep(0.05)
    assert refused["state"] == "failed" and "texels_per_metre" in refused["error"]

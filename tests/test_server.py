"""The HTTP API against a real uvicorn server on 127.0.0.1: every endpoint, and the bad requests."""

from __future__ import annotations

import json
import time
import zipfile

import httpx
import numpy as np
import pytest
import trimesh
from websockets.sync.client import connect as websocket

from snapwright.geometry import edge_use_counts
from snapwright.io import read_mesh, write_cloud
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from snapwright.synth import ScanSettings, make_building, simulate_scan
from snapwright.synth.models import building_with_windows


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """``snapwright serve`` on a reconstructed gable house, with a data root holding a small cloud."""
    folder = tmp_path_factory.mktemp("served")
    cloud = simulate_scan(make_building("gable", 0, details=False), ScanSettings(scanners="all", density=60))
    Project.create(folder / "gable.snapwright", cloud).close()
    polygons, groups = building_with_windows("gable", 0, columns=2)
    Project.from_polygons(folder / "facade.snapwright", polygons, r_max=0.1).close()
    data = folder / "data"
    data.mkdir()
    write_cloud(simulate_scan(make_building("hip", 1, details=False), ScanSettings(scanners="all", density=30)),
                data / "hip house.xyz")
    (folder / "secret.xyz").write_text("1 2 3\n")
    with running_server(folder / "gable.snapwright", "--data-root", str(data), "--projects", str(folder)) as (base, port):
        with httpx.Client(base_url=base, timeout=60) as client:
            yield client, folder, port, groups[0], cloud


def test_model_endpoint_gives_the_agreed_shape(server):
    client, *_ = server
    model = client.get("/api/model").json()
    assert model["closed"] is True
    assert {"id", "normal", "offset"} <= set(model["planes"][0])
    polygon = model["polygons"][0]
    assert {"id", "plane", "outer", "holes", "vertices3d", "parent", "label"} <= set(polygon)
    plane = next(p for p in model["planes"] if p["id"] == polygon["plane"])
    # the 2D ring and the 3D vertices agree through the plane's frame
    uv = np.array(polygon["outer"])
    xyz = np.array(plane["origin"]) + uv[:, :1] * np.array(plane["u"]) + uv[:, 1:] * np.array(plane["v"])
    assert np.allclose(xyz, polygon["vertices3d"])


def test_an_edit_undo_and_redo_over_http(server):
    client, *_ = server
    before = client.get("/api/model").json()
    polygon = before["polygons"][0]
    reply = client.post("/api/ops", json={"op": "add_vertex", "polygon": polygon["id"], "edge": 0})
    assert reply.status_code == 200, reply.text
    after = reply.json()
    assert after["result"]["op"] == "add_vertex"
    edited = next(p for p in after["polygons"] if p["id"] == polygon["id"])
    assert len(edited["outer"]) == len(polygon["outer"]) + 1 and after["closed"]
    undone = client.post("/api/undo").json()
    assert {k: undone[k] for k in ("planes", "polygons")} == {k: before[k] for k in ("planes", "polygons")}
    redone = client.post("/api/redo").json()
    assert {k: redone[k] for k in ("planes", "polygons")} == {k: after[k] for k in ("planes", "polygons")}
    history = client.get("/api/history").json()
    assert history["undo"][-1]["op"] == "add_vertex" and history["redo"] == []
    log = client.get("/api/log").json()
    assert [e["action"] for e in log[-3:]] == ["op", "undo", "redo"]
    assert client.get("/api/log", params={"after": log[-2]["id"]}).json() == log[-1:]


@pytest.mark.parametrize("body, status, message", [
    ({"op": "teleport"}, 422, "unknown operation"),
    ({"polygon": 0}, 422, "op"),
    ({"op": "move_vertex", "polygon": 12345, "vertex": 0, "to": [0, 0]}, 404, "no polygon with id 12345"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 99, "to": [0, 0]}, 422, "out of range"),
    ({"op": "move_vertex", "polygon": 0, "vertex": -1, "to": [0, 0]}, 422, "out of range"),
    ({"op": "move_vertex", "polygon": "zero", "vertex": 0, "to": [0, 0]}, 422, "integer"),
    ({"op": "sketch_polygon", "plane": 0, "points": [[0, 0], [1, 0], [2, 0]]}, 422, "without area"),
    ({"op": "sketch_polygon", "plane": 0, "points": "square"}, 422, "points"),
    ({"op": "merge", "polygons": [0]}, 422, "at least two"),
    ({"op": "transform_component", "polygon": 0, "matrix": [[0] * 4] * 4}, 422, "affine"),
    ({"op": "set_label", "polygon": 0, "label": 7}, 422, "must be one of"),
])
def test_bad_edits_get_4xx_and_leave_the_model_alone(server, body, status, message):
    client, *_ = server
    before = client.get("/api/model").json()
    reply = client.post("/api/ops", json=body)
    assert reply.status_code == status, reply.text
    assert message in json.dumps(reply.json()["detail"])
    assert client.get("/api/model").json() == before


def test_malformed_bodies_and_empty_stacks(server):
    client, *_ = server
    reply = client.post("/api/ops", content=b"{not json", headers={"content-type": "application/json"})
    assert reply.status_code == 422
    reply = client.post("/api/ops", json=[1, 2, 3])
    assert reply.status_code == 422
    while client.post("/api/redo").status_code == 200:
        pass
    reply = client.post("/api/redo")
    assert reply.status_code == 409 and "nothing to redo" in reply.json()["detail"]


def test_settings_switch_snapping_off(server):
    client, *_ = server
    assert client.post("/api/settings", json={"snapping": False}).json() == {"snapping": False}
    model = client.get("/api/model").json()
    polygon = model["polygons"][1]
    target = [polygon["outer"][0][0] + 0.05, polygon["outer"][0][1]]
    after = client.post("/api/ops", json={"op": "move_vertex", "polygon": polygon["id"], "vertex": 0,
                                          "to": target}).json()
    # without snapping the vertex stays exactly where it was put
    assert next(p for p in after["polygons"] if p["id"] == polygon["id"])["outer"][0] == target
    client.post("/api/undo")
    assert client.post("/api/settings", json={"snapping": True}).json() == {"snapping": True}
    assert client.post("/api/settings", json={"snapping": "maybe"}).status_code == 422
    assert client.post("/api/log", json={"action": "view", "detail": {"plane": 3}}).json() == {"ok": True}
    assert client.get("/api/log").json()[-1]["action"] == "client:view"


@pytest.mark.parametrize("fmt", ["obj", "ply", "glb"])
def test_export_writes_a_closed_model(server, tmp_path, fmt):
    client, *_ = server
    reply = client.get("/api/export", params={"format": fmt})
    assert reply.status_code == 200
    if fmt == "obj":
        archive = tmp_path / "model.zip"
        archive.write_bytes(reply.content)
        with zipfile.ZipFile(archive) as bundle:
            assert sorted(bundle.namelist()) == ["gable.mtl", "gable.obj"]
            bundle.extractall(tmp_path)
        path = tmp_path / "gable.obj"
    else:
        path = tmp_path / f"model.{fmt}"
        path.write_bytes(reply.content)
    if fmt == "obj":
        assert set(edge_use_counts(read_mesh(path)).values()) == {2}     # closed by index
    elif fmt == "ply":
        assert trimesh.load(path).is_watertight
    else:
        assert trimesh.load(path).area > 0                               # a mesh per polygon: see test_export
    assert client.get("/api/export", params={"format": "dwg"}).status_code == 422
    assert client.get("/api/export", params={"format": "json", "offset": "1,2"}).status_code == 422


def test_cloud_buffers(server):
    client, _, _, _, cloud = server
    info = client.get("/api/cloud").json()
    assert info["points"] == len(cloud) and info["normals"] and info["colors"]
    offset = np.array(info["offset"])
    points = np.frombuffer(client.get("/api/cloud/points").content, "<f4").reshape(-1, 3)
    assert np.abs(points + offset - cloud.points).max() < 1e-4
    normals = np.frombuffer(client.get("/api/cloud/normals").content, "<f4").reshape(-1, 3)
    assert np.allclose(normals, cloud.normals, atol=1e-6)
    labels = np.frombuffer(client.get("/api/cloud/labels").content, "<i4")
    assert len(labels) == len(cloud) and labels.max() == info["segments"] - 1
    # a budget gives the same subset of every buffer
    some = client.get("/api/cloud/points", params={"budget": 1000})
    assert some.headers["X-Count"] == "1000"
    chosen = np.frombuffer(some.content, "<f4").reshape(-1, 3)
    some_labels = np.frombuffer(client.get("/api/cloud/labels", params={"budget": 1000}).content, "<i4")
    index = [int(np.argmin(np.abs(points - p).sum(axis=1))) for p in chosen[:50]]
    assert np.array_equal(labels[index], some_labels[:50])
    colors = np.frombuffer(client.get("/api/cloud/colors").content, np.uint8).reshape(-1, 3)
    assert np.array_equal(colors, cloud.colors)
    assert client.get("/api/cloud/points", params={"budget": 0}).status_code == 422


def test_reconstruction_job_from_the_data_root_with_progress(server):
    client, folder, port, _, _ = server
    job = client.post("/api/jobs/reconstruct", json={"path": "hip house.xyz"}).json()
    messages = []
    with websocket(f"ws://127.0.0.1:{port}/api/jobs/{job['id']}/progress") as socket_:
        for text in socket_:
            messages.append(json.loads(text))
    assert messages[-1]["state"] == "done", messages[-1]
    fractions = [m["fraction"] for m in messages]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(messages) >= 2
    created = messages[-1]["result"]["project"]
    assert (folder / created).is_file() and created.startswith("hip-house")
    assert created in client.get("/api/projects").json()["projects"]
    assert client.get(f"/api/jobs/{job['id']}").json()["state"] == "done"


def test_a_watcher_hears_every_stage_however_fast_the_job(server):
    """The socket samples the job, but every stage entered reaches the watcher: here it connects only
    after the job has finished and still hears the reconstruction's stages in order."""
    client, _, port, _, _ = server
    job = client.post("/api/jobs/reconstruct", json={"path": "hip house.xyz"}).json()
    deadline = time.time() + 120
    while client.get(f"/api/jobs/{job['id']}").json()["state"] not in ("done", "failed") and time.time() < deadline:
        time.sleep(0.1)
    with websocket(f"ws://127.0.0.1:{port}/api/jobs/{job['id']}/progress") as socket_:
        heard = [json.loads(text)["stage"] for text in socket_]
    stages = [stage for k, stage in enumerate(heard) if k == 0 or stage != heard[k - 1]]
    assert stages[-1] == "done"
    order = ["reading the cloud", "normals", "planar segments", "polygons", "snapping", "done"]
    assert [stage for stage in order if stage in stages] == order, stages
    assert [stage for stage in stages if stage in order] == order, stages


@pytest.mark.parametrize("path, status", [("../secret.xyz", 403), ("/etc/passwd", 403), ("missing.xyz", 404),
                                          ("", 403)])
def test_server_side_paths_stay_inside_the_data_root(server, path, status):
    client, *_ = server
    reply = client.post("/api/jobs/reconstruct", json={"path": path})
    assert reply.status_code == status, reply.text


def test_bad_reconstruction_parameters_are_refused(server):
    client, *_ = server
    reply = client.post("/api/jobs/reconstruct", json={"path": "hip house.xyz", "params": {"r_max": -1}})
    assert reply.status_code == 422 and "r-max" in reply.json()["detail"]
    reply = client.post("/api/jobs/reconstruct", json={"path": "hip house.xyz", "params": {"colour": 1}})
    assert reply.status_code == 422 and "colour" in reply.json()["detail"]


def test_upload_starts_a_job_and_a_broken_upload_fails_it_with_a_message(server):
    client, *_ = server
    cloud = simulate_scan(make_building("mono-pitch", 2, details=False), ScanSettings(scanners="all", density=30))
    lines = "\n".join(" ".join(f"{c:.4f}" for c in p) for p in cloud.points)
    job = client.post("/api/jobs/upload", files={"file": ("../../scan.xyz", lines.encode())}).json()
    done = _wait(client, job["id"])
    assert done["state"] == "done" and done["result"]["project"].startswith("scan")
    job = client.post("/api/jobs/upload", files={"file": ("junk.xyz", b"not a number\n")}).json()
    failed = _wait(client, job["id"])
    assert failed["state"] == "failed" and failed["error"]
    assert client.post("/api/jobs/upload", files={"file": ("notes.docx", b"x")}).status_code == 422
    assert client.post("/api/jobs/upload", files={"file": ("empty.xyz", b"")}).status_code == 422
    assert client.get("/api/jobs/999").status_code == 404


def _wait(client, job_id: int) -> dict:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        status = client.get(f"/api/jobs/{job_id}").json()
        if status["state"] in ("done", "failed"):
            return status
        time.sleep(0.1)
    raise AssertionError(f"job {job_id} did not finish")


def test_open_another_project(server):
    client, _, _, facade, _ = server
    assert client.post("/api/projects/open", json={"name": "../gable.snapwright"}).status_code == 422
    assert client.post("/api/projects/open", json={"name": "nope.snapwright"}).status_code == 404
    model = client.post("/api/projects/open", json={"name": "facade.snapwright"}).json()
    assert len(model["polygons"]) == 9 and not model["closed"]
    wall, *windows = facade
    for window in windows:
        model = client.post("/api/ops", json={"op": "connect", "child": window, "parent": wall}).json()
    assert model["closed"] and len(model["polygons"]) == 17
    assert client.get("/api/projects").json()["current"] == "facade.snapwright"
    client.post("/api/projects/open", json={"name": "gable.snapwright"})


def test_openapi_schema_and_operation_list(server):
    client, *_ = server
    schema = client.get("/openapi.json").json()
    assert {"/api/model", "/api/ops", "/api/undo", "/api/redo", "/api/log", "/api/export"} <= set(schema["paths"])
    ops = client.get("/api/ops").json()
    assert {"move_vertex", "sketch_polygon", "connect", "split_segment", "transform_component"} <= set(ops)


def test_the_server_listens_on_loopback_only(server):
    """By default every listening socket of the server's port is bound to 127.0.0.1 (read from the
    kernel's socket table, so the check holds on machines with no other address too)."""
    _, _, port, _, _ = server
    listening = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as sockets:
            for line in list(sockets)[1:]:
                local, state = line.split()[1], line.split()[3]
                address, port_hex = local.rsplit(":", 1)
                if state == "0A" and int(port_hex, 16) == port:     # 0A: LISTEN
                    listening.append(address)
    assert listening == ["0100007F"], listening                     # 127.0.0.1, little-endian hex

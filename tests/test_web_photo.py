"""Modelling on photos in the browser editor: Debian's Chromium driven by web/tests/e2e-photo*.mjs
against a real ``snapwright serve`` on a project made from a synthetic photo network (640 x 480,
14 photos of a gable house, made once for the module).

- e2e-photo.mjs enters a shot (and checks that the 3D view matches the photo), sketches a window
  with corners a few pixels off, checks the snapped polygon and the guidance, creates it, and checks
  on the server that the new polygon's corners are the true window's within 0.5% of the diagonal.
- e2e-photo-multi.mjs: the LSD overlay on and off; a window no segment fits (red) sketched in one
  shot, placed by hand in a neighbour (its corners clicked from another start: yellow), the
  suggestions of a third shot skipped, one of a fourth's picked (green), created by DLT within 1% of
  the diagonal; a vertex of the new polygon dragged off in the shot and snapped back to the photo's
  edges; the window beside it sketched on its plane (6.4.3: green at once); a window sketched by
  touch; then a cloud without photos reconstructed and opened: the Photos panel goes.

Fail (never skip) when the editor build, Node, playwright-core or Chromium is missing. The editor
build is web/dist, or SNAPWRIGHT_WEB_DIST's."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from network_project import front_window, network_project
from snapwright.geometry import newell_normal
from snapwright.io import PointCloud, write_cloud
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from browser_tools import WEB, require_tools

E2E_TIMEOUT = 120  # s
MARGIN = 8         # px: a window counts as seen when its corners are this far inside the photo


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("web-photo")
    path, truth = network_project(folder, photos=14, width=640, height=480)
    return path, truth


def copy_of(made, tmp_path):
    path = tmp_path / "photos.snapwright"
    shutil.copy(made[0], path)
    return path


def run_script(script: str, path, case: dict, tmp_path) -> subprocess.CompletedProcess:
    node = require_tools()
    case_file = tmp_path / "case.json"
    case_file.write_text(json.dumps(case))
    with running_server(path) as (url, _):
        run = subprocess.run([node, str(WEB / "tests" / script), url, str(tmp_path / "screenshots"), str(case_file)],
                             cwd=WEB, capture_output=True, text=True, timeout=E2E_TIMEOUT)
    print(run.stdout)
    assert run.returncode == 0, f"{script} failed:\n{run.stdout}\n{run.stderr}"
    return run


def test_editor_sketches_a_window_on_a_photo(made, tmp_path):
    path = copy_of(made, tmp_path)
    project = Project.open(path)
    view = front_window(made[1], project, min_width=60)
    project.close()
    sketch = view.pixels + np.random.default_rng(7).uniform(-4, 4, view.pixels.shape)
    case = {"shot": view.shot, "sketch": sketch.tolist(), "pixels": view.pixels.tolist(),
            "corners": view.corners.tolist(), "diagonal": view.diagonal}
    run = run_script("e2e-photo.mjs", path, case, tmp_path)
    assert "e2e photo: all steps passed" in run.stdout
    assert len(list((tmp_path / "screenshots").glob("*.png"))) == 5


def sightings(project: Project, ring: np.ndarray) -> dict[int, np.ndarray]:
    """The shots that see ``ring`` whole and from its front (within 72 degrees): their pixels."""
    normal, out = newell_normal(ring), {}
    for sid, shot in project.photos().shots.items():
        pixels, depth = shot.project(ring)
        towards = shot.center - ring.mean(axis=0)
        inside = np.all((pixels > MARGIN) & (pixels < [shot.camera.width - MARGIN, shot.camera.height - MARGIN]))
        if np.all(depth > 0) and inside and normal @ towards > 0.3 * np.linalg.norm(towards):
            out[sid] = pixels
    return out


def modelled(project: Project, ring: np.ndarray, reach: float = 0.3) -> bool:
    """Whether a polygon of the model comes within ``reach`` metres of the box around ``ring``."""
    low, high = ring.min(axis=0) - reach, ring.max(axis=0) + reach
    return any(np.all((corners.max(axis=0) >= low) & (corners.min(axis=0) <= high))
               for pid in project.model.polygons for corners in project.model.rings_3d(pid)[:1])


def multi_shot_case(project: Project, truth) -> dict:
    """A window that no segment fits in the shot that sees it largest (red there), and the shots to
    place it in by size: A sketched, B (a neighbour of A) by hand, D skipped, C picked."""
    photos, cloud = project.photos(), project.segment_cloud()
    for face, group in zip(truth.faces, truth.groups):
        ring = truth.vertices[face]
        if group != "window":
            continue
        seen = sightings(project, ring)
        if len(seen) < 4:
            continue
        by_size = sorted(seen, key=lambda sid: -np.ptp(seen[sid][:, 0]))
        a = by_size[0]
        ranked, verdict, _ = photos.candidates(a, seen[a], cloud)
        neighbours = [sid for sid in by_size if sid in photos.cache.neighbours_of(a)]
        if verdict.colour != "red" or not neighbours:
            continue
        b = neighbours[0]
        c, d = [sid for sid in by_size if sid not in (a, b)][:2]
        # another window of the same wall, where the model has no polygon yet (the edit's snapping
        # would join one there): sketched on the first one's plane, in the shot that sees it largest
        normal = newell_normal(ring)
        beside = [truth.vertices[other] for other, kind in zip(truth.faces, truth.groups) if kind == "window"
                  and not np.array_equal(truth.vertices[other], ring)
                  and np.allclose(newell_normal(truth.vertices[other]), normal, atol=1e-6)
                  and abs(float((truth.vertices[other][0] - ring[0]) @ normal)) < 1e-6
                  and not modelled(project, truth.vertices[other]) and sightings(project, truth.vertices[other])]
        if not beside:
            continue
        views = sightings(project, beside[0])
        shot = max(views, key=lambda sid: np.ptp(views[sid][:, 0]))
        return {"window": ring.tolist(), "shots": {"A": a, "B": b, "C": c, "D": d},
                "pixels": {str(k): v.tolist() for k, v in seen.items()},
                "beside": {"window": beside[0].tolist(), "shot": shot, "pixels": views[shot].tolist()}}
    raise AssertionError("no window of the network is red in its best shot, seen by four shots and beside "
                         "another window that shot sees")


def test_editor_multi_shot_suggestions_refinement_lines_and_touch(made, tmp_path):
    path = copy_of(made, tmp_path)
    project = Project.open(path)
    case = multi_shot_case(project, made[1])
    front = front_window(made[1], project, min_width=60)
    points = project.cloud()["points"].copy()
    project.close()
    rng = np.random.default_rng(11)
    a, b = case["shots"]["A"], case["shots"]["B"]
    case["sketch_a"] = (np.array(case["pixels"][str(a)]) + rng.uniform(-3, 3, (4, 2))).tolist()
    # by hand in B: a few pixels off and clicked from the third corner on (the editor reorders it)
    case["sketch_b"] = np.roll(np.array(case["pixels"][str(b)]) + rng.uniform(-3, 3, (4, 2)), -2, axis=0).tolist()
    case["beside"]["sketch"] = (np.array(case["beside"]["pixels"]) + rng.uniform(-3, 3, (4, 2))).tolist()
    case["touch"] = {"shot": front.shot, "pixels": front.pixels.tolist(),
                     "sketch": (front.pixels + rng.uniform(-3, 3, (4, 2))).tolist()}
    case["diagonal"] = front.diagonal
    # a cloud without photos for the last step (another project: no Photos panel): the network's points
    write_cloud(PointCloud(points), tmp_path / "plain.xyz")
    case["cloud"] = "plain.xyz"
    run = run_script("e2e-photo-multi.mjs", path, case, tmp_path)
    assert "e2e photo multi: all steps passed" in run.stdout
    assert len(list((tmp_path / "screenshots").glob("*.png"))) == 8

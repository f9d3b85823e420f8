"""Modelling on a photo in the browser editor: Debian's Chromium driven by web/tests/e2e-photo.mjs
against a real ``snapwright serve`` on a project made from a synthetic photo network (640 x 480,
14 photos). The script enters a shot (and checks that the 3D view matches the photo), sketches a
window with corners a few pixels off, checks the snapped polygon and the guidance, creates it, and
checks on the server that the new polygon's corners are the true window's within 0.5% of the
diagonal. Fails (never skips) when the editor build, Node, playwright-core or Chromium is missing."""

from __future__ import annotations

import json
import subprocess

import numpy as np

from network_project import front_window, network_project
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from browser_tools import WEB, require_tools

E2E_TIMEOUT = 120  # s


def test_editor_sketches_a_window_on_a_photo(tmp_path):
    node = require_tools()
    path, truth = network_project(tmp_path, photos=14, width=640, height=480)
    project = Project.open(path)
    view = front_window(truth, project, min_width=60)
    project.close()
    sketch = view.pixels + np.random.default_rng(7).uniform(-4, 4, view.pixels.shape)
    case = tmp_path / "case.json"
    case.write_text(json.dumps({"shot": view.shot, "sketch": sketch.tolist(), "pixels": view.pixels.tolist(),
                                "corners": view.corners.tolist(), "diagonal": view.diagonal}))
    shots = tmp_path / "screenshots"
    with running_server(path) as (url, _):
        run = subprocess.run([node, str(WEB / "tests" / "e2e-photo.mjs"), url, str(shots), str(case)],
                             cwd=WEB, capture_output=True, text=True, timeout=E2E_TIMEOUT)
    print(run.stdout)
    assert run.returncode == 0, f"e2e photo failed:\n{run.stdout}\n{run.stderr}"
    assert "e2e photo: all steps passed" in run.stdout
    assert len(list(shots.glob("*.png"))) == 5

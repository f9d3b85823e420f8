"""The browser editor end to end: Debian's Chromium, driven by playwright-core from Node, against a
real ``snapwright serve``. The browser scripts check the server's model after every step and that
their screenshots are not blank. web/tests/e2e.mjs works on a fresh facade project (windows,
connect, sketch, merge by dropping, touch) and at the end checks the timeline panel and opens a
small uploaded cloud (reconstruction job, progress bar, new model); web/tests/e2e-demo.mjs works on
the demo project ``make demo`` opens (a reconstructed scan with its cloud): plane and segment
selection, re-sketching a deleted wall on its empty plane until the model closes, hinge, flip,
transform and split, each undone exactly."""

from __future__ import annotations

import subprocess

import httpx
import pytest

from browser_tools import WEB, require_tools
from snapwright.demo import run_demo
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from snapwright.io import write_cloud
from snapwright.synth import ScanSettings, make_building, simulate_scan
from snapwright.synth.models import building_with_windows

E2E_TIMEOUT = 180  # s; a software-rendered run takes well under a minute


@pytest.fixture
def served(tmp_path):
    """``snapwright serve`` on a bare gable house with two loose windows; yields (url, wall, window, other window)."""
    polygons, groups = building_with_windows("gable", 0, columns=2)
    project = tmp_path / "facade.snapwright"
    Project.from_polygons(project, polygons, r_max=0.1).close()
    wall, window, other = groups[0]
    with running_server(project) as (url, _):
        yield url, wall, window, other


@pytest.fixture
def small_cloud(tmp_path):
    """A small scan of a hip-roofed house, for the editor to upload and reconstruct."""
    cloud = simulate_scan(make_building("hip", 1, details=False), ScanSettings(scanners="all", density=20))
    path = tmp_path / "upload" / "hipscan.xyz"
    path.parent.mkdir()
    write_cloud(cloud, path)
    return path


def test_editor_edits_the_served_model_with_mouse_keyboard_and_touch(served, small_cloud, tmp_path):
    node = require_tools()
    url, wall, window, other = served
    assert 'id="viewport"' in httpx.get(url + "/").text        # the editor from web/dist, not a 404
    shots = tmp_path / "screenshots"
    run = subprocess.run([node, str(WEB / "tests" / "e2e.mjs"), url, str(shots), str(wall), str(window), str(other),
                          str(small_cloud)],
                         cwd=WEB, capture_output=True, text=True, timeout=E2E_TIMEOUT)
    print(run.stdout)                                          # per-step notes, shown with -s
    assert run.returncode == 0, f"e2e failed:\n{run.stdout}\n{run.stderr}"
    assert "e2e: all steps passed" in run.stdout
    assert len(list(shots.glob("*.png"))) == 12


@pytest.fixture(scope="module")
def demo_project(tmp_path_factory):
    """The demo's project, made as ``make demo`` makes it."""
    return run_demo(tmp_path_factory.mktemp("demo"))["project"]


def test_editor_models_on_the_demo_scan(demo_project, tmp_path):
    node = require_tools()
    shots = tmp_path / "screenshots"
    with running_server(demo_project) as (url, _):
        run = subprocess.run([node, str(WEB / "tests" / "e2e-demo.mjs"), url, str(shots)],
                             cwd=WEB, capture_output=True, text=True, timeout=E2E_TIMEOUT)
    print(run.stdout)
    assert run.returncode == 0, f"e2e demo failed:\n{run.stdout}\n{run.stderr}"
    assert "e2e demo: all steps passed" in run.stdout
    assert len(list(shots.glob("*.png"))) == 9

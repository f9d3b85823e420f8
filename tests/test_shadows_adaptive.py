"""Soft shadows by adaptive light-source sampling (web/src/render/arealight.ts) in Debian's Chromium:
web/tests/adaptive-test.mjs drives the benchmark page web/dist/bench/adaptive.html (software WebGL2)
and checks a box on a plane against a CPU ray cast at 289 uniform samples (mean abs error <= 0.01),
the adaptive result against that ground truth (<= 0.005 mean, <= 0.05 at the 99th percentile, fewer
maps), the accumulation buffer against the texture-array pass, PCF, the subdivision's limits (depth,
289 maps) and that the weights sum to 1; web/tests/adaptive-editor.mjs checks the editor's sun study
against a real ``snapwright serve``."""

from __future__ import annotations

import subprocess

from browser_tools import WEB, require_tools
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from snapwright.synth.models import building_with_windows

TIMEOUT = 300  # s per script; each takes under a minute here


def test_adaptive_soft_shadows_match_the_ground_truth_in_chromium():
    node = require_tools("bench/adaptive.html")
    run = subprocess.run([node, str(WEB / "tests" / "adaptive-test.mjs")], cwd=WEB,
                         capture_output=True, text=True, timeout=TIMEOUT)
    print(run.stdout)                                          # one line per check, shown with -s
    assert run.returncode == 0, f"adaptive shadow checks failed:\n{run.stdout}\n{run.stderr}"
    assert "adaptive: all checks passed" in run.stdout


def test_the_editors_sun_study_casts_the_models_shadow(tmp_path):
    node = require_tools("bench/adaptive.html")
    polygons, _ = building_with_windows("gable", 0, columns=2)
    project = tmp_path / "house.snapwright"
    Project.from_polygons(project, polygons, r_max=0.1).close()
    with running_server(project) as (url, _):
        run = subprocess.run([node, str(WEB / "tests" / "adaptive-editor.mjs"), url], cwd=WEB,
                             capture_output=True, text=True, timeout=TIMEOUT)
    print(run.stdout)
    assert run.returncode == 0, f"sun study checks failed:\n{run.stdout}\n{run.stderr}"
    assert "sun study: all checks passed" in run.stdout

"""The command line end to end: synth -> info -> evaluate, and the demo."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.command_line import snapwright


def test_synth_info_evaluate(tmp_path):
    cloud, truth = tmp_path / "scan.laz", tmp_path / "truth.obj"
    made = snapwright("synth", "l-shaped", "-o", str(cloud), "--truth", str(truth), "--noise", "0.001",
                      "--density", "50", "--holes", "2", "--outliers", "0.01", "--scanners", "ring", "--seed", "4")
    assert made.returncode == 0, made.stderr
    info = snapwright("info", str(cloud), "--json")
    summary = json.loads(info.stdout)
    assert summary["points"] > 1000 and summary["normals"] and summary["colors"]
    assert set(summary["attributes"]) == {"label", "face"}
    assert 0 < summary["mean_spacing"] < 0.5

    text = snapwright("info", str(truth)).stdout
    assert "watertight    yes" in text and "roof" in text

    same = json.loads(snapwright("evaluate", str(truth), "--reference", str(truth), "--json",
                                 "--samples", "5000").stdout)
    assert set(same) >= {"model_to_reference", "reference_to_model", "diagonal", "polygons",
                         "boundary_edges", "nonmanifold_edges"}
    assert set(same["model_to_reference"]) == {"min", "mean", "rms", "max"}
    assert same["model_to_reference"]["max"] < 1e-9 and same["boundary_edges"] == 0

    fit = json.loads(snapwright("evaluate", str(truth), "--points", str(cloud), "--json").stdout)
    # noise 0.001 x diagonal per coordinate: the mean distance of inliers is about 0.8 of that
    assert 0.0005 < fit["points_to_model"]["mean"] < 0.01


def test_evaluate_needs_exactly_one_reference(tmp_path):
    truth = tmp_path / "t.ply"
    assert snapwright("synth", "gable", "-o", str(tmp_path / "c.ply"), "--truth", str(truth),
                      "--density", "5").returncode == 0
    refused = snapwright("evaluate", str(truth))
    assert refused.returncode == 2 and "exactly one" in refused.stderr


def test_demo_writes_its_results(tmp_path):
    result = snapwright("demo", "-o", str(tmp_path / "demo"))
    assert result.returncode == 0, result.stderr
    for name in ("scan.ply", "truth.obj", "soup.obj", "model.obj", "report.json", "debug", "demo.snapwright"):
        assert (tmp_path / "demo" / name).exists()
        assert str(tmp_path / "demo" / name) in result.stdout
    report = json.loads((tmp_path / "demo" / "report.json").read_text())
    assert report["scan_vs_truth"]["boundary_edges"] == 0
    assert report["scan_vs_truth"]["points_to_model"]["mean"] < 0.002
    assert report["polygons"] >= 8 and report["model_vs_truth"]["model_to_reference"]["mean"] < 0.005
    assert report["snapped"] and report["snapping"]["ground_added"]


def test_project_create_info_export(tmp_path):
    cloud, project = tmp_path / "scan.ply", tmp_path / "house.snapwright"
    assert snapwright("synth", "gable", "-o", str(cloud), "--density", "60", "--scanners", "all",
                      "--no-details").returncode == 0
    faces = 7   # the gable's: four walls, two roofs and the ground
    made = snapwright("project", "create", str(cloud), "-o", str(project))
    assert made.returncode == 0, made.stderr
    assert f"{faces} polygons" in made.stdout and "closed" in made.stdout
    info = json.loads(snapwright("project", "info", str(project), "--json").stdout)
    assert info["polygons"] == faces and info["closed"] and info["points"] > 10000 and info["undo"] == 0
    exported = snapwright("export", str(project), "-o", str(tmp_path / "house.obj"))
    assert exported.returncode == 0, exported.stderr
    assert f"{faces} polygons (ground, roof, wall), closed" in exported.stdout
    text = snapwright("info", str(tmp_path / "house.obj")).stdout
    assert "watertight    yes" in text
    city = snapwright("export", str(project), "-o", str(tmp_path / "house.json"), "--crs", "EPSG:7415",
                      "--offset", "85000", "446000", "0")
    assert city.returncode == 0, city.stderr
    document = json.loads((tmp_path / "house.json").read_text())
    assert document["metadata"]["referenceSystem"].endswith("EPSG/0/7415")
    assert 84990 < document["transform"]["translate"][0] < 85010      # the offset moved the model
    for suffix in (".glb", ".ifc", ".dxf", ".ply"):
        assert snapwright("export", str(project), "-o", str(tmp_path / f"house{suffix}")).returncode == 0
    pattern = snapwright("unfold", str(project), "-o", str(tmp_path / "pattern.svg"))
    assert pattern.returncode == 0 and f"1 pieces for {faces} polygons" in pattern.stdout, pattern.stdout + pattern.stderr
    assert "stroke-dasharray" in (tmp_path / "pattern.svg").read_text()
    # the exported model imports as a project of its own, polygon for polygon
    imported = snapwright("project", "create", str(tmp_path / "house.obj"), "-o", str(tmp_path / "again.snapwright"))
    assert imported.returncode == 0 and f"{faces} polygons imported" in imported.stdout and "closed" in imported.stdout


@pytest.mark.parametrize("args, message", [
    (["project", "create", "missing.ply", "-o", "x.snapwright"], "missing.ply: no such file"),
    (["project", "create", "missing.ply", "-o", "x.obj"], "ends in .snapwright"),
    (["project", "info", "nothing.snapwright"], "no such project file"),
    (["export", "nothing.snapwright", "-o", "m.obj"], "no such project file"),
    (["export", "nothing.snapwright", "-o", "m.3ds"], "unknown model format"),
    (["serve", "nothing.snapwright"], "no such project file"),
    (["serve", "nothing.snapwright", "--port", "70000"], "between 0 and 65535"),
    (["unfold", "nothing.snapwright", "-o", "p.svg"], "no such project file"),
])
def test_project_commands_refuse_bad_input(tmp_path, args, message):
    result = subprocess.run([sys.executable, "-m", "snapwright.cli", *args], capture_output=True, text=True,
                            cwd=tmp_path, timeout=60)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize("command", ["info", "synth", "evaluate", "demo", "serve", "export", "unfold", "project"])
def test_help_lists_every_option(command):
    result = snapwright(command, "--help")
    assert result.returncode == 0 and "usage: snapwright" in result.stdout

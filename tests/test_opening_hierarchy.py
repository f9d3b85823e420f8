"""Openings the reconstruction cut into walls become the editor's hierarchy in a project
(model/openings.py; thesis 5.6.5): pane a child of its wall, reveals side faces of the pane;
deleting a wall takes its openings with it, and undo brings the model back exactly."""

from __future__ import annotations

import pytest

from snapwright.model.project import Project
from snapwright.recon import reconstruct
from snapwright.synth import ScanSettings, make_building, simulate_scan


@pytest.fixture(scope="module")
def windowed_project(tmp_path_factory):
    truth = make_building("gable", 0, details=True)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0))
    result = reconstruct(scan)
    assert result.report()["openings"]["modeled"] >= 8
    project = Project.from_reconstruction(tmp_path_factory.mktemp("hierarchy") / "p.snapwright", scan, result, {})
    yield project
    project.close()


def test_every_pane_is_a_child_of_the_wall_it_is_cut_into_with_four_reveals(windowed_project):
    model = windowed_project.model
    assert windowed_project.closed
    panes = [pid for pid, record in model.polygons.items() if record["label"] in ("window", "door")]
    assert len(panes) >= 8
    for pane in panes:
        wall = model.polygons[pane]["parent"]
        assert wall is not None and model.polygons[wall]["holes"], f"pane {pane} has no wall with a hole"
        reveals = [pid for pid, record in model.polygons.items() if record["side_of"] == pane]
        assert len(reveals) == 4 and all(model.polygons[r]["parent"] == pane for r in reveals)
        # the wall faces the way its pane does, a recess behind it
        assert model.plane(model.polygons[wall]["plane"]).normal @ model.plane(model.polygons[pane]["plane"]).normal > 0.98


def test_deleting_a_wall_deletes_its_openings_and_undo_restores_them(windowed_project):
    project = windowed_project
    model = project.model
    wall = next(record["parent"] for record in model.polygons.values() if record["label"] == "window")
    hosted = {pid for pid, record in model.polygons.items() if record["parent"] == wall}
    hosted |= {pid for pid, record in model.polygons.items() if record["side_of"] in hosted}
    before, count = model.canonical(), len(model.polygons)
    project.apply({"op": "delete_polygon", "polygon": wall})
    assert len(project.model.polygons) == count - 1 - len(hosted)
    assert not (hosted | {wall}) & set(project.model.polygons)
    project.undo()
    assert project.model.canonical() == before and project.closed

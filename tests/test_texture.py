"""Texturing from photos (issue 11) on a synthetic network with occluders, +-30 % exposure and
white-balance differences, modelled by the truth's own polygons: best view per texel against the
true albedo, seams before and after Poisson blending, brushing an occluder away, undo, reopening
and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from snapwright.model.ops import EditError
from snapwright.model.project import Project
from snapwright.model import polygons_from_mesh
from snapwright.synth.photos import PhotoSettings
from snapwright.texture.blobs import decode_mask, decode_png
from snapwright.texture.grid import TexelGrid
from tests.texture_network import texel_errors, texel_truth, truth_project

TEXELS_PER_METRE = 50
SETTINGS = PhotoSettings(photos=14, width=640, height=480, seed=3, exposure=0.3, white_balance=0.05, occluders=6)


@pytest.fixture(scope="module")
def textured(tmp_path_factory):
    """The truth project, textured once (the op under test), and its network's truth."""
    folder = tmp_path_factory.mktemp("texture")
    truth = truth_project(folder, "gable", SETTINGS)
    project = truth.open()
    project.apply({"op": "texture_polygons", "texels_per_metre": TEXELS_PER_METRE})
    yield truth, project
    project.close()


def _texture(project: Project, pid: int):
    record, (_, png, mask, meta) = project.texture(pid)
    return record, decode_png(png), decode_mask(mask), meta


def test_texels_of_unoccluded_best_shots_match_the_albedo(textured):
    truth, project = textured
    made = truth.made
    errors, occluded = [], 0
    for pid in sorted(project.model.textures):
        record, image, mask, _ = _texture(project, pid)
        assert image.shape[:2] == mask.shape == (record["height"], record["width"])
        texels = texel_truth(made, record, mask)
        clear = np.zeros(len(texels.flat), bool)
        for shot in np.unique(texels.source).tolist():
            at = texels.source == shot
            clear[at] = made.unoccluded(texels.points[at], shot)
        clear &= texels.faces >= 0
        occluded += int((~clear).sum())
        errors.append(texel_errors(image, texels)[clear])
    errors = np.concatenate(errors)
    print(f"texels of unoccluded best shots: {len(errors)}, mean error {errors.mean():.2f}/255 "
          f"(median {np.median(errors):.2f}); texels whose best shot an occluder blocks: {occluded}")
    assert len(errors) > 100_000
    assert occluded > 500, "the occluders hide no texel of any best shot: the test would not test them"
    assert errors.mean() < 8.0


def test_poisson_blending_removes_the_seams(textured):
    _, project = textured
    pairs = before = after = 0.0
    for pid in project.model.textures:
        stats = _texture(project, pid)[3]["stats"]
        if stats["seam_pairs"]:
            pairs += stats["seam_pairs"]
            before += stats["seam_pairs"] * stats["seam_step_before"]
            after += stats["seam_pairs"] * stats["seam_step_after"]
    print(f"seam steps over {int(pairs)} texel pairs: {before / pairs:.2f}/255 before blending, "
          f"{after / pairs:.2f}/255 after")
    assert pairs > 1000
    assert before / pairs > 5.0, "the photos' exposures differ by 30 %: the seams must show before blending"
    assert after / pairs <= 2.0


def _occluded_texels(made, project: Project):
    """The polygon whose best shots an occluder blocks at the most texels: (pid, record, image,
    mask, truth, blocked)."""
    best = None
    for pid in sorted(project.model.textures):
        record, image, mask, _ = _texture(project, pid)
        texels = texel_truth(made, record, mask)
        blocked = np.zeros(len(texels.flat), bool)
        for shot in np.unique(texels.source).tolist():
            at = texels.source == shot
            blocked[at] = ~made.unoccluded(texels.points[at], shot)
        blocked &= texels.faces >= 0
        if best is None or blocked.sum() > best[-1].sum():
            best = (pid, record, image, mask, texels, blocked)
    return best


def _zigzag(grid: TexelGrid, flat: np.ndarray, radius: float) -> list[list[float]]:
    """A stroke of rows ``radius`` apart over the bounding box of the texels ``flat``."""
    rows, columns = np.divmod(flat, grid.width)
    step = radius * grid.texels_per_metre
    points = []
    for k, row in enumerate(np.arange(rows.min(), rows.max() + step, step)):
        ends = (columns.min(), columns.max()) if k % 2 == 0 else (columns.max(), columns.min())
        for column in ends:
            points.append((grid.origin + (column + 0.5) / grid.texels_per_metre * grid.u
                           + (row + 0.5) / grid.texels_per_metre * grid.v).tolist())
    return points


def test_brushing_from_an_unoccluded_shot_removes_the_occluder(textured):
    truth, project = textured
    made = truth.made
    pid, record, image, mask, texels, blocked = _occluded_texels(made, project)
    region = texels.flat[blocked]
    points = texels.points[blocked]
    seen_by = _texture(project, pid)[3]["seen"]
    clear = {shot: int(made.unoccluded(points, shot).sum()) for shot in seen_by}
    shot = max(clear, key=clear.get)
    grid = TexelGrid.of_record(record)
    radius = 4 / TEXELS_PER_METRE
    before_errors = texel_errors(image, texels)[blocked]
    project.apply({"op": "brush_texture", "polygon": pid, "shot": shot, "points": _zigzag(grid, region, radius),
                   "radius": radius})
    new_record, new_image, new_mask, _ = _texture(project, pid)
    assert new_record["version"] != record["version"] and shot in new_record["sources"]
    painted = np.isin(region, np.flatnonzero(new_mask.ravel() == shot))
    after = texel_truth(made, new_record, new_mask)
    at = np.isin(after.flat, region[painted])
    clear_now = made.unoccluded(after.points[at], shot)
    after_errors = texel_errors(new_image, after)[at][clear_now]
    print(f"polygon {pid}: {blocked.sum()} texels behind an occluder in their best shot, error "
          f"{before_errors.mean():.1f}/255; brushed from shot {shot}: {painted.sum()} repainted, "
          f"{clear_now.sum()} of them clear in it, error {after_errors.mean():.2f}/255, "
          f"{new_record['unreached']} stroke texels the shot cannot see")
    assert before_errors.mean() > 8.0
    assert painted.mean() > 0.8 and clear_now.mean() > 0.9
    assert after_errors.mean() < 8.0
    project.undo()
    assert project.model.textures[pid] == record


def test_texture_and_brush_ops_undo_exactly_and_survive_reopening(textured, tmp_path):
    truth, project = textured
    copy = tmp_path / "copy.snapwright"
    project.store.db.execute(f"VACUUM INTO '{copy}'")
    project = Project.open(copy)
    pid = max(project.model.textures, key=lambda k: project.model.textures[k]["width"])
    start = project.model.canonical()
    record = record_at_start = project.model.textures[pid]
    grid = TexelGrid.of_record(record)
    centre = (grid.origin + grid.width / 2 / grid.texels_per_metre * grid.u
              + grid.height / 2 / grid.texels_per_metre * grid.v)
    shot = [s for s in _texture(project, pid)[3]["seen"] if s not in record["sources"]] or record["sources"]
    project.apply({"op": "brush_texture", "polygon": pid, "shot": shot[0], "points": [centre.tolist()], "radius": 0.3})
    brushed = project.model.canonical()
    project.apply({"op": "texture_polygons", "polygons": [pid], "texels_per_metre": 20, "shadows": False})
    assert project.model.textures[pid]["width"] < record["width"]
    retextured = project.model.canonical()
    project.undo()
    assert project.model.canonical() == brushed
    project.undo()
    assert project.model.canonical() == start and project.model.textures[pid] == record
    project.redo()
    project.redo()
    assert project.model.canonical() == retextured
    version = project.model.textures[pid]["version"]
    project.apply({"op": "delete_polygon", "polygon": pid})
    assert pid not in project.model.textures and pid not in {t["polygon"] for t in project.model_json()["textures"]}
    project.undo()
    project.close()
    reopened = Project.open(copy)
    try:
        assert reopened.model.canonical() == retextured
        record, (_, png, mask, _) = reopened.texture(pid)
        assert record["version"] == version
        assert decode_png(png).shape[:2] == decode_mask(mask).shape == (record["height"], record["width"])
        first = json.loads(start)["texture"][str(pid)]["version"]
        assert decode_mask(reopened.texture(pid, first)[1][2]).shape == (record_at_start["height"],
                                                                            record_at_start["width"])
        reopened.undo()
        reopened.undo()
        assert reopened.model.canonical() == start
    finally:
        reopened.close()


def test_bad_texture_input_is_refused_with_a_reason(textured, tmp_path):
    truth, project = textured
    bare = Project.from_polygons(tmp_path / "bare.snapwright", polygons_from_mesh(truth.made.truth))
    try:
        with pytest.raises(EditError, match="no photo network"):
            bare.apply({"op": "texture_polygons"})
    finally:
        bare.close()
    pid = next(iter(project.model.textures))
    record = project.model.textures[pid]
    before = project.model.canonical()
    centre = (np.asarray(record["origin"]) + 0.3 * np.asarray(record["u"]) + 0.3 * np.asarray(record["v"])).tolist()
    shot = record["sources"][0]
    cases = [
        ({"op": "texture_polygons", "polygons": [99999]}, "polygons", "no polygon with id 99999"),
        ({"op": "texture_polygons", "polygons": "all"}, "polygons", "must list polygon ids"),
        ({"op": "texture_polygons", "texels_per_metre": 0}, "texels_per_metre", "between 1 and 5000"),
        ({"op": "texture_polygons", "texels_per_metre": "many"}, "texels_per_metre", "must be a number"),
        ({"op": "texture_polygons", "texels_per_metre": 4000}, "texels_per_metre", "GB"),
        ({"op": "texture_polygons", "shadows": "yes"}, "shadows", "true or false"),
        ({"op": "brush_texture", "polygon": 99999, "shot": shot, "points": [centre], "radius": 0.2}, "polygon",
         "no polygon"),
        ({"op": "brush_texture", "polygon": pid, "shot": 999, "points": [centre], "radius": 0.2}, "shot", "no shot"),
        ({"op": "brush_texture", "polygon": pid, "shot": shot, "points": [centre], "radius": 0}, "radius",
         "positive number"),
        ({"op": "brush_texture", "polygon": pid, "shot": shot, "points": [centre], "radius": -1}, "radius",
         "positive number"),
        ({"op": "brush_texture", "polygon": pid, "shot": shot, "points": [], "radius": 0.2}, "points", "non-empty"),
        ({"op": "brush_texture", "polygon": pid, "shot": shot,
          "points": [(np.asarray(centre) + 2.0 * TexelGrid.of_record(record).normal).tolist()], "radius": 0.2},
         "points", "off the polygon's plane"),
        ({"op": "brush_texture", "polygon": pid, "shot": shot,
          "points": [(np.asarray(centre) - 50.0 * np.asarray(record["u"])).tolist()], "radius": 0.2},
         "points", "misses polygon"),
    ]
    for request, source, reason in cases:
        with pytest.raises(EditError, match=reason) as caught:
            project.apply(request)
        assert caught.value.source == source, request
    untextured = next(p for p in project.model.polygons if p not in project.model.textures)
    with pytest.raises(EditError, match="no texture yet"):
        project.apply({"op": "brush_texture", "polygon": untextured, "shot": shot, "points": [centre], "radius": 0.2})
    assert project.model.canonical() == before

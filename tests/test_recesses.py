"""Recessed windows and doors found in the points and modeled in the automatic reconstruction."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.geometry import closed_by_index, triangulate_mesh
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.recesses import find_recesses
from snapwright.synth import ScanSettings, make_building, simulate_scan
from snapwright.synth.parts import box
from snapwright.synth.surface import Opening, cut_opening, surface_mesh, union_pieces

NOISE = 0.005   # x diagonal: the accuracy acceptance's noise (bench/accept_snap.py)
FRONT = np.array([0.0, -1.0, 0.0])
# (centre u, bottom z, width, height, label) on the front wall y = 0 of a 10 x 6 x 6 m block
OPENINGS = [(2.0, 1.0, 1.2, 1.5, "window"), (7.8, 1.0, 1.2, 1.5, "window"), (5.0, 0.15, 1.1, 2.1, "door")]
DEPTH = 0.12


def _signed_volume(mesh) -> float:
    triangles, _ = triangulate_mesh(mesh)
    a, b, c = (mesh.vertices[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


@pytest.fixture(scope="module")
def facade():
    """A block with two recessed windows and a door in its front wall, its scan and reconstruction."""
    pieces = union_pieces([box(0, 10, 0, 6, 0, 6, "block")])
    rings = []
    for u, bottom, width, height, label in OPENINGS:
        made = cut_opening(pieces, Opening(np.array([u, 0.0, bottom + height / 2]), FRONT, width, height, DEPTH,
                                           label))
        rings += [(made[0], label)] + [(ring, "wall") for ring in made[1:]]
    truth = surface_mesh(pieces, rings)
    scan = simulate_scan(truth, ScanSettings(noise=NOISE, scanners="all", seed=3))
    return truth, scan, reconstruct(scan)


def test_the_openings_are_found_and_modeled_where_they_are(facade):
    truth, scan, result = facade
    openings = result.report()["openings"]
    assert (openings["found"], openings["modeled"], openings["skipped"]) == (3, 3, 0)
    sigma = NOISE * scan.diagonal
    panes = {name: result.mesh.vertices[face] for face, name, group in
             zip(result.mesh.faces, result.mesh.objects, result.mesh.groups) if group in ("window", "door")}
    assert sorted(name.split("_")[0] for name in panes) == ["door", "window", "window"]
    for u, bottom, width, height, label in OPENINGS:
        corners = np.array([[u - width / 2, DEPTH, bottom], [u + width / 2, DEPTH, bottom],
                            [u + width / 2, DEPTH, bottom + height], [u - width / 2, DEPTH, bottom + height]])
        # the pane whose centre is nearest; it must carry the right label
        name, pane = min(panes.items(), key=lambda item: np.linalg.norm(item[1].mean(axis=0) - corners.mean(axis=0)))
        assert name.startswith(label)
        # an edge rests on the ~100 points of its blurred step and the tens of points of its reveal,
        # each off by sigma: a standard error near sigma / 8 per edge and the depth, so a corner
        # (two edges and the depth) within sigma / 2 is three of them
        error = np.min(np.linalg.norm(pane[:, None] - corners[None], axis=2), axis=0)
        assert error.max() <= sigma / 2, (label, error / sigma)
    # the two windows line up in the truth: their holes' sills and heads are placed together, exactly
    rims: dict[str, set] = {}
    for face, name in zip(result.mesh.faces, result.mesh.objects):
        if name.startswith("reveal_"):      # a reveal runs from two corners of the hole to the pane
            rims.setdefault(name.split("_")[1], set()).update(result.mesh.vertices[face[:2], 2].tolist())
    windows = [name.split("_")[1] for name in panes if name.startswith("window")]
    assert rims[windows[0]] == rims[windows[1]] and len(rims[windows[0]]) == 2
    assert result.report()["openings"]["aligned_edges"] >= 4


def test_the_model_with_openings_stays_closed_and_keeps_the_volume(facade):
    truth, scan, result = facade
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    assert len(set(result.mesh.objects)) == 6 + 5 * len(OPENINGS)   # each opening: a pane and four reveals
    # each face rests on thousands of points: its plane lies within about sigma / 50 of the truth's
    # (sigma / sqrt(N), with room for the snapping's pull), so the volume is within that times the
    # surface; the recesses take more than that away, so a model without them would fail
    sigma = NOISE * scan.diagonal
    bound = sigma / 50 * 2 * (10 * 6 + 10 * 6 + 6 * 6)
    assert bound < sum(width * height * DEPTH for _, _, width, height, _ in OPENINGS)
    assert abs(_signed_volume(result.mesh) - _signed_volume(truth)) <= bound
    bare = reconstruct(scan, openings=False)
    assert len(set(bare.mesh.objects)) == 6 and bare.report()["openings"] is None
    assert abs(_signed_volume(bare.mesh) - _signed_volume(truth)) > bound


def test_a_flat_wall_at_the_same_noise_has_no_openings():
    rng = np.random.default_rng(5)
    plane = Plane(np.array([0.0, -1.0, 0.0]), 0.0)
    sigma = NOISE * np.sqrt(10 ** 2 + 6 ** 2 + 6 ** 2)
    for _ in range(3):
        count = rng.poisson(300 * 10 * 6)
        points = np.column_stack([rng.uniform(0, 10, count), np.zeros(count), rng.uniform(0, 6, count)])
        points += rng.normal(0, sigma, points.shape)
        assert find_recesses(plane, points, sigma) == []
    # the same wall with a pane 0.12 m behind it and a panel as far in front: both found (the flat
    # wall's none is no blindness), the panel as standing out (negative depth, never cut in)
    behind = (np.abs(points[:, 0] - 3) < 0.6) & (np.abs(points[:, 2] - 3) < 0.75)
    points[behind, 1] += DEPTH
    front = (np.abs(points[:, 0] - 7) < 0.6) & (np.abs(points[:, 2] - 3) < 0.75)
    points[front, 1] -= DEPTH
    found = sorted(find_recesses(plane, points, sigma), key=lambda r: r.box[0, 0])
    assert [round(r.box.mean(axis=0)[0]) for r in found] == [3, 7]
    assert found[0].depth == pytest.approx(DEPTH, abs=sigma / 4) and found[1].depth == pytest.approx(-DEPTH, abs=sigma / 4)


def test_a_gable_house_with_details_gets_its_windows_as_window_polygons():
    truth = make_building("gable", 0, details=True)
    result = reconstruct(simulate_scan(truth, ScanSettings(noise=NOISE, scanners="all", seed=0)))
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    windows = [p for p in result.polygons if p.label == "window"]
    truth_windows = {name for name in truth.objects if name.startswith("window")}
    assert len(windows) >= len(truth_windows) - 1
    walls = [p for p in result.polygons if p.segment >= 0 and abs(p.plane.normal[2]) < 0.2]
    # each window pane lies behind a wall, parallel to it, with the wall's hole round it
    for window in windows:
        assert max(abs(window.plane.normal @ wall.plane.normal) for wall in walls) > 1 - 1e-6
    assert sum(len(wall.holes) for wall in walls) == result.report()["openings"]["modeled"]


def test_a_noise_free_scan_finds_no_openings_and_does_not_fail():
    # the measured noise is ~0 there: the edge search must not step by a vanishing sigma
    cloud = simulate_scan(make_building("mono-pitch", 2, details=False), ScanSettings(scanners="all", density=30))
    result = reconstruct(cloud)
    assert result.snapping["watertight"]
    assert result.report()["openings"]["found"] == 0

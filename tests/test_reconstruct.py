"""Reconstruction phase 1: each stage on known geometry, the whole pipeline on synthetic and real scans."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import shapely

from snapwright import SnapwrightError
from snapwright.evaluate.faces import compare_faces
from snapwright.geometry import edge_use_counts
from snapwright.io import PointCloud, read_cloud, read_mesh
from snapwright.labels import UNLABELLED
from snapwright.recon import reconstruct
from snapwright.recon.planes import lmeds_plane
from snapwright.recon.ransac import RansacSettings, segment_planes
from snapwright.recon.straighten import StraightenSettings, straighten_ring
from snapwright.synth import ScanSettings, make_building, simulate_scan
from shared_data import shared_data


def _noisy_outline(corners: np.ndarray, step: float, noise: float, rng) -> np.ndarray:
    pieces = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        t = np.linspace(0, 1, int(np.linalg.norm(b - a) / step), endpoint=False)[:, None]
        pieces.append(a + t * (b - a))
    ring = np.vstack(pieces)
    return ring + rng.normal(0, noise, ring.shape)


def test_straightening_recovers_the_corners_of_a_noisy_concave_outline():
    corners = np.array([[0, 0], [10, 0], [10, 4], [4, 4], [4, 8], [0, 8.0]])
    ring = _noisy_outline(corners, 0.06, 0.05, np.random.default_rng(0))
    result = straighten_ring(ring, StraightenSettings(d_max=0.5))
    assert len(result) == 6
    gaps = np.linalg.norm(corners[:, None] - result[None], axis=2).min(axis=1)
    assert gaps.max() < 0.1


def test_lmeds_finds_the_dominant_plane_beside_a_parallel_structure():
    rng = np.random.default_rng(1)
    facade = np.column_stack([rng.uniform(0, 10, 6000), rng.uniform(0, 6, 6000), rng.normal(0, 0.01, 6000)])
    panes = np.column_stack([rng.uniform(2, 8, 4000), rng.uniform(1, 5, 4000), rng.normal(-0.3, 0.01, 4000)])
    normal, offset, members = lmeds_plane(np.vstack([facade, panes]), rng)
    assert abs(abs(normal[2]) - 1) < 1e-5 and abs(offset) < 2e-3
    assert members[:6000].mean() > 0.98 and members[6000:].mean() < 0.01


def test_panes_within_the_noise_do_not_shift_the_plane():
    rng = np.random.default_rng(2)
    sigma = 0.05
    wall = np.column_stack([rng.uniform(0, 10, 20000), rng.uniform(0, 6, 20000), rng.normal(0, sigma, 20000)])
    in_pane = (np.mod(wall[:, 0], 2.5) < 1.2) & (wall[:, 1] > 1) & (wall[:, 1] < 2.4)
    wall[in_pane, 2] -= 0.08       # panes set back by 1.6 noise deviations
    plain = np.abs(wall[:, 2].mean())
    _, offset, _ = lmeds_plane(wall, rng)
    assert abs(offset) < 0.5 * plain   # measured: 0.37 of the plain least-squares bias


def test_ransac_is_deterministic_and_leaves_clutter_unclaimed():
    truth = make_building("gable", 4)
    scan = simulate_scan(truth, ScanSettings(density=80, scanners="all", seed=4, outliers=0.05))
    settings = RansacSettings(epsilon=0.1, cluster_epsilon=0.5, min_points=100, seed=7)
    first, planes = segment_planes(scan.points, scan.normals, settings)
    again, _ = segment_planes(scan.points, scan.normals, settings)
    np.testing.assert_array_equal(first, again)
    sizes = np.bincount(first[first >= 0])
    largest = [planes[k][0] for k in np.argsort(-sizes)[:6]]
    vertical = sum(abs(n[2]) < 0.01 for n in largest)
    sloped = sum(0.3 < abs(n[2]) < 0.95 for n in largest)
    assert (vertical, sloped) == (4, 2)       # the four walls and the two roof planes come first
    outliers = scan.attributes["label"] == UNLABELLED
    assert np.mean(first[outliers] < 0) > 0.95


@pytest.mark.parametrize("kind,seed", [("gable", 0), ("tower", 1), ("l-shaped", 2), ("hip", 1), ("setback", 0)])
def test_every_large_face_gets_one_accurate_polygon(kind, seed):
    """Issue 3's acceptance, face by face, with its thresholds (bench/accept_reconstruct.py runs
    every type and seed, where some of the dormer's small faces and hip seed 2's door still fail)."""
    truth = make_building(kind, seed)
    scan = simulate_scan(truth, ScanSettings(density=300, noise=0.005, scanners="all", seed=seed))
    result = reconstruct(scan, snap=False)
    reports = compare_faces(result.soup, result.segments, scan, truth)
    assert len(reports) >= 6
    for face in reports:
        assert face.polygons == 1, face
        assert face.normal_degrees <= 0.2, face
        assert face.offset <= 0.0002, face
        assert face.corner_error <= 0.01, face
        assert face.vertices <= 2 * face.truth_vertices, face


def test_outliers_and_holes_make_no_polygon():
    truth = make_building("hip", 2)
    scan = simulate_scan(truth, ScanSettings(density=200, noise=0.005, scanners="all", seed=2, holes=3,
                                             outliers=0.01))
    result = reconstruct(scan)
    assert len(result.soup) >= 6
    outlier = scan.attributes["label"] == UNLABELLED
    for polygon in result.soup:
        index = np.flatnonzero(result.segments == polygon.segment)
        flat = polygon.plane.to_2d(scan.points[index])
        inside = index[shapely.contains_xy(polygon.shape, flat[:, 0], flat[:, 1])]
        assert outlier[inside].mean() < 0.02


def test_same_seed_same_model_and_normals_estimated_when_missing():
    truth = make_building("mono-pitch", 1)
    scan = simulate_scan(truth, ScanSettings(density=100, noise=0.002, scanners="ring", seed=1, normals=False))
    a, b = reconstruct(scan, seed=3), reconstruct(scan, seed=3)
    assert len(a.polygons) == len(b.polygons) >= 4
    for p, q in zip(a.polygons, b.polygons):
        np.testing.assert_array_equal(p.exterior, q.exterior)


def test_bad_parameters_are_refused_by_name(cloud):
    with pytest.raises(SnapwrightError, match="epsilon"):
        reconstruct(cloud, epsilon=-1.0)
    with pytest.raises(SnapwrightError, match="unknown parameter"):
        reconstruct(cloud, epsilonn=1.0)
    with pytest.raises(SnapwrightError, match="at least 3"):
        reconstruct(PointCloud(np.zeros((2, 3))))


def test_every_city3d_building_gives_roof_polygons():
    for path in sorted(shared_data("city3d").glob("*.ply")):
        result = reconstruct(read_cloud(path))
        for polygons in (result.soup, result.polygons):     # phase 1's, and after snapping
            roofs = [p for p in polygons if p.plane.normal[2] > 0.3]
            assert roofs, path
            for polygon in polygons:
                assert polygon.area > 0 and polygon.shape.is_valid, (path, polygon)


def test_reconstruct_command_writes_model_report_and_pictures(tmp_path):
    cloud, model = tmp_path / "scan.ply", tmp_path / "model.obj"
    report, pictures = tmp_path / "report.json", tmp_path / "debug"
    run = lambda *args: subprocess.run([sys.executable, "-m", "snapwright.cli", *args], capture_output=True, text=True)
    assert run("synth", "hip", "-o", str(cloud), "--density", "60", "--noise", "0.002", "--scanners", "all").returncode == 0
    done = run("reconstruct", str(cloud), "-o", str(model), "--report", str(report), "--debug-dir", str(pictures))
    assert done.returncode == 0, done.stderr
    data = json.loads(report.read_text())
    assert set(data) >= {"points", "segments", "unclaimed", "polygons", "vertices", "seconds"}
    assert data["polygons"] >= 6 and data["seconds"]["total"] > 0
    assert {"normals", "segmentation", "boundaries", "straightening", "total"} <= set(data["seconds"])
    assert len(read_mesh(model).faces) >= data["polygons"]
    assert (pictures / "segments.png").stat().st_size > 10_000
    assert (pictures / "model.png").stat().st_size > 10_000
    assert len(list((pictures / "polygons").glob("segment_*.png"))) == data["segments"]
    refused = run("reconstruct", str(cloud), "-o", str(model), "--epsilon", "-2")
    assert refused.returncode == 2 and "--epsilon" in refused.stderr and "Traceback" not in refused.stderr


@pytest.mark.parametrize("points", [np.random.default_rng(5).random((20, 3)),
                                    np.column_stack([np.linspace(0, 10, 300), np.zeros(300), np.zeros(300)]),
                                    np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])])
def test_degenerate_clouds_give_no_polygons_and_no_crash(points):
    result = reconstruct(PointCloud(points))
    assert result.polygons == []
    assert result.report()["points"] == len(points)


def test_city3d_simple_houses_come_out_closed(tmp_path):
    # airborne scans: roofs only; walls are extruded where snapping closed the roofs, and the
    # 2.5D closure (snap.roofprisms) stands the roof planes on the ground where it did not
    # (BENCHMARKS.md lists every file; block_001 takes too long for the suite); closed as the
    # projects the editor opens, too (a project keeps every polygon planar: a bent face opens it)
    from snapwright.model.project import Project
    closures = []
    for path in sorted(shared_data("city3d").glob("building_*.ply")):
        cloud = read_cloud(path)
        result = reconstruct(cloud)
        assert result.snapping["watertight"], path
        assert all(count == 2 for count in edge_use_counts(result.mesh).values()), path
        closures.append(result.snapping["closure"])
        project = Project.from_reconstruction(tmp_path / f"{path.stem}.snapwright", cloud, result, {}, source=path)
        try:
            assert project.closed, path
        finally:
            project.close()
    assert len(closures) == 40 and "lod1" not in closures
    assert closures.count("snapped") >= 5 and closures.count("2.5d") >= 30

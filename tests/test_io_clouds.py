"""Every cloud format in both directions, with normals, colours and extra attributes kept."""

from __future__ import annotations


import numpy as np
import plyfile
import pytest

from snapwright.io import PointCloud, read_cloud, voxel_thin, write_cloud
from snapwright.io.e57 import write_e57_cloud
from snapwright.io.las import read_las_cloud
from snapwright.io.ply import write_ply_cloud
from shared_data import shared_data



def assert_same(a: PointCloud, b: PointCloud, tolerance: float, normals=True, attributes=("label", "weight")):
    assert len(a) == len(b)
    np.testing.assert_allclose(a.points, b.points, atol=tolerance)
    if normals:
        np.testing.assert_allclose(a.normals, b.normals, atol=1e-6)
    np.testing.assert_array_equal(a.colors, b.colors)
    for name in attributes:
        np.testing.assert_allclose(a.attributes[name], b.attributes[name], atol=1e-6)


@pytest.mark.parametrize("extension", [".ply", ".xyz", ".pts", ".txt", ".las", ".laz"])
def test_round_trip_keeps_everything(tmp_path, cloud, extension):
    path = tmp_path / f"cloud{extension}"
    write_cloud(cloud, path)
    assert_same(read_cloud(path), cloud, tolerance=1e-4)


@pytest.mark.parametrize("text,byte_order", [(True, "="), (False, "<"), (False, ">")])
def test_ply_encodings_and_any_property_order(tmp_path, cloud, text, byte_order):
    table = np.empty(len(cloud), dtype=[("intensity", "f4"), ("blue", "u1"), ("z", "f8"), ("nx", "f4"),
                                        ("x", "f8"), ("green", "u1"), ("ny", "f4"), ("y", "f8"),
                                        ("red", "u1"), ("nz", "f4")])
    for axis, name in enumerate("xyz"):
        table[name] = cloud.points[:, axis]
        table["n" + name] = cloud.normals[:, axis]
    for channel, name in enumerate(("red", "green", "blue")):
        table[name] = cloud.colors[:, channel]
    table["intensity"] = cloud.attributes["weight"]
    path = tmp_path / "shuffled.ply"
    plyfile.PlyData([plyfile.PlyElement.describe(table, "vertex")], text=text, byte_order=byte_order).write(str(path))
    result = read_cloud(path)
    assert_same(result, cloud, tolerance=1e-9, attributes=())
    np.testing.assert_allclose(result.attributes["intensity"], cloud.attributes["weight"], rtol=1e-6)


def test_ply_writer_ascii_and_big_endian(tmp_path, cloud):
    for options in ({"binary": False}, {"binary": True, "byte_order": ">"}):
        path = tmp_path / "out.ply"
        write_ply_cloud(cloud, path, **options)
        assert_same(read_cloud(path), cloud, tolerance=1e-9)


def test_text_variants(tmp_path):
    (tmp_path / "plain.xyz").write_text("1 2 3\n4 5 6\n")
    (tmp_path / "comma.txt").write_text("x,y,z,intensity\n1,2,3,7\n4,5,6,8\n")
    (tmp_path / "rgb.xyz").write_text("1 2 3 255 0 10\n4 5 6 0 128 20\n")
    (tmp_path / "normals.xyz").write_text("1 2 3 0 0 1\n4 5 6 0.6 0.8 0\n")
    (tmp_path / "scan.pts").write_text("2\n1 2 3 -120 200 100 50\n4 5 6 -100 10 20 30\n")
    plain = read_cloud(tmp_path / "plain.xyz")
    np.testing.assert_array_equal(plain.points, [[1, 2, 3], [4, 5, 6]])
    assert plain.normals is None and plain.colors is None
    assert read_cloud(tmp_path / "comma.txt").attributes["intensity"].tolist() == [7, 8]
    assert read_cloud(tmp_path / "rgb.xyz").colors.tolist() == [[255, 0, 10], [0, 128, 20]]
    np.testing.assert_allclose(read_cloud(tmp_path / "normals.xyz").normals, [[0, 0, 1], [0.6, 0.8, 0]])
    pts = read_cloud(tmp_path / "scan.pts")
    assert pts.attributes["intensity"].tolist() == [-120, -100]
    assert pts.colors.tolist() == [[200, 100, 50], [10, 20, 30]]


def test_e57_merges_scans_with_their_poses(tmp_path, cloud):
    half = len(cloud) // 2
    scans = cloud.subset(np.arange(len(cloud)))
    scans.attributes["scan"] = (np.arange(len(cloud)) >= half).astype(np.uint16)
    angle = np.radians(30)
    poses = [(np.array([1.0, 0, 0, 0]), np.array([10.0, 0, 0])),
             (np.array([np.cos(angle / 2), 0, 0, np.sin(angle / 2)]), np.array([-5.0, 3.0, 1.0]))]
    path = tmp_path / "two_scans.e57"
    write_e57_cloud(scans, path, poses)
    result = read_cloud(path)
    assert len(result) == len(cloud)
    # points come back in the global frame: the poses were applied on reading
    np.testing.assert_allclose(result.points, cloud.points, atol=1e-3)
    np.testing.assert_array_equal(result.colors, cloud.colors)
    assert sorted(np.unique(result.attributes["scan"])) == [0, 1]


def test_e57_single_scan_round_trip(tmp_path, cloud):
    path = tmp_path / "one.e57"
    write_cloud(cloud, path)
    result = read_cloud(path)
    np.testing.assert_allclose(result.points, cloud.points, atol=1e-3)
    np.testing.assert_array_equal(result.colors, cloud.colors)


def test_las_chunked_reading_matches_whole_file(tmp_path, cloud):
    path = tmp_path / "chunks.laz"
    write_cloud(cloud, path)
    whole = read_las_cloud(path)
    chunked = read_las_cloud(path, chunk_points=37)
    assert_same(chunked, whole, tolerance=0)


def test_streamed_voxel_thinning_equals_thinning_in_memory(tmp_path, cloud):
    path = tmp_path / "thin.laz"
    write_cloud(cloud, path)
    streamed = read_las_cloud(path, voxel=20.0, chunk_points=50)
    in_memory = voxel_thin(read_las_cloud(path), 20.0)
    np.testing.assert_array_equal(streamed.points, in_memory.points)
    origin = cloud.points.min(axis=0)
    occupied = {tuple(k) for k in np.floor((streamed.points - origin) / 20.0).astype(int)}
    assert len(streamed) < len(cloud)
    assert len(occupied) == len(streamed)  # one point per voxel


def test_every_city3d_file_reads_with_normals_and_colours():
    city3d = shared_data("city3d")
    files = sorted(city3d.glob("*.ply"))
    assert len(files) == 41
    for path in files:
        result = read_cloud(path)
        assert len(result) > 0, path
        assert result.normals is not None and result.colors is not None, path
        lengths = np.linalg.norm(result.normals, axis=1)
        assert np.allclose(lengths, 1, atol=1e-3), path
    assert len(read_cloud(city3d / "block_001.ply")) == 57_379

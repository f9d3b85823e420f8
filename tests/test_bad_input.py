"""Bad input gets one clear line naming the file and the reason, exit status 2, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import laspy
import numpy as np
import pytest

from snapwright import SnapwrightError
from snapwright.io import read_cloud, read_mesh, write_cloud


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "snapwright.cli", *args], capture_output=True, text=True)


def assert_refused(path, words: str, reader=read_cloud):
    with pytest.raises(SnapwrightError) as caught:
        reader(path)
    assert str(path) in str(caught.value)
    assert words in caught.value.reason, caught.value.reason
    result = run_cli("info", str(path))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in result.stderr
    assert result.stdout == ""


def ply_header(count: int, fmt: str = "binary_little_endian") -> bytes:
    return (f"ply\nformat {fmt} 1.0\nelement vertex {count}\nproperty float x\nproperty float y\n"
            f"property float z\nend_header\n").encode()


def test_missing_file(tmp_path):
    assert_refused(tmp_path / "absent.ply", "no such file")


BAD_FILES = {
    # name: (file contents, words the reason must contain)
    "cloud.abc": (b"1 2 3\n", "unknown"),
    "short.ply": (ply_header(100) + np.zeros(10 * 3, "<f4").tobytes(), "not a readable PLY"),
    "liar.ply": (ply_header(5) + np.zeros(50 * 3, "<f4").tobytes(), "declares"),
    "liar_ascii.ply": (ply_header(2, "ascii") + b"0 0 0\n1 1 1\n2 2 2\n", "declares"),
    "garbage.ply": (b"\x00\xff not a ply at all", "not a readable PLY"),
    "bad.xyz": (b"1 2 3\n4 five 6\n", "malformed row"),
    "liar.pts": (b"5\n1 2 3\n4 5 6\n", "declares 5 points"),
    "nan.xyz": (b"1 2 3\nnan 5 6\n7 inf 9\n", "NaN or infinite"),
    "fake.e57": (b"ASTM-E57" + b"\x00" * 100, "not a readable E57"),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_cloud_file(tmp_path, name):
    contents, words = BAD_FILES[name]
    path = tmp_path / name
    path.write_bytes(contents)
    assert_refused(path, words)


@pytest.mark.parametrize("extension", [".ply", ".xyz", ".laz"])
def test_zero_points(tmp_path, extension):
    path = tmp_path / f"empty{extension}"
    if extension == ".ply":
        path.write_bytes(ply_header(0))
    elif extension == ".xyz":
        path.write_text("\n\n")
    else:
        laspy.LasData(laspy.LasHeader(point_format=6, version="1.4")).write(path)
    assert_refused(path, "zero points")


def test_truncated_laz(tmp_path, cloud):
    path = tmp_path / "cut.laz"
    write_cloud(cloud, path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert_refused(path, "LAS/LAZ")


def test_obj_with_face_to_missing_vertex(tmp_path):
    path = tmp_path / "broken.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    assert_refused(path, "not defined", reader=read_mesh)


def test_obj_without_faces(tmp_path):
    path = tmp_path / "nofaces.obj"
    path.write_text("v 0 0 0\n")
    assert_refused(path, "no faces", reader=read_mesh)


def test_folder_instead_of_file(tmp_path):
    folder = tmp_path / "dir.ply"
    folder.mkdir()
    assert_refused(folder, "folder")


def test_absurd_synth_parameters_are_refused_by_name(tmp_path):
    for option, value in (("--density", "-5"), ("--noise", "3"), ("--outliers", "nan")):
        result = run_cli("synth", "gable", "-o", str(tmp_path / "c.ply"), option, value)
        assert result.returncode == 2, option
        assert option in result.stderr and "Traceback" not in result.stderr


def test_unwritable_output(tmp_path):
    result = run_cli("synth", "gable", "-o", str(tmp_path / "no" / "such" / "dir" / "c.ply"), "--density", "5")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "c.ply" in result.stderr

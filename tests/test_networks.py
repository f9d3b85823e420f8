"""Photogrammetric networks: COLMAP (text, binary), Bundler, Metashape and Strecha readers and
writers, `snapwright network info`, undistortion, LSD segments, neighbourhoods, and a network
imported into a project."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from shared_data import shared_data
from snapwright.cli import main
from snapwright.errors import SnapwrightError
from snapwright.io.networks import (read_bundler, read_colmap, read_colmap_binary, read_colmap_text, read_metashape,
                                    read_network, read_strecha_camera, read_strecha_cameras, write_bundler,
                                    write_colmap_binary, write_colmap_text, write_metashape)
from snapwright.photo.network import Camera, Network, Shot
from snapwright.photo.report import network_report

DATA = shared_data()
REAL = ["sceaux_castle", "opensfm_lund", "strecha_castle_p19", "strecha_herzjesu_p25"]


# -- a synthetic network: random cameras around random points, exact projections --------------------
def look_at(centre: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    z = (target - centre) / np.linalg.norm(target - centre)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    return np.array([x, np.cross(z, x), z])           # rows: camera axes (x right, y down, z forward)


def synthetic_network(camera: Camera | None = None, shots: int = 6, points: int = 300, seed: int = 0,
                      cloud: np.ndarray | None = None) -> Network:
    rng = np.random.default_rng(seed)
    camera = camera or Camera(1, "SIMPLE_RADIAL", 640, 480, (500.0, 320.0, 240.0, -0.05))
    xyz = rng.uniform([-3, -3, 0], [3, 3, 3], (points, 3)) if cloud is None else cloud
    centre = xyz.mean(axis=0)
    radius = 3.0 * float(np.linalg.norm(xyz.max(axis=0) - xyz.min(axis=0)))
    network_shots = {}
    for k in range(shots):
        angle = 2 * np.pi * k / shots + rng.uniform(-0.1, 0.1)
        position = centre + [radius * np.cos(angle), radius * np.sin(angle), rng.uniform(0.5, 2.0)]
        R = look_at(position, centre + rng.normal(0, 0.1, 3))
        network_shots[k + 1] = Shot(k + 1, f"{k:04d}.png", camera, R, -R @ position)
    observations = []
    for point in xyz:
        seen = []
        for shot in network_shots.values():
            pixel, depth = shot.project(point)
            x, y = pixel[0]
            if depth[0] > 0 and 0 <= x < camera.width and 0 <= y < camera.height:
                seen.append((shot.id, float(x), float(y)))
        observations.append(seen)
    colors = rng.integers(0, 256, (len(xyz), 3)).astype(np.uint8)
    return Network(network_shots, xyz, colors, observations, source="synthetic")


def assert_same_network(a: Network, b: Network, pixel_tolerance: float = 1e-9) -> None:
    assert sorted(a.shots) == sorted(b.shots)
    for key in a.shots:
        assert a.shots[key].name == b.shots[key].name
        assert np.allclose(a.shots[key].R, b.shots[key].R, atol=1e-12)
        assert np.allclose(a.shots[key].t, b.shots[key].t, atol=1e-12)
        assert np.allclose(a.shots[key].camera.params, b.shots[key].camera.params)
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.colors, b.colors)
    for table_a, table_b in zip(a.observation_table(), b.observation_table()):
        assert np.allclose(table_a, table_b, atol=pixel_tolerance, rtol=0)


def write(folder: Path, files: dict[str, str]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


# -- COLMAP -----------------------------------------------------------------------------------------
COLMAP_CAMERAS = "# Camera list\n1 SIMPLE_PINHOLE 100 80 50 50 40\n"
COLMAP_IMAGES = ("# Image list\n"
                 "1 1 0 0 0 0 0 0 1 a.jpg\n"
                 "60 40 1 10 10 -1\n"
                 "2 1 0 0 0 -1 0 0 1 b.jpg\n"
                 "50 40 1\n"
                 "3 0.7071067811865476 0 0.7071067811865476 0 0 0 0 1 c.jpg\n"
                 "\n")
COLMAP_POINTS = "# 3D points\n1 1 0 5 255 10 0 0.0 1 0 2 0\n"


def colmap_files(**override) -> dict[str, str]:
    files = {"cameras.txt": COLMAP_CAMERAS, "images.txt": COLMAP_IMAGES, "points3D.txt": COLMAP_POINTS}
    files.update(override)
    return files


def test_colmap_text_hand_written(tmp_path):
    folder = write(tmp_path / "sparse", colmap_files())
    (tmp_path / "images").mkdir()
    (tmp_path / "images" / "a.jpg").write_bytes(b"not read")
    network = read_colmap(tmp_path)                    # found under sparse/, images/ beside it
    assert sorted(network.shots) == [1, 2, 3] and len(network.points) == 1
    assert network.shots[1].image == tmp_path / "images" / "a.jpg" and network.shots[2].image is None
    assert np.allclose(network.shots[2].center, [1, 0, 0])
    assert np.allclose(network.shots[3].R, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]])     # 90 degrees about y
    assert network.observations == [[(1, 60.0, 40.0), (2, 50.0, 40.0)]]
    assert network.colors.tolist() == [[255, 10, 0]]
    assert np.allclose(network.reprojection_errors(), 0)
    assert network_report(network)["reprojection_px"]["max"] < 1e-12
    assert read_network(folder / "images.txt").shots.keys() == network.shots.keys()


@pytest.mark.parametrize("camera", [
    Camera(1, "SIMPLE_PINHOLE", 640, 480, (500.0, 320.0, 240.0)),
    Camera(1, "PINHOLE", 640, 480, (500.0, 510.0, 318.0, 242.0)),
    Camera(1, "SIMPLE_RADIAL", 640, 480, (500.0, 320.0, 240.0, -0.05)),
    Camera(1, "RADIAL", 640, 480, (500.0, 320.0, 240.0, -0.05, 0.01)),
    Camera(1, "OPENCV", 640, 480, (500.0, 505.0, 321.0, 239.0, -0.05, 0.01, 0.001, -0.002)),
])
def test_colmap_round_trips(tmp_path, camera):
    network = synthetic_network(camera)
    assert sum(map(len, network.observations)) > 3 * len(network.points)
    write_colmap_text(network, tmp_path / "text")
    write_colmap_binary(network, tmp_path / "binary")
    from_text, from_binary = read_colmap(tmp_path / "text"), read_colmap(tmp_path / "binary")
    assert_same_network(network, from_text)
    assert_same_network(network, from_binary)
    assert network_report(from_text)["reprojection_px"]["max"] < 1e-6
    assert read_colmap_binary(tmp_path / "binary").shots[1].camera.model == camera.model
    # the text writer's ERROR column is the per-point error (0 here) and its files read as text again
    assert all(float(line.split()[7]) < 1e-6 for line in (tmp_path / "text" / "points3D.txt").read_text().splitlines()
               if not line.startswith("#"))
    assert_same_network(network, read_colmap_text(tmp_path / "text"))


def test_network_reprojection_vectorised_matches_loop():
    network = synthetic_network(seed=3)
    rng = np.random.default_rng(1)
    network.observations = [[(s, x + rng.normal(0, 0.3), y + rng.normal(0, 0.3)) for s, x, y in seen]
                            for seen in network.observations]
    loop = [np.hypot(*(network.shots[s].project(p)[0][0] - (x, y))) for p, seen in
            zip(network.points, network.observations) for s, x, y in seen]
    assert np.allclose(network.reprojection_errors(), loop)
    assert 0.2 < network_report(network)["reprojection_px"]["mean"] < 0.6


# -- Bundler ----------------------------------------------------------------------------------------
BUNDLE = """# Bundle file v0.3
3 1
100 0 0
1 0 0
0 1 0
0 0 1
0 0 0
0 0 0
0 0 0
0 0 0
0 0 0
0 0 0
200 0.1 0
1 0 0
0 1 0
0 0 1
-1 0 0
1 2 -10
255 0 0
2 0 0 10 20 2 5 -20 40
"""


def test_bundler_hand_written(tmp_path):
    write(tmp_path, {"bundle.out": BUNDLE, "list.txt": "a.jpg\nb.jpg 0 1000\nc.jpg\n"})
    network = read_bundler(tmp_path, sizes=(200, 100))
    assert sorted(network.shots) == [1, 3]                          # camera 2 (all zeros) was not registered
    first = network.shots[1]
    assert first.camera.model == "RADIAL" and first.camera.params == (100.0, 100.0, 50.0, 0.0, 0.0)
    assert np.allclose(first.R, np.diag([1, -1, -1])) and first.direction @ [0, 0, -1] == pytest.approx(1)
    # Bundler pixel (10, 20) from the centre, y up -> COLMAP (cx + 10, cy - 20)
    assert network.observations[0][0] == (1, 110.0, 30.0)
    _, depth = first.project(network.points)
    assert depth[0] == pytest.approx(10)
    # camera 3: p = -(0, 2) / -10 = (0, 0.2), r^2 = 0.04, radial 1.004: (0, 40.16) -> (100, 9.84) vs (80, 10)
    errors = network.reprojection_errors()
    assert errors[0] == pytest.approx(0, abs=1e-12) and errors[1] == pytest.approx(np.hypot(20, 0.16))


def test_bundler_round_trip(tmp_path):
    network = synthetic_network(Camera(1, "RADIAL", 640, 480, (500.0, 320.0, 240.0, -0.05, 0.01)))
    bundle = write_bundler(network, tmp_path / "b")
    again = read_bundler(bundle, sizes=(640, 480))
    assert_same_network(network, again, pixel_tolerance=1e-9)
    report = network_report(again)
    assert report["reprojection_px"]["mean"] < 0.5 and report["conventions"]["in_front"] == 1.0
    assert not report["warnings"]
    with pytest.raises(SnapwrightError, match="principal point at the image centre"):
        write_bundler(synthetic_network(Camera(1, "PINHOLE", 640, 480, (500.0, 500.0, 300.0, 240.0))), tmp_path / "c")


def test_bundler_sizes_from_image_headers(tmp_path):
    import cv2

    write(tmp_path, {"bundle.out": BUNDLE, "list.txt": "a.png\nb.png\nc.png\n"})
    for name in ("a.png", "c.png"):
        cv2.imwrite(str(tmp_path / name), np.zeros((100, 200), np.uint8))
    network = read_bundler(tmp_path / "bundle.out")
    assert network.shots[1].camera.width == 200 and network.shots[1].image == tmp_path / "a.png"


# -- Metashape --------------------------------------------------------------------------------------
METASHAPE = """<?xml version="1.0" encoding="UTF-8"?>
<document version="1.5.0">
  <chunk label="Chunk 1" enabled="true">
    <sensors next_id="1">
      <sensor id="0" label="unknown" type="frame">
        <resolution width="200" height="100"/>
        <calibration type="frame" class="adjusted">
          <resolution width="200" height="100"/>
          <f>100</f><cx>2.5</cx><cy>-1.5</cy><k1>-0.1</k1><k2>0.01</k2><p1>0.001</p1><p2>0.002</p2>
        </calibration>
      </sensor>
    </sensors>
    <cameras next_id="2" next_group_id="0">
      <camera id="0" sensor_id="0" label="IMG_0">
        <transform>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</transform>
      </camera>
      <camera id="1" sensor_id="0" label="IMG_1"/>
    </cameras>
    <transform>
      <rotation locked="false">0 -1 0 1 0 0 0 0 1</rotation>
      <translation locked="false">10 20 30</translation>
      <scale locked="false">2</scale>
    </transform>
  </chunk>
</document>
"""


def test_metashape_hand_written(tmp_path):
    from snapwright.io import PointCloud, write_cloud

    write(tmp_path, {"cameras.xml": METASHAPE})
    write_cloud(PointCloud(np.array([[10.0, 20.0, 40.0], [11.0, 20.0, 40.0]])), tmp_path / "cameras.ply")
    (tmp_path / "IMG_0.JPG").write_bytes(b"")
    network = read_network(tmp_path)
    assert list(network.shots) == [0]                                 # IMG_1 has no transform: not aligned
    shot = network.shots[0]
    # OpenCV order: p1 = Metashape P2, p2 = Metashape P1; centre offsets from the image centre
    assert shot.camera.model == "OPENCV"
    assert shot.camera.params == (100.0, 100.0, 102.5, 48.5, -0.1, 0.01, 0.002, 0.001)
    assert np.allclose(shot.center, [10, 20, 30])                     # chunk: 2 R (0, 0, 0) + T
    assert np.allclose(shot.R, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])    # (R_chunk I)^T
    assert shot.image == tmp_path / "IMG_0.JPG" and len(network.points) == 2
    _, depth = shot.project(network.points)
    assert np.allclose(depth, 10)
    # the Metashape distortion formula itself: x' = x(1 + k1 r^2 + k2 r^4) + P1 (r^2 + 2x^2) + 2 P2 x y
    x, y = 0.1, 0.2
    r2 = x * x + y * y
    radial = 1 - 0.1 * r2 + 0.01 * r2 * r2
    expected = (x * radial + 0.001 * (r2 + 2 * x * x) + 2 * 0.002 * x * y,
                y * radial + 0.002 * (r2 + 2 * y * y) + 2 * 0.001 * x * y)
    assert np.allclose(shot.camera.distort(np.array([[x, y]])), [expected])
    assert "no observations" in network_report(network)["warnings"][0]


def test_metashape_round_trip(tmp_path):
    camera = Camera(1, "OPENCV", 640, 480, (505.0, 500.0, 321.0, 239.0, -0.05, 0.01, 0.001, -0.002))
    network = synthetic_network(camera)
    R = look_at(np.zeros(3), np.array([1.0, 2.0, 0.5]))
    xml = write_metashape(network, tmp_path / "m" / "cameras.xml", chunk=(R, np.array([5.0, -3.0, 2.0]), 0.5))
    again = read_metashape(xml)
    assert np.allclose(again.points, network.points, atol=1e-5)      # the PLY beside it (float32 or not)
    by_name = {shot.name: shot.id for shot in again.shots.values()}
    mapped = {network.shots[k].id: by_name[Path(network.shots[k].name).stem] for k in network.shots}
    # Metashape's XML has no observations: the synthetic ones are checked against the cameras read back
    checked = Network(again.shots, network.points, network.colors,
                      [[(mapped[s], x, y) for s, x, y in seen] for seen in network.observations])
    assert network_report(checked)["reprojection_px"]["max"] < 1e-6
    assert again.shots[mapped[1]].camera.params == pytest.approx(camera.params)


# -- Strecha ground truth ---------------------------------------------------------------------------
STRECHA = """2759.48 0 1520.69
0 2764.16 1006.81
0 0 1
0 0 0
0.14139 0.153155 0.978035
0.989608 -0.0479961 -0.135547
0.0261821 0.987036 -0.15835
-17.6081 -3.12802 0.014307
3072 2048
"""


def test_strecha_camera_hand_written(tmp_path):
    write(tmp_path, {"0000.jpg.camera": STRECHA})
    shot = read_strecha_camera(tmp_path / "0000.jpg.camera", downscale=2)
    assert shot.name == "0000.jpg" and shot.camera.width == 1536
    assert shot.camera.params == pytest.approx((1379.74, 1382.08, 760.595, 503.655))
    assert np.allclose(shot.center, [-17.6081, -3.12802, 0.014307])
    assert np.allclose(shot.R[2], [0.978035, -0.135547, -0.15835], atol=1e-5)  # the third column of R
    write(tmp_path, {"0001.jpg.camera": STRECHA.replace("3072 2048", "3072")})
    with pytest.raises(SnapwrightError, match="0001.jpg.camera: a Strecha camera file holds 26 numbers"):
        read_strecha_cameras(tmp_path)


@pytest.mark.parametrize("name", ["strecha_castle_p19", "strecha_herzjesu_p25"])
def test_strecha_ground_truth_matches_sparse_model(name):
    truth = read_strecha_cameras(DATA / name / "gt_cameras_fullres", downscale=2, images=DATA / name / "images")
    model = read_colmap(DATA / name)
    by_name = {shot.name: shot for shot in truth.shots.values()}
    for shot in model.shots.values():
        true = by_name[shot.name]
        assert np.linalg.norm(true.center - shot.center) < 1e-4
        assert np.abs(true.R - shot.R).max() < 1e-5
        assert true.camera.params == pytest.approx(shot.camera.params, abs=1e-3)
        assert true.image is not None


# -- real networks ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", REAL)
def test_real_networks_match_source(name, capsys):
    folder = DATA / name
    source = (folder / "SOURCE.md").read_text()
    expected = float(re.search(r"Mean reprojection error: \*\*([\d.]+) px\*\*", source).group(1))
    points = int(re.search(r"3D points: \*\*([\d ]+)\*\*", source).group(1).replace(" ", ""))
    assert main(["network", "info", str(folder), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert abs(report["reprojection_px"]["mean"] - expected) < 0.05
    assert report["points"] == points and report["reprojection_px"]["max"] < 4.0 + 1e-9
    assert report["conventions"]["in_front"] == 1.0 and not report["warnings"]
    assert report["images_found"] == report["shots"]


def test_real_network_read_as_binary(tmp_path):
    text = read_colmap(DATA / "opensfm_lund")
    write_colmap_binary(text, tmp_path / "sparse" / "0")
    binary = read_network(tmp_path, images=DATA / "opensfm_lund" / "images")
    assert_same_network(text, binary)
    assert network_report(binary)["reprojection_px"]["mean"] == pytest.approx(0.665, abs=0.001)


# -- malformed input: one line naming the file and the reason ---------------------------------------
@pytest.mark.parametrize("files, message", [
    (colmap_files(**{"cameras.txt": "1 SIMPLE_PINHOLE 100\n"}), r"cameras.txt:1: a camera line .*truncated"),
    (colmap_files(**{"cameras.txt": "1 FISHEYE 100 80 50 50 40\n"}), r"cameras.txt:1: camera 1: camera model 'FISHEYE'"),
    (colmap_files(**{"cameras.txt": "1 SIMPLE_PINHOLE 100 80 50 5O 40\n"}), r"cameras.txt:1: .*'5O' is not a number"),
    (colmap_files(**{"cameras.txt": "1 PINHOLE 100 80 50 50 40\n"}), r"cameras.txt:1: PINHOLE takes 4 parameters"),
    (colmap_files(**{"images.txt": "1 1 0 0 0 0 0 0 7 a.jpg\n\n"}), r"images.txt:1: image 1 uses camera 7"),
    (colmap_files(**{"images.txt": "1 1 0 0 0 0 0\n"}), r"images.txt:1: an image line .*truncated"),
    (colmap_files(**{"images.txt": COLMAP_IMAGES.replace("60 40 1 10 10 -1", "60 40 1 10 10")}),
     r"images.txt:3: image 1: keypoints come in triples"),
    (colmap_files(**{"points3D.txt": "1 1 0 5 255 10 0 0.0 1 0 9 0\n"}), r"points3D.txt:1: point 1 is seen by image 9"),
    (colmap_files(**{"points3D.txt": "1 1 0 5 255 10 0 0.0 1 5\n"}), r"points3D.txt:1: point 1: image 1 has 2 keypoints"),
    (colmap_files(**{"points3D.txt": "1 1 0 5 255 10 0 0.0 1 0 2\n"}), r"points3D.txt:1: point 1: the track .* pairs"),
    (colmap_files(**{"points3D.txt": "1 1 0 nan 255 10 0 0.0\n"}), r"points3D.txt:1: .*'nan' is not a finite"),
    (colmap_files(**{"points3D.txt": "2 1 0 5 255 10 0 0.0 1 0\n"}), r"keypoint 0 of image 1 belongs to point 1"),
])
def test_colmap_malformed(tmp_path, files, message, capsys):
    folder = write(tmp_path / "model", files)
    with pytest.raises(SnapwrightError, match=message):
        read_colmap(folder)
    assert main(["network", "info", str(folder)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("snapwright: ") and str(folder) in error and "Traceback" not in error


def test_colmap_missing_and_truncated_binary(tmp_path):
    write(tmp_path / "part", {"cameras.txt": COLMAP_CAMERAS, "images.txt": COLMAP_IMAGES})
    with pytest.raises(SnapwrightError, match="incomplete COLMAP model: points3D.txt missing"):
        read_colmap(tmp_path / "part")
    write_colmap_binary(synthetic_network(), tmp_path / "bin")
    data = (tmp_path / "bin" / "points3D.bin").read_bytes()
    (tmp_path / "bin" / "points3D.bin").write_bytes(data[:-5])
    with pytest.raises(SnapwrightError, match=r"points3D.bin.*truncated"):
        read_colmap(tmp_path / "bin")
    camera = bytearray((tmp_path / "bin" / "cameras.bin").read_bytes())
    camera[12:16] = (7).to_bytes(4, "little")                       # model id 7: FOV
    (tmp_path / "bin" / "cameras.bin").write_bytes(bytes(camera))
    with pytest.raises(SnapwrightError, match="camera model 'FOV' is not supported"):
        read_colmap(tmp_path / "bin")
    with pytest.raises(SnapwrightError, match="no such file or folder"):
        read_network(tmp_path / "nothing")


@pytest.mark.parametrize("bundle, listing, message", [
    (BUNDLE, "a.jpg\nb.jpg\n", r"bundle.out:2: bundle.out has 3 cameras but .*list.txt names 2 images"),
    (BUNDLE.rsplit("\n", 2)[0] + "\n2 0 0 10 20 2 5\n", "a\nb\nc\n", r"bundle.out:.*ends inside point 0 view list"),
    (BUNDLE.replace("200 0.1 0", "200 0.1 x"), "a\nb\nc\n", r"bundle.out:13: camera 2 .*'x' is not a number"),
    (BUNDLE.replace("2 0 0 10 20 2 5 -20 40", "1 1 0 10 20"), "a\nb\nc\n", r"seen by camera 1, which is not registered"),
    (BUNDLE.replace("0 0 1\n0 0 0\n0 0 0", "0 0 2\n0 0 0\n0 0 0", 1), "a\nb\nc\n", "not a rotation matrix"),
    (BUNDLE.replace("v0.3", "v0.1"), "a\nb\nc\n", "only Bundler v0.3"),
])
def test_bundler_malformed(tmp_path, bundle, listing, message):
    write(tmp_path, {"bundle.out": bundle, "list.txt": listing})
    with pytest.raises(SnapwrightError, match=message):
        read_bundler(tmp_path / "bundle.out", sizes=(200, 100))


def test_bundler_missing_list_and_sizes(tmp_path):
    write(tmp_path / "a", {"bundle.out": BUNDLE})
    with pytest.raises(SnapwrightError, match="no list.txt"):
        read_network(tmp_path / "a")
    write(tmp_path / "b", {"bundle.out": BUNDLE, "list.txt": "a.jpg\nb.jpg\nc.jpg\n"})
    with pytest.raises(SnapwrightError, match="holds no image sizes"):
        read_network(tmp_path / "b")


@pytest.mark.parametrize("change, message", [
    (("<f>100</f>", "<f>abc</f>"), "calibration f: 'abc' is not a number"),
    (("<f>100</f>", ""), "the calibration has no focal length"),
    (('sensor_id="0" label="IMG_0"', 'sensor_id="5" label="IMG_0"'), "uses sensor '5'"),
    (("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "1 0 0 0 0 1 0 0"), "the camera transform needs 16 numbers"),
    (("<k2>0.01</k2>", "<k2>0.01</k2><b2>0.3</b2>"), r"b2 \(skew\) = 0.3 has no equivalent"),
    (('type="frame">', 'type="spherical">'), "sensor type 'spherical' is not supported"),
    (("</document>", ""), "is not well-formed XML"),
])
def test_metashape_malformed(tmp_path, change, message):
    write(tmp_path, {"cameras.xml": METASHAPE.replace(*change)})
    with pytest.raises(SnapwrightError, match=message):
        read_metashape(tmp_path / "cameras.xml")


# -- network info: synthetic through every importer, convention warnings ----------------------------
def test_network_info_synthetic_every_importer(tmp_path, capsys):
    network = synthetic_network(Camera(1, "RADIAL", 640, 480, (500.0, 320.0, 240.0, -0.05, 0.01)), seed=5)
    rng = np.random.default_rng(0)
    network.observations = [[(s, x + rng.normal(0, 0.2), y + rng.normal(0, 0.2)) for s, x, y in seen]
                            for seen in network.observations]
    write_colmap_text(network, tmp_path / "text")
    write_colmap_binary(network, tmp_path / "binary")
    write_bundler(network, tmp_path / "bundler")
    for name in network.shots.values():                              # Bundler takes the sizes from the images
        import cv2
        cv2.imwrite(str(tmp_path / "bundler" / name.name), np.zeros((480, 640), np.uint8))
    for folder in ("text", "binary", "bundler"):
        assert main(["network", "info", str(tmp_path / folder), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["shots"] == 6 and report["points"] == len(network.points)
        assert report["reprojection_px"]["mean"] < 0.5 and not report["warnings"], folder
    # Metashape holds no observations: its cameras reproject the synthetic observations instead
    xml = write_metashape(network, tmp_path / "metashape" / "cameras.xml")
    again = read_network(xml)
    mapped = {shot.id: next(s.id for s in again.shots.values() if s.name == Path(shot.name).stem)
              for shot in network.shots.values()}
    checked = Network(again.shots, network.points, None, [[(mapped[s], x, y) for s, x, y in seen]
                                                          for seen in network.observations])
    assert network_report(checked)["reprojection_px"]["mean"] < 0.5
    assert main(["network", "info", str(xml)]) == 0
    assert "no observations" in capsys.readouterr().err


def test_network_info_warns_about_conventions(tmp_path, capsys):
    network = synthetic_network(seed=2)
    shifted = Network(network.shots, network.points, network.colors,
                      [[(s, x - 0.5, y - 0.5) for s, x, y in seen] for seen in network.observations])
    report = network_report(shifted)
    assert report["reprojection_px"]["mean"] == pytest.approx(np.sqrt(0.5), abs=1e-6)
    assert any("pixel origin moved by +0.5" in w for w in report["warnings"])
    # a camera convention mix-up (Bundler's -z camera taken as COLMAP's): points behind the cameras
    flipped = {k: Shot(k, s.name, s.camera, np.diag([1, -1, -1]) @ s.R, np.diag([1, -1, -1]) @ s.t)
               for k, s in network.shots.items()}
    write_colmap_text(Network(flipped, network.points, network.colors, network.observations), tmp_path / "f")
    assert main(["network", "info", str(tmp_path / "f")]) == 0
    captured = capsys.readouterr()
    assert "0.0% of the observed points lie in front" in captured.err and "warning" in captured.out


# -- undistortion -----------------------------------------------------------------------------------
def test_undistort_points_and_image(tmp_path):
    import cv2
    from snapwright.photo.undistort import distort_pixels, undistort_image, undistort_network, undistort_pixels

    camera = Camera(1, "OPENCV", 320, 240, (250.0, 252.0, 161.0, 119.0, -0.2, 0.05, 0.002, -0.001))
    pixels = np.array([[10.0, 10.0], [300.0, 200.0], [160.0, 120.0], [40.0, 220.0]])
    assert np.allclose(distort_pixels(camera, undistort_pixels(camera, pixels)), pixels, atol=1e-6)
    # a bright dot at distorted pixels p lands at undistort_pixels(p) in the undistorted image
    image = np.zeros((240, 320), np.float32)
    for x, y in pixels[[0, 1, 3]] + [[20, 15], [-30, -25], [20, -25]]:
        image[int(y) - 2:int(y) + 3, int(x) - 2:int(x) + 3] = 1.0     # 5 x 5 block centred on (int x + 0.5, ...)
    spots = np.floor(pixels[[0, 1, 3]] + [[20, 15], [-30, -25], [20, -25]]) + 0.5
    shot = Shot(1, "a.png", camera, np.eye(3), np.zeros(3))
    undistorted, pinhole = undistort_image(shot, image)
    assert pinhole.model == "PINHOLE" and np.allclose(pinhole.K, camera.K)
    expected = undistort_pixels(camera, spots)
    count, labels = cv2.connectedComponents((undistorted > 0.5).astype(np.uint8))
    assert count == 4
    for target in expected:
        label = labels[int(target[1]), int(target[0])]
        ys, xs = np.nonzero(labels == label)
        weights = undistorted[ys, xs]
        centroid = np.array([np.average(xs, weights=weights), np.average(ys, weights=weights)]) + 0.5
        assert np.linalg.norm(centroid - target) < 0.3
    # observations undistorted with the network: a pinhole network with the same rays, exact again
    network = synthetic_network(camera)
    assert network_report(undistort_network(network))["reprojection_px"]["max"] < 1e-6


# -- LSD segments and neighbourhoods ----------------------------------------------------------------
def test_lsd_segments_of_a_drawn_rectangle(tmp_path):
    import cv2
    from snapwright.photo.lines import shot_segments

    image = np.full((240, 320, 3), 40, np.uint8)
    cv2.rectangle(image, (80, 60), (239, 179), (220, 220, 220), thickness=-1)   # pixels 80..239 x 60..179
    cv2.imwrite(str(tmp_path / "r.png"), image)
    shot = Shot(1, "r.png", Camera(1, "PINHOLE", 320, 240, (300.0, 300.0, 160.0, 120.0)), np.eye(3), np.zeros(3),
                tmp_path / "r.png")
    segments = shot_segments(shot)
    edges = {"left": (0, 80.0), "right": (0, 240.0), "top": (1, 60.0), "bottom": (1, 180.0)}
    for name, (axis, position) in edges.items():
        along = segments[np.abs(segments[:, axis] - position) < 1.0]
        along = along[np.abs(along[:, axis + 2] - position) < 1.0]
        assert len(along) >= 1, name
        assert np.abs(along[:, 2 + (1 - axis)] - along[:, 1 - axis]).max() > 100, name
    half = shot_segments(shot, max_side=160)          # half resolution, full-size coordinates
    assert np.min(np.abs(half[:, 0] - 80.0)) < 1.5


def test_lsd_on_a_real_photo_crop():
    from snapwright.photo.lines import shot_segments

    shot = read_colmap(DATA / "sceaux_castle").shots[1]
    segments = shot_segments(shot, crop=(1100, 700, 1612, 1212))
    assert len(segments) > 100
    assert segments[:, [0, 2]].min() >= 1100 and segments[:, [0, 2]].max() <= 1612
    lengths = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1])
    assert lengths.min() >= 0.005 * np.hypot(512, 512) and lengths.max() > 50


def test_shot_neighbours():
    from snapwright.photo.neighbours import shot_neighbours

    camera = Camera(1, "SIMPLE_PINHOLE", 100, 100, (100.0, 50.0, 50.0))
    shots = {}
    for k in range(6):                                  # a row of cameras looking along +y
        position = np.array([float(k), 0.0, 0.0])
        R = look_at(position, position + [0.0, 10.0, 0.0])
        shots[k + 1] = Shot(k + 1, str(k), camera, R, -R @ position)
    R = look_at(np.array([2.5, 0.1, 0.0]), np.array([2.5, -10.0, 0.0]))   # beside them, looking back
    shots[7] = Shot(7, "back", camera, R, -R @ [2.5, 0.1, 0.0])
    ids, neighbours, distances = shot_neighbours(Network(shots, np.zeros((0, 3))), k=3)
    assert ids.tolist() == list(range(1, 8))
    assert set(neighbours[2, :2]) == {2, 4} and 7 not in neighbours[2]
    assert neighbours[6].tolist() == [-1, -1, -1] and np.isinf(distances[6]).all()


# -- a network into a project -----------------------------------------------------------------------
def test_project_create_from_network(tmp_path, capsys):
    import cv2
    from snapwright.model.store import Store
    from snapwright.photo.cache import load_network
    from snapwright.synth import ScanSettings, make_building, simulate_scan

    truth = make_building("gable", 0, details=False)
    scan = simulate_scan(truth, ScanSettings(density=40, scanners="all", seed=0))
    network = synthetic_network(Camera(1, "SIMPLE_RADIAL", 320, 240, (250.0, 160.0, 120.0, -0.03)), shots=5,
                                cloud=scan.points)
    write_colmap_text(network, tmp_path / "net" / "sparse")
    (tmp_path / "net" / "images").mkdir()
    for k, shot in enumerate(network.shots.values()):
        photo = np.full((240, 320, 3), 30, np.uint8)
        cv2.rectangle(photo, (40 + 10 * k, 50), (200, 170), (200, 190, 180), thickness=-1)
        cv2.imwrite(str(tmp_path / "net" / "images" / shot.name), photo)
    project = tmp_path / "photo.snapwright"
    assert main(["project", "create", str(tmp_path / "net"), "-o", str(project)]) == 0
    assert "polygons" in capsys.readouterr().out
    store = Store(project)
    cache = load_network(store)
    assert store.array("points").shape == network.points.shape and len(cache.network.shots) == 5
    assert_same_network(network, cache.network)
    assert all(shot.image is not None for shot in cache.network.shots.values())
    assert sorted(cache.segments) == [1, 2, 3, 4, 5] and all(len(s) >= 4 for s in cache.segments.values())
    assert cache.neighbours.shape == (5, 4) and set(cache.neighbours_of(1)) == {2, 5}   # the others look more than 90° away
    assert store.meta("network")["observations"]["reprojection_px"]["mean"] < 1e-6
    store.close()
    assert main(["project", "create", str(tmp_path), "-o", str(tmp_path / "x.snapwright")]) == 2
    assert "holds no photogrammetric network" in capsys.readouterr().err

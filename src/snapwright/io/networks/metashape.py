"""Agisoft Metashape (and PhotoScan) camera XML, with the point cloud exported next to it.

What is read (``File > Export > Cameras``, Agisoft XML):

- ``chunk/sensors/sensor``: ``resolution`` and ``calibration`` (the adjusted one when a sensor has
  several) with ``f``, ``cx``, ``cy`` (offsets of the principal point from the image centre;
  documents older than version 1.4, from PhotoScan, are taken to hold absolute pixels), ``b1``
  (affinity), ``k1``..``k3``, ``p1``, ``p2``. Metashape's frame camera looks along +z with y down
  and puts the centre of the top-left pixel at (0.5, 0.5), as COLMAP does, so the camera becomes
  fx = f + b1, fy = f, cx = width / 2 + cx, cy = height / 2 + cy. Metashape names its tangential
  terms the other way round from OpenCV (its P1 multiplies r^2 + 2x^2): OpenCV p1 = P2, p2 = P1.
  The model is the simplest that holds the terms: SIMPLE_PINHOLE, RADIAL (k1, k2), OPENCV, or
  FULL_OPENCV when k3 is set. Skew (b2), k4 and p3, p4 have no COLMAP model and
  are refused when non-zero; sensor types other than ``frame`` are refused.
- ``chunk/cameras//camera`` (also inside ``group``): ``transform``, 16 numbers row by row, the
  camera-to-chunk matrix; cameras without one were not aligned and are left out.
- ``chunk/transform``: ``rotation`` (9), ``translation`` (3), ``scale`` (1), or a ``matrix``
  (16): chunk to world, X_world = s R X_chunk + T. Without one the chunk frame is the world.

Assumptions (Metashape's camera XML holds neither points nor tie-point observations):

- the point cloud is a cloud file (PLY, LAS, XYZ ...) given by ``points=`` or found beside the
  XML: the one with the XML's stem, else the only cloud file there; it is taken to be in the world
  frame (the chunk transform applied, which is how Metashape exports it in the chunk's system);
- there are no observations, so no reprojection error can be computed for a Metashape network;
- a camera's image is the file beside the XML (or in ``images/``) named by its label, with or
  without an image extension; nothing is read from it.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.networks._common import IMAGE_EXTENSIONS, checked_rotation, floats
from snapwright.photo.network import Camera, Network, Shot

CLOUD_SUFFIXES = (".ply", ".las", ".laz", ".xyz", ".pts", ".txt", ".e57")


def is_metashape_xml(path: Path) -> bool:
    """Whether ``path`` looks like an Agisoft camera XML (a ``document`` with a ``chunk``)."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(4096).decode("utf-8", errors="replace")
    except OSError:
        return False
    return "<document" in head and ("<chunk" in head or "<sensors" in head)


def _numbers(element, count: int, source: str, what: str) -> np.ndarray:
    text = (element.text or "").split()
    if len(text) != count:
        raise SnapwrightError(f"{what} needs {count} numbers, found {len(text)}", source)
    return np.array(floats(text, source, None, what))


def _value(calibration, name: str, source: str, default: float = 0.0) -> float:
    element = calibration.find(name)
    if element is None or not (element.text or "").strip():
        return default
    return floats([element.text.strip()], source, None, f"calibration {name}")[0]


def _sensor_camera(sensor, source: str, absolute_centre: bool = False) -> Camera:
    sensor_id = sensor.get("id", "?")
    where = f"{source} (sensor {sensor_id})"
    kind = sensor.get("type", "frame")
    if kind != "frame":
        raise SnapwrightError(f"sensor type {kind!r} is not supported (only frame cameras)", where)
    calibrations = sensor.findall("calibration")
    if not calibrations:
        raise SnapwrightError("has no calibration", where)
    calibration = next((c for c in calibrations if c.get("class") == "adjusted"), calibrations[-1])
    resolution = calibration.find("resolution")
    if resolution is None:
        resolution = sensor.find("resolution")
    if resolution is None:
        raise SnapwrightError("has no resolution (image width and height)", where)
    try:
        width, height = int(resolution.get("width")), int(resolution.get("height"))
    except (TypeError, ValueError):
        raise SnapwrightError(f"resolution {resolution.attrib} is not two integers", where) from None
    if calibration.find("f") is None and calibration.find("fx") is None:
        raise SnapwrightError("the calibration has no focal length f", where)
    f = _value(calibration, "f", where) if calibration.find("f") is not None else _value(calibration, "fx", where)
    if f <= 0:
        raise SnapwrightError(f"focal length {f} is not positive", where)
    fy = _value(calibration, "fy", where, f) if calibration.find("f") is None else f
    b1, b2 = _value(calibration, "b1", where), _value(calibration, "b2", where)
    cx, cy = _value(calibration, "cx", where), _value(calibration, "cy", where)
    if not absolute_centre:
        cx, cy = width / 2 + cx, height / 2 + cy
    k1, k2, k3, k4 = (_value(calibration, name, where) for name in ("k1", "k2", "k3", "k4"))
    P1, P2, P3, P4 = (_value(calibration, name, where) for name in ("p1", "p2", "p3", "p4"))
    for name, value in (("b2 (skew)", b2), ("k4", k4), ("p3", P3), ("p4", P4)):
        if value != 0:
            raise SnapwrightError(f"calibration term {name} = {value} has no equivalent camera model here", where)
    fx = fy + b1 if calibration.find("f") is not None else f
    camera_id = int(sensor_id) if str(sensor_id).lstrip("-").isdigit() else 0
    if k3:
        return Camera(camera_id, "FULL_OPENCV", width, height, (fx, fy, cx, cy, k1, k2, P2, P1, k3, 0.0, 0.0, 0.0))
    if P1 or P2 or fx != fy:
        return Camera(camera_id, "OPENCV", width, height, (fx, fy, cx, cy, k1, k2, P2, P1))
    if k1 or k2:
        return Camera(camera_id, "RADIAL", width, height, (f, cx, cy, k1, k2))
    return Camera(camera_id, "SIMPLE_PINHOLE", width, height, (f, cx, cy))


def _chunk_transform(chunk, source: str) -> tuple[np.ndarray, np.ndarray, float]:
    transform = chunk.find("transform")
    if transform is None:
        return np.eye(3), np.zeros(3), 1.0
    matrix = transform.find("matrix")
    if matrix is not None:
        M = _numbers(matrix, 16, source, "the chunk transform matrix").reshape(4, 4)
        scale = float(np.cbrt(np.linalg.det(M[:3, :3])))
        if not scale > 0:
            raise SnapwrightError("the chunk transform matrix is singular or mirrored", source)
        return checked_rotation(M[:3, :3] / scale, f"{source} (chunk transform)"), M[:3, 3], scale
    rotation, translation, scale = (transform.find(name) for name in ("rotation", "translation", "scale"))
    R = np.eye(3) if rotation is None else checked_rotation(
        _numbers(rotation, 9, source, "the chunk rotation").reshape(3, 3), f"{source} (chunk rotation)")
    T = np.zeros(3) if translation is None else _numbers(translation, 3, source, "the chunk translation")
    s = 1.0 if scale is None else float(_numbers(scale, 1, source, "the chunk scale")[0])
    if not s > 0:
        raise SnapwrightError(f"the chunk scale {s} is not positive", source)
    return R, T, s


def _find_image(folder: Path, label: str) -> Path | None:
    for base in (folder, folder / "images"):
        candidate = base / label
        if candidate.suffix.lower() in IMAGE_EXTENSIONS and candidate.is_file():
            return candidate
        for ext in IMAGE_EXTENSIONS:
            for name in (label + ext, label + ext.upper()):
                if (base / name).is_file():
                    return base / name
    return None


def _version(text: str) -> tuple[int, ...]:
    """The document version as numbers; a missing or odd one counts as new (offsets)."""
    try:
        return tuple(int(part) for part in text.split(".")[:2]) or (99,)
    except ValueError:
        return (99,)


def find_cloud(xml: Path) -> Path | None:
    """The cloud beside ``xml``: same stem first, else the only cloud file in its folder."""
    for suffix in CLOUD_SUFFIXES:
        if xml.with_suffix(suffix).is_file():
            return xml.with_suffix(suffix)
    clouds = [p for p in sorted(xml.parent.iterdir()) if p.suffix.lower() in CLOUD_SUFFIXES and p.is_file()
              and p.name not in ("list.txt",)]
    return clouds[0] if len(clouds) == 1 else None


def read_metashape(path: str | os.PathLike, points: str | os.PathLike | None = None, *,
                   images: str | os.PathLike | None = None) -> Network:
    """A Metashape camera XML and its point cloud (see the module notes for what is assumed)."""
    path = Path(path)
    if not path.is_file():
        raise SnapwrightError("no such file", path)
    source = os.fspath(path)
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise SnapwrightError(f"is not well-formed XML ({exc})", path) from None
    except OSError as exc:
        raise SnapwrightError(f"cannot read ({exc.strerror or exc})", path) from None
    chunk = root if root.tag == "chunk" else root.find("chunk")
    if root.tag != "document" and root.tag != "chunk" or chunk is None:
        raise SnapwrightError("is not an Agisoft camera XML (no document/chunk)", path)
    absolute = _version(root.get("version", "")) < (1, 4)
    sensors = {}
    for sensor in chunk.iterfind("sensors/sensor"):
        sensors[sensor.get("id")] = _sensor_camera(sensor, source, absolute)
    if not sensors:
        raise SnapwrightError("has no sensors (camera calibrations)", path)
    R_chunk, T_chunk, scale = _chunk_transform(chunk, source)
    folder = Path(images) if images is not None else path.parent
    shots: dict[int, Shot] = {}
    for element in chunk.iter("camera"):
        transform = element.find("transform")
        if transform is None:
            continue                                               # not aligned
        label = element.get("label", element.get("id", "?"))
        where = f"{source} (camera {label})"
        try:
            camera_id = int(element.get("id"))
        except (TypeError, ValueError):
            raise SnapwrightError(f"camera id {element.get('id')!r} is not an integer", where) from None
        sensor = sensors.get(element.get("sensor_id"))
        if sensor is None:
            raise SnapwrightError(f"uses sensor {element.get('sensor_id')!r}, which the file does not have", where)
        if camera_id in shots:
            raise SnapwrightError(f"camera id {camera_id} appears twice", where)
        M = _numbers(transform, 16, where, "the camera transform").reshape(4, 4)
        R_local = checked_rotation(M[:3, :3], where)
        centre = scale * R_chunk @ M[:3, 3] + T_chunk
        R = (R_chunk @ R_local).T                                  # world to camera
        shots[camera_id] = Shot(camera_id, label, sensor, R, -R @ centre, _find_image(folder, label))
    if not shots:
        raise SnapwrightError("has no aligned camera (no camera with a transform)", path)

    cloud_path = Path(points) if points is not None else find_cloud(path)
    xyz, colors = np.zeros((0, 3)), None
    if cloud_path is not None:
        from snapwright.io import read_cloud

        cloud = read_cloud(cloud_path)
        xyz, colors = cloud.points, cloud.colors
    return Network(shots, xyz, colors, [], source=source)


def write_metashape(network: Network, path: str | os.PathLike, *, chunk: tuple | None = None) -> Path:
    """``network``'s cameras as an Agisoft camera XML at ``path`` and its points as a PLY with the
    same stem. ``chunk`` = (R, T, s) writes a chunk transform (camera transforms are then made
    relative to it). Returns the XML's path."""
    path = Path(path)
    R_chunk, T_chunk, scale = (np.eye(3), np.zeros(3), 1.0) if chunk is None else chunk
    R_chunk, T_chunk = np.asarray(R_chunk, dtype=np.float64), np.asarray(T_chunk, dtype=np.float64)
    numbers = lambda values: " ".join(repr(float(v)) for v in np.ravel(values))  # noqa: E731
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<document version="1.5.0">', '  <chunk label="Chunk 1">',
             '    <sensors>']
    for camera in sorted(network.cameras.values(), key=lambda c: c.id):
        p = camera.named
        if camera.model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
            fx = fy = p["f"]
        else:
            fx, fy = p["fx"], p["fy"]
        terms = {"k1": p.get("k1", p.get("k", 0.0)), "k2": p.get("k2", 0.0), "k3": p.get("k3", 0.0),
                 "p1": p.get("p2", 0.0), "p2": p.get("p1", 0.0)}
        if camera.model == "FULL_OPENCV" and (p["k4"] or p["k5"] or p["k6"]):
            raise SnapwrightError("Metashape has no rational distortion (k4..k6)", f"camera {camera.id}")
        lines += [f'      <sensor id="{camera.id}" label="camera {camera.id}" type="frame">',
                  f'        <resolution width="{camera.width}" height="{camera.height}"/>',
                  '        <calibration type="frame" class="adjusted">',
                  f'          <resolution width="{camera.width}" height="{camera.height}"/>',
                  f'          <f>{fy!r}</f>', f'          <cx>{p["cx"] - camera.width / 2!r}</cx>',
                  f'          <cy>{p["cy"] - camera.height / 2!r}</cy>']
        if fx != fy:
            lines.append(f'          <b1>{fx - fy!r}</b1>')
        lines += [f'          <{name}>{value!r}</{name}>' for name, value in terms.items() if value]
        lines += ['        </calibration>', '      </sensor>']
    lines += ['    </sensors>', '    <cameras>']
    for shot in sorted(network.shots.values(), key=lambda s: s.id):
        M = np.eye(4)
        M[:3, :3] = R_chunk.T @ shot.R.T                           # camera to chunk
        M[:3, 3] = R_chunk.T @ (shot.center - T_chunk) / scale
        label = Path(shot.name).stem
        lines += [f'      <camera id="{shot.id}" sensor_id="{shot.camera.id}" label="{label}">',
                  f'        <transform>{numbers(M)}</transform>', '      </camera>']
    lines.append('    </cameras>')
    if chunk is not None:
        lines += ['    <transform>', f'      <rotation>{numbers(R_chunk)}</rotation>',
                  f'      <translation>{numbers(T_chunk)}</translation>', f'      <scale>{float(scale)!r}</scale>',
                  '    </transform>']
    lines += ['  </chunk>', '</document>']
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    if len(network.points):
        from snapwright.io import PointCloud, write_cloud

        write_cloud(PointCloud(network.points, colors=network.colors), path.with_suffix(".ply"))
    return path

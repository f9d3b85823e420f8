"""Bundler: ``bundle.out`` (v0.3) with the ``list.txt`` that names its images.

Bundler's conventions and how they become COLMAP's (:mod:`snapwright.photo.network`):

- a camera is ``f k1 k2``, then R (3 rows) and t with x_b = R X + t; the camera looks down -z with
  y up, so the COLMAP pose is diag(1, -1, -1) applied to R and t;
- a projection is p = -x_b[:2] / x_b[2], distorted by 1 + k1 |p|^2 + k2 |p|^4 (on these
  focal-normalised coordinates), times f; the radial factor is the same for COLMAP's (x, -y), so a
  Bundler camera is COLMAP's RADIAL (f, cx, cy, k1, k2) with the principal point at the image centre;
- observation pixels have their origin at the image centre, x right and y up: u = cx + x,
  v = cy - y with (cx, cy) = (width / 2, height / 2) in COLMAP's pixel convention (as COLMAP's own
  Bundler export writes them);
- a camera of all zeros (f = 0) was not registered and is left out;
- bundle.out holds no image size: it comes from each image's header (read lazily by Pillow, no
  pixels decoded) or from the ``sizes`` argument.

``list.txt`` has one line per camera: the image path (relative to the list's folder), optionally
followed by ``0 focal`` (an EXIF focal prior, ignored). It is looked for next to bundle.out and in
the folder above (Bundler's own layout is ``bundle/bundle.out`` + ``list.txt``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.networks._common import checked_rotation, read_lines, where
from snapwright.photo.network import Camera, Network, Shot

FLIP = np.diag([1.0, -1.0, -1.0])


def find_list(bundle: Path) -> Path | None:
    """list.txt beside bundle.out or one folder up."""
    for candidate in (bundle.parent / "list.txt", bundle.parent.parent / "list.txt"):
        if candidate.is_file():
            return candidate
    return None


class _Tokens:
    """Whitespace-separated numbers of a file, each with its line, for exact messages."""

    def __init__(self, path: Path, lines: list[str], first: int) -> None:
        self.path = path
        self.items: list[tuple[str, int]] = [(token, number) for number, line in enumerate(lines[first:], first + 1)
                                             for token in line.split()]
        self.at = 0
        self.last_line = len(lines)

    def take(self, count: int, what: str) -> tuple[list[float], int]:
        if self.at + count > len(self.items):
            raise SnapwrightError(f"the file ends inside {what} (truncated?)", where(self.path, self.last_line))
        chunk = self.items[self.at:self.at + count]
        self.at += count
        values = []
        for token, number in chunk:
            try:
                value = float(token)
            except ValueError:
                raise SnapwrightError(f"{what}: {token!r} is not a number", where(self.path, number)) from None
            if not np.isfinite(value):
                raise SnapwrightError(f"{what}: {token!r} is not a finite number", where(self.path, number))
            values.append(value)
        return values, chunk[0][1] if chunk else self.last_line

    def integer(self, what: str) -> tuple[int, int]:
        (value,), number = self.take(1, what)
        if value != int(value) or value < 0:
            raise SnapwrightError(f"{what}: {value!r} is not a count or index", where(self.path, number))
        return int(value), number


def _image_size(path: Path, sizes, name: str, source: str) -> tuple[int, int]:
    if isinstance(sizes, dict) and name in sizes:
        return tuple(int(v) for v in sizes[name])
    if sizes is not None and not isinstance(sizes, dict):
        return int(sizes[0]), int(sizes[1])
    if path.is_file():
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as image:       # reads the header only
                return image.size
        except (OSError, UnidentifiedImageError) as exc:
            raise SnapwrightError(f"cannot read the image size ({exc})", path) from None
    raise SnapwrightError(f"bundle.out holds no image sizes and the image {name!r} is not at {path}; give the "
                          f"sizes (sizes=(width, height)) or put the images where list.txt says", source)


def read_bundler(path: str | os.PathLike, list_file: str | os.PathLike | None = None,
                 sizes: tuple[int, int] | dict[str, tuple[int, int]] | None = None) -> Network:
    """A Bundler reconstruction: ``path`` is bundle.out or a folder holding it (or ``bundle/``).
    ``sizes`` gives (width, height) for every image, or per image name, when images are absent."""
    path = Path(path)
    if path.is_dir():
        for candidate in (path / "bundle.out", path / "bundle" / "bundle.out"):
            if candidate.is_file():
                path = candidate
                break
        else:
            raise SnapwrightError("holds no bundle.out", path)
    lines = read_lines(path)
    listing = Path(list_file) if list_file is not None else find_list(path)
    if listing is None:
        raise SnapwrightError("no list.txt beside it or one folder up (it names the images of the cameras)", path)
    names: list[tuple[str, Path]] = []
    for number, line in enumerate(read_lines(listing), 1):
        fields = line.split()
        if fields:
            names.append((fields[0], listing.parent / fields[0]))

    first = 0
    if lines and lines[0].lstrip().startswith("#"):
        header = lines[0].strip()
        if "bundle file" in header.lower() and "v0.3" not in header:
            raise SnapwrightError(f"only Bundler v0.3 is read; the header says {header!r}", where(path, 1))
        first = 1
    tokens = _Tokens(path, lines, first)
    n_cameras, number = tokens.integer("the camera count")
    n_points, _ = tokens.integer("the point count")
    if n_cameras != len(names):
        raise SnapwrightError(f"bundle.out has {n_cameras} cameras but {listing} names {len(names)} images "
                              f"(they must match line for line)", where(path, number))

    shots: dict[int, Shot] = {}
    for index in range(n_cameras):
        values, number = tokens.take(15, f"camera {index} (f k1 k2, R, t: 15 numbers)")
        f, k1, k2 = values[:3]
        if f == 0 and not any(values[3:]):
            continue                                            # not registered
        name, image = names[index]
        source = where(path, number)
        if f <= 0:
            raise SnapwrightError(f"camera {index}: focal length {f} is not positive", source)
        R_b = checked_rotation(np.array(values[3:12]).reshape(3, 3), f"{source} (camera {index})")
        width, height = _image_size(image, sizes, name, source)
        camera = Camera(index + 1, "RADIAL", width, height, (f, width / 2, height / 2, k1, k2))
        shots[index + 1] = Shot(index + 1, name, camera, FLIP @ R_b, FLIP @ np.array(values[12:15]),
                                image if image.is_file() else None)

    points = np.empty((n_points, 3))
    colors = np.empty((n_points, 3), dtype=np.uint8)
    observations: list[list[tuple[int, float, float]]] = []
    for k in range(n_points):
        values, number = tokens.take(6, f"point {k} (position and colour)")
        points[k] = values[:3]
        if not all(0 <= c <= 255 for c in values[3:]):
            raise SnapwrightError(f"point {k}: colour {values[3:]} is outside 0..255", where(path, number))
        colors[k] = values[3:]
        count, _ = tokens.integer(f"point {k} view count")
        views, number = tokens.take(4 * count, f"point {k} view list ({count} x camera key x y)")
        seen = []
        for j in range(count):
            camera_index, _key, x, y = views[4 * j:4 * j + 4]
            shot = shots.get(int(camera_index) + 1)
            if camera_index != int(camera_index) or shot is None:
                raise SnapwrightError(f"point {k} is seen by camera {camera_index:g}, which is "
                                      f"{'not registered' if 0 <= camera_index < n_cameras else 'not in the file'}",
                                      where(path, number))
            cx, cy = shot.camera.named["cx"], shot.camera.named["cy"]
            seen.append((shot.id, cx + x, cy - y))
        observations.append(seen)
    if tokens.at != len(tokens.items):
        token, number = tokens.items[tokens.at]
        raise SnapwrightError(f"unexpected data after the last point: {token!r}", where(path, number))
    return Network(shots, points, colors, observations, source=os.fspath(path))


def write_bundler(network: Network, folder: str | os.PathLike) -> Path:
    """``bundle.out`` (v0.3) and ``list.txt`` in ``folder``. Bundler cameras are RADIAL with the
    principal point at the image centre: other cameras (a shifted centre, fx != fy, tangential
    distortion) cannot be written and are refused. Returns the path of bundle.out."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shots = sorted(network.shots.values(), key=lambda s: s.id)
    index = {shot.id: k for k, shot in enumerate(shots)}
    lines = ["# Bundle file v0.3", f"{len(shots)} {len(network.points)}"]
    for shot in shots:
        p = shot.camera.named
        f = p.get("f", p.get("fx"))
        if shot.camera.model in ("PINHOLE", "OPENCV") and p["fx"] != p["fy"] or shot.camera.model == "OPENCV" and (
                p["p1"] or p["p2"]):
            raise SnapwrightError(f"shot {shot.name}: Bundler cameras have one focal length and no tangential "
                                  f"distortion ({shot.camera.model} {shot.camera.params})", network.source or None)
        if abs(p["cx"] - shot.camera.width / 2) > 1e-9 or abs(p["cy"] - shot.camera.height / 2) > 1e-9:
            raise SnapwrightError(f"shot {shot.name}: Bundler puts the principal point at the image centre "
                                  f"({shot.camera.width / 2}, {shot.camera.height / 2}), not ({p['cx']}, {p['cy']})",
                                  network.source or None)
        k1 = p.get("k1", p.get("k", 0.0))
        k2 = p.get("k2", 0.0)
        R, t = FLIP @ shot.R, FLIP @ shot.t
        lines.append(f"{f!r} {k1!r} {k2!r}")
        lines += [" ".join(repr(float(v)) for v in row) for row in R]
        lines.append(" ".join(repr(float(v)) for v in t))
    colors = network.colors if network.colors is not None else np.full((len(network.points), 3), 128)
    for point, colour, seen in zip(network.points, colors, network.observations or [[]] * len(network.points)):
        lines.append(" ".join(repr(float(v)) for v in point))
        lines.append(" ".join(str(int(c)) for c in colour))
        views = []
        for shot_id, x, y in seen:
            cam = network.shots[shot_id].camera.named
            views.append(f"{index[shot_id]} {len(views)} {x - cam['cx']!r} {cam['cy'] - y!r}")
        lines.append(" ".join([str(len(views))] + views))
    bundle = folder / "bundle.out"
    try:
        bundle.write_text("\n".join(lines) + "\n", encoding="utf-8")
        (folder / "list.txt").write_text("".join(f"{shot.name}\n" for shot in shots), encoding="utf-8")
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror or exc})", folder) from None
    return bundle

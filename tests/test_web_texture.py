"""Texturing in the browser editor (issue 11): Debian's Chromium driven by web/tests/e2e-texture.mjs
against a real ``snapwright serve`` on a project made from a synthetic photo network (a gable house,
10 photos of 480 x 360, trees, cars and lamps in front of its facades). The script textures the
largest wall from the properties panel and checks the canvas against the texture's texels, switches
to the source mask, brushes a stroke from a chosen shot in the 3D view (mouse) and one from the shot
looked at in the shot view (touch), checks the mask under each stroke on the server, undoes and
redoes, and goes back to label colours. Fails (never skips) when a tool is missing."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import shapely

from snapwright.io import PointCloud
from snapwright.io.networks import read_network
from snapwright.model.project import Project
from snapwright.photo.cache import prepare_network
from snapwright.synth.photos import PhotoSettings, synthesize_network
from snapwright.server.launch import running_server
from browser_tools import WEB, require_tools

E2E_TIMEOUT = 120          # s
TEXELS_PER_METRE = 40      # coarse: the check is the editor's, not the texture's detail
RADIUS = 0.4               # m, the brush
MIN_FACING = 0.35          # |cos| between a shot's view of the stroke and the wall's normal
OCCLUDERS = 6


def occluded_project(folder: Path) -> Path:
    """A project made from the network of a gable house with occluders (as tests/network_project.py
    makes one without)."""
    synthesize_network("gable", PhotoSettings(photos=10, width=480, height=360, occluders=OCCLUDERS), folder / "net")
    network = read_network(folder / "net")
    cloud = PointCloud(network.points.copy(), colors=None if network.colors is None else network.colors.copy())
    path = folder / "photos.snapwright"
    Project.create(path, cloud, source=folder / "net", network=prepare_network(network)).close()
    return path


def wall_case(project: Project) -> dict:
    """The largest wall, sample points inside it, two horizontal strokes across it, and per stroke
    the shots that see all of it (most head-on first)."""
    model = project.model_json()
    planes = {plane["id"]: plane for plane in model["planes"]}

    def area(polygon: dict) -> float:
        return shapely.Polygon(polygon["outer"], polygon["holes"]).area

    walls = [p for p in model["polygons"] if model["labels"][str(p["id"])] == "wall"
             and abs(planes[p["plane"]]["normal"][2]) < 0.1]
    wall = max(walls, key=area)
    plane = planes[wall["plane"]]
    origin, u, v, normal = (np.array(plane[key]) for key in ("origin", "u", "v", "normal"))

    def to_world(uv: np.ndarray) -> np.ndarray:
        return origin + np.outer(uv[:, 0], u) + np.outer(uv[:, 1], v)

    inner = shapely.Polygon(wall["outer"], wall["holes"]).buffer(-2 * RADIUS)
    assert inner.area > 4 * RADIUS ** 2, f"wall {wall['id']} is too small to brush"

    low, high = np.array(inner.bounds[:2]), np.array(inner.bounds[2:])
    grid = np.stack(np.meshgrid(*np.linspace(low, high, 12).T), axis=-1).reshape(-1, 2)
    samples = grid[shapely.contains_xy(inner, grid[:, 0], grid[:, 1])]

    # horizontal and upward directions within the plane, in its (u, v) frame
    across = np.cross(normal, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    across2d = np.array([across @ u, across @ v])
    up2d = np.array([-across2d[1], across2d[0]])
    centre = np.array(inner.centroid.coords[0])

    def run_at(height: float) -> shapely.LineString:
        """The longest piece of the horizontal line ``height`` above the centre that lies in the wall."""
        line = shapely.LineString([centre + height * up2d - 50 * across2d, centre + height * up2d + 50 * across2d])
        inside = line.intersection(inner)
        pieces = list(inside.geoms) if hasattr(inside, "geoms") else [inside]
        return max(pieces, key=lambda piece: piece.length)

    def stroke(run: shapely.LineString) -> np.ndarray:
        a, b = (np.array(end) for end in (run.coords[0], run.coords[-1]))
        return to_world(np.array([a + (b - a) * t for t in np.linspace(0.2, 0.8, 5)]))

    def seeing(points: np.ndarray) -> list[int]:
        ring = np.concatenate([points + RADIUS * np.array(offset) for offset in (u, -u, v, -v)])
        ranked = []
        for sid, shot in project.photos().shots.items():
            pixels, depth = shot.project(ring)
            size = np.array([shot.camera.width, shot.camera.height])
            if np.any(depth <= 0) or np.any(pixels < 2) or np.any(pixels > size - 2):
                continue
            view = shot.center - points.mean(axis=0)
            facing = abs(float(view @ normal) / np.linalg.norm(view))
            if facing >= MIN_FACING:
                ranked.append((facing, sid))
        return [sid for _, sid in sorted(ranked, reverse=True)]

    # two strokes along the longest clear runs (windows make holes), at least 3 radii apart
    heights = shapely.get_coordinates(inner) @ up2d - centre @ up2d
    runs = sorted(((run.length, h, run) for h in np.linspace(heights.min(), heights.max(), 25)[1:-1]
                   if (run := run_at(h)).length > 4 * RADIUS), key=lambda entry: -entry[0])
    assert runs, f"no room for a stroke across wall {wall['id']}"
    apart = [run for run in runs if abs(run[1] - runs[0][1]) >= 3 * RADIUS]
    assert apart, f"no room for two strokes across wall {wall['id']}"
    first, second = stroke(runs[0][2]), stroke(apart[0][2])
    return {"polygon": wall["id"], "texels": TEXELS_PER_METRE, "radius": RADIUS,
            "samples": to_world(samples).tolist(), "stroke": first.tolist(), "shot_stroke": second.tolist(),
            "candidates": seeing(first), "shot_candidates": seeing(second)}


def test_editor_textures_and_brushes_a_wall(tmp_path):
    node = require_tools()
    path = occluded_project(tmp_path)
    project = Project.open(path)
    case = wall_case(project)
    project.close()
    assert len(case["samples"]) >= 20 and len(case["candidates"]) >= 2 and len(case["shot_candidates"]) >= 2, case
    case_file = tmp_path / "case.json"
    case_file.write_text(json.dumps(case))
    shots = tmp_path / "screenshots"
    with running_server(path) as (url, _):
        run = subprocess.run([node, str(WEB / "tests" / "e2e-texture.mjs"), url, str(shots), str(case_file)],
                             cwd=WEB, capture_output=True, text=True, timeout=E2E_TIMEOUT)
    print(run.stdout)
    assert run.returncode == 0, f"e2e texture failed:\n{run.stdout}\n{run.stderr}"
    assert "e2e texture: all steps passed" in run.stdout
    assert len(list(shots.glob("*.png"))) == 11

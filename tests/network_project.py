"""A project made from a synthetic photo network (as `snapwright project create NETWORK` makes it),
and a window of its truth as one shot sees it: for the photo-modelling edit and the editor's test."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from snapwright.geometry import newell_normal
from snapwright.io import PointCloud
from snapwright.io.networks import read_network
from snapwright.model.project import Project
from snapwright.photo.cache import prepare_network
from snapwright.synth.photos import PhotoSettings, synthesize_network


def network_project(folder: Path, photos: int = 14, width: int = 320, height: int = 240, seed: int = 0):
    """(project path, truth mesh) of a gable house's network written to ``folder``/net."""
    made = synthesize_network("gable", PhotoSettings(photos=photos, width=width, height=height, seed=seed),
                              folder / "net")
    network = read_network(folder / "net")
    cloud = PointCloud(network.points.copy(), colors=None if network.colors is None else network.colors.copy())
    path = folder / "photos.snapwright"
    Project.create(path, cloud, source=folder / "net", network=prepare_network(network)).close()
    return path, made.truth


@dataclass
class WindowView:
    shot: int
    corners: np.ndarray      # (4, 3) the window pane's corners (the truth's window face)
    pixels: np.ndarray       # (4, 2) their undistorted pixels in the shot
    diagonal: float          # of the truth model


def front_window(truth, project: Project, min_width: float = 24.0) -> WindowView:
    """The front-facade window (its recessed pane) that some shot sees largest (at least
    ``min_width`` px wide) and most head-on, in that shot's undistorted pixels."""
    diagonal = float(np.linalg.norm(np.ptp(truth.vertices, axis=0)))
    front = np.array([0.0, -1.0, 0.0])
    shots = project.photos().shots
    best = None
    for face, group in zip(truth.faces, truth.groups):
        ring = truth.vertices[face]
        if group != "window" or not np.allclose(newell_normal(ring), front, atol=1e-3):
            continue
        for sid, shot in shots.items():
            pixels, depth = shot.project(ring)
            size = np.array([shot.camera.width, shot.camera.height])
            if np.any(depth <= 0) or np.any(pixels < 8) or np.any(pixels > size - 8):
                continue
            width = float(np.ptp(pixels[:, 0]))
            facing = float((shot.center - ring.mean(axis=0)) @ front / np.linalg.norm(shot.center - ring.mean(axis=0)))
            score = width * facing
            if width >= min_width and (best is None or score > best[0]):
                best = (score, WindowView(sid, ring, pixels, diagonal))
    assert best is not None, "no shot sees a front window large enough"
    return best[1]


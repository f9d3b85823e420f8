"""Projects whose polygons are a synthetic network's truth, so that what texturing tests measure
are texturing errors, not modelling errors; and the truth a texture is compared with."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from snapwright.io.networks import read_network
from snapwright.model import polygons_from_mesh
from snapwright.model.project import Project
from snapwright.photo.cache import prepare_network
from snapwright.synth.photos import PhotoSettings, SyntheticNetwork, synthesize_network
from snapwright.synth.render import Lighting
from snapwright.texture.grid import TexelGrid


@dataclass
class TruthProject:
    made: SyntheticNetwork
    path: Path

    def open(self) -> Project:
        return Project.open(self.path)


def truth_project(folder: Path, kind: str, settings: PhotoSettings, name: str = "truth") -> TruthProject:
    """The network of building ``kind`` written to ``folder``/net, and a project (``name``.snapwright)
    holding the truth's polygons with that network."""
    made = synthesize_network(kind, settings, folder / "net")
    network = read_network(folder / "net")
    path = folder / f"{name}.snapwright"
    Project.from_polygons(path, polygons_from_mesh(made.truth), network=prepare_network(network, max_side=320)).close()
    return TruthProject(made, path)


@dataclass
class TexelTruth:
    """What the scene says about some texels of one texture."""

    flat: np.ndarray          # (N,) texel indices
    points: np.ndarray        # (N, 3) their centres
    faces: np.ndarray         # (N,) the building's scene face under each (-1: none)
    source: np.ndarray        # (N,) the texel's source shot
    albedo: np.ndarray        # (N, 3) true albedo, box-filtered over a texel
    level: np.ndarray         # (3,) the texture's exposure-normalised light (see expected_level)


def texel_truth(made: SyntheticNetwork, record: dict, mask: np.ndarray) -> TexelTruth:
    """The truth under every texel that has a source shot."""
    grid = TexelGrid.of_record(record)
    flat = np.flatnonzero(mask.ravel() >= 0)
    points = grid.centres(flat)
    normal = grid.normal
    faces, _ = made.scene.cast(points + 0.01 * normal, np.ascontiguousarray(np.broadcast_to(-normal, points.shape)))
    faces[np.asarray(made.scene.truth_face)[faces] < 0] = -1        # not the building's: no truth to compare
    albedo = np.zeros((len(flat), 3), np.float32)
    hit = faces >= 0
    albedo[hit] = made.scene.albedo(points[hit], faces[hit], 1.0 / grid.texels_per_metre)
    source = mask.ravel()[flat].astype(np.int64)
    return TexelTruth(flat, points, faces, source, albedo, expected_level(made, normal, source))


def expected_level(made: SyntheticNetwork, normal: np.ndarray, source: np.ndarray) -> np.ndarray:
    """(3,) the light a blended texture carries, by its construction: blending in the log domain
    anchors the texture at the mean log level of its sources, so a texel's colour is its albedo
    times the geometric mean, over the texture's texels, of their source's unshadowed irradiance
    (ambient + sun x max(0, n . s)) times that photo's RGB gain. Nothing here is fitted to the result."""
    logs = np.zeros(3)
    shots, counts = np.unique(source, return_counts=True)
    for shot, count in zip(shots.tolist(), counts.tolist()):
        light: Lighting = made.lighting[shot]
        lit = light.ambient + light.sun_strength * max(0.0, float(normal @ light.sun))
        logs += count * np.log(lit * np.asarray(light.gain, np.float64))
    return np.exp(logs / counts.sum())


def texel_errors(image: np.ndarray, truth: TexelTruth) -> np.ndarray:
    """(N,) mean absolute error over the channels, in 8-bit levels, of the texels against
    albedo x level."""
    got = image.reshape(-1, 3)[truth.flat].astype(np.float64)
    return np.abs(got - 255 * truth.albedo * truth.level).mean(axis=1)

"""Texturing a 61-polygon model from 30 photos of 12 megapixels at 200 texels per metre.

The model is the gable house's truth with the coplanar faces of each facade united again (61
polygons, window holes included; 4 of them face down or stand behind others and get no texture).
Its network: 30 synthetic photos (occluders, +-30 % exposure, white balance, sun shadows) are
rendered once at 1000 x 750 and enlarged 4x per side to 4000 x 3000 = 12 MP (bicubic), the
cameras scaled to match (focal lengths and principal point x 4, distortion unchanged), and kept
in bench/out/texture/ (``--fresh`` makes them again). Rendering 30 photos at 12 MP directly
would take the ray caster a quarter of an hour; enlarged photos have less detail, but texturing
costs the same: every 12 MP photo is read, decoded and sampled at full size.

Timed: one ``texture_polygons`` edit through ``Project.apply`` (as ``snapwright texture`` runs
it), by stage (visibility and best views; reading and sampling the photos; shadow ratios,
blending and filling; encoding the PNGs and committing), with the machine's load average.

    .venv/bin/python bench/bench_texture.py [--fresh] [--texels-per-metre 200]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import time
from pathlib import Path

import cv2
import numpy as np

from snapwright.geometry import newell_normal
from snapwright.io.mesh import PolygonMesh
from snapwright.io.networks import read_network, write_colmap_text
from snapwright.model import polygons_from_mesh
from snapwright.model.project import Project
from snapwright.photo.cache import prepare_network
from snapwright.photo.network import Camera, Network, Shot
from snapwright.synth.buildings import make_building
from snapwright.synth.photos import PhotoSettings, synthesize_network

OUT = Path(__file__).resolve().parent / "out" / "texture"
SCALE = 4
SETTINGS = PhotoSettings(photos=30, width=1000, height=750, seed=0, exposure=0.3, white_balance=0.05,
                         occluders=6, sun_shadows=True)


def united_truth() -> PolygonMesh:
    """The gable house with one object per label and plane: coplanar faces become one polygon."""
    truth = make_building("gable", SETTINGS.seed)
    names = []
    for face, group in zip(truth.faces, truth.groups):
        ring = truth.vertices[face]
        normal = newell_normal(ring)
        names.append(f"{group}_{np.round(normal, 3).tolist()}_{round(float(normal @ ring.mean(axis=0)), 3)}")
    return PolygonMesh(truth.vertices, truth.faces, truth.groups, names)


def enlarge(folder: Path) -> None:
    """Photos and cameras of the network in ``folder`` enlarged SCALE times per side."""
    network = read_network(folder)
    for shot in network.shots.values():
        image = cv2.imread(str(shot.image), cv2.IMREAD_COLOR)
        big = cv2.resize(image, (image.shape[1] * SCALE, image.shape[0] * SCALE), interpolation=cv2.INTER_CUBIC)
        cv2.imwrite(str(shot.image), big, [cv2.IMWRITE_JPEG_QUALITY, 94])
    cameras = {}
    for cid, camera in network.cameras.items():
        params = list(camera.params)
        params[:4] = [p * SCALE for p in params[:4]]          # OPENCV: fx fy cx cy (pixel edges at 0 and W)
        cameras[cid] = Camera(cid, camera.model, camera.width * SCALE, camera.height * SCALE, tuple(params))
    shots = {sid: Shot(s.id, s.name, cameras[s.camera.id], s.R, s.t, s.image) for sid, s in network.shots.items()}
    observations = [[(s, x * SCALE, y * SCALE) for s, x, y in seen] for seen in network.observations]
    write_colmap_text(Network(shots, network.points, network.colors, observations, network.source), folder / "sparse")


def prepare(fresh: bool) -> Path:
    """The benchmark's project (made once)."""
    project = OUT / "bench.snapwright"
    if project.exists() and not fresh:
        return project
    shutil.rmtree(OUT, ignore_errors=True)
    OUT.mkdir(parents=True)
    truth = united_truth()
    start = time.perf_counter()
    synthesize_network("gable", SETTINGS, OUT / "net", truth=truth)
    rendered = time.perf_counter() - start
    enlarge(OUT / "net")
    print(f"rendered {SETTINGS.photos} photos of {SETTINGS.width} x {SETTINGS.height} in {rendered:.0f} s, enlarged "
          f"to {SETTINGS.width * SCALE} x {SETTINGS.height * SCALE} in {time.perf_counter() - start - rendered:.0f} s")
    network = read_network(OUT / "net")
    Project.from_polygons(project, polygons_from_mesh(truth), network=prepare_network(network, max_side=1000)).close()
    return project


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fresh", action="store_true", help="render the photos and make the project again")
    parser.add_argument("--texels-per-metre", type=float, default=200.0)
    args = parser.parse_args()
    path = prepare(args.fresh)
    work = OUT / "run.snapwright"
    shutil.copy(path, work)
    project = Project.open(work)
    shots = project.photos().shots
    camera = next(iter(shots.values())).camera
    stages: dict[str, float] = {}
    clock = [time.perf_counter(), "start"]

    def progress(stage: str, fraction: float) -> None:
        now = time.perf_counter()
        stages[clock[1]] = stages.get(clock[1], 0.0) + now - clock[0]
        clock[0], clock[1] = now, stage

    load = os.getloadavg()
    cpu = time.process_time()
    start = time.perf_counter()
    result = project.apply({"op": "texture_polygons", "texels_per_metre": args.texels_per_metre}, progress=progress)
    total = time.perf_counter() - start
    cpu = time.process_time() - cpu
    stages[clock[1]] = stages.get(clock[1], 0.0) + time.perf_counter() - clock[0]
    textures = project.model.textures
    texels = sum(r["width"] * r["height"] for r in textures.values())
    print(f"{len(project.model.polygons)} polygons ({len(textures)} textured, {texels / 1e6:.1f} M texels at "
          f"{args.texels_per_metre:g} per metre) from {len(shots)} photos of {camera.width} x {camera.height}: "
          f"{total:.1f} s (the edit: {result['seconds']:.1f} s; CPU time of all its threads {cpu:.1f} s); "
          f"load average before {load[0]:.1f} after {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; peak memory "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2:.2f} GB")
    names = {"start": "grids + occluders", "visibility": "visibility + best views", "sampling": "photos read + sampled",
             "blending": "shadows + blending + fill", "done": "PNG encoding + commit"}
    for stage, seconds in stages.items():
        print(f"  {names.get(stage, stage):28s} {seconds:6.1f} s")
    project.close()
    work.unlink()


if __name__ == "__main__":
    main()

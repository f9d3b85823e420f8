"""LSD line segments on a 12-megapixel photo, and the steps a network import runs per shot.

The photo is a Sceaux castle shot (../shared/data/sceaux_castle, 2832 x 2128, SIMPLE_RADIAL)
enlarged by sqrt(2) per side (4005 x 3009 = 12.05 MP, bicubic) with its camera scaled to match.
Timed, each the median of ``--repeat`` runs on the same array (no disk reads):

1. ``cv2.createLineSegmentDetector().detect`` on the grey 12 MP image (full resolution);
2. the same on a copy shrunk to a longer side of 2000 px (``--lsd-max-side 2000``);
3. undistorting the 12 MP colour photo (``photo.undistort.undistort_image``: remap to PINHOLE);
4. a whole ``shot_segments`` (undistort + grey + LSD) on the 12 MP photo read from a PNG.

    .venv/bin/python bench/bench_lsd.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from snapwright.io.networks import read_colmap
from snapwright.photo.lines import detect_segments, shot_segments
from snapwright.photo.network import Camera, Shot
from snapwright.photo.undistort import undistort_image

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "sceaux_castle"


def timed(function, repeat: int) -> tuple[float, object]:
    seconds, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    network = read_colmap(DATA)
    shot = network.shots[min(network.shots)]
    photo = cv2.imread(str(shot.image), cv2.IMREAD_COLOR)
    factor = np.sqrt(2.0)
    size = (int(round(photo.shape[1] * factor)), int(round(photo.shape[0] * factor)))
    big = cv2.resize(photo, size, interpolation=cv2.INTER_CUBIC)
    f, cx, cy, k = shot.camera.params
    sx, sy = size[0] / photo.shape[1], size[1] / photo.shape[0]
    camera = Camera(1, "SIMPLE_RADIAL", size[0], size[1], (f * sx, cx * sx, cy * sy, k))
    grey = cv2.cvtColor(big, cv2.COLOR_BGR2GRAY)
    print(f"photo {shot.image.name} enlarged to {size[0]} x {size[1]} = {size[0] * size[1] / 1e6:.2f} MP; "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, OpenCV {cv2.__version__}, "
          f"{cv2.getNumThreads()} OpenCV threads")
    seconds, lines = timed(lambda: detect_segments(grey), args.repeat)
    print(f"LSD, full 12 MP:                  {seconds:6.2f} s  {len(lines):6d} segments")
    scale = 2000 / max(size)
    seconds, lines = timed(lambda: detect_segments(grey, scale), args.repeat)
    print(f"LSD, shrunk to 2000 px:           {seconds:6.2f} s  {len(lines):6d} segments")
    big_shot = Shot(1, "big.png", camera, shot.R, shot.t)
    seconds, _ = timed(lambda: undistort_image(big_shot, big), args.repeat)
    print(f"undistort (remap to PINHOLE):     {seconds:6.2f} s")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "big.png"
        cv2.imwrite(str(path), big, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        on_disk = Shot(1, "big.png", camera, shot.R, shot.t, path)
        seconds, segments = timed(lambda: shot_segments(on_disk), args.repeat)
        print(f"shot_segments (read+undistort+LSD): {seconds:5.2f} s  {len(segments):6d} segments (>= 10 px)")


if __name__ == "__main__":
    main()

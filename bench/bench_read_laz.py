"""Benchmark: reading a 10-million-point LAZ file, whole and streamed with voxel thinning.

Generates bench/out/city_10M.laz once (points on a ground plane and building
walls, with colours and normals), then measures each reading mode in a fresh
process: wall time and peak resident memory (ru_maxrss).

    .venv/bin/python bench/bench_read_laz.py [--points 10000000] [--voxel 0.25]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "out"

MEASURE = r"""
import json, resource, sys, time
mode, path, voxel = sys.argv[1], sys.argv[2], float(sys.argv[3])
start = time.perf_counter()
if mode == "laspy.read (baseline)":
    import laspy
    data = laspy.read(path)
    count = len(data.points)
else:
    from snapwright.io import read_cloud
    cloud = read_cloud(path, voxel=voxel if mode.startswith("streamed") else None)
    count = len(cloud)
seconds = time.perf_counter() - start
peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"mode": mode, "points": count, "seconds": seconds, "peak_mb": peak_mb}))
"""


def generate(path: Path, total: int, chunk: int = 1_000_000) -> None:
    from snapwright.io import PointCloud, write_las_chunks

    rng = np.random.default_rng(0)
    walls = rng.uniform(0, 200, (60, 2))

    def chunks():
        for start in range(0, total, chunk):
            n = min(chunk, total - start)
            ground = rng.random(n) < 0.5
            points = np.empty((n, 3))
            normals = np.zeros((n, 3))
            points[ground, :2] = rng.uniform(0, 200, (ground.sum(), 2))
            points[ground, 2] = rng.normal(0, 0.01, ground.sum())
            normals[ground, 2] = 1
            wall = rng.integers(0, len(walls), (~ground).sum())
            along = rng.uniform(0, 15, (~ground).sum())
            points[~ground, 0] = walls[wall, 0] + along
            points[~ground, 1] = walls[wall, 1]
            points[~ground, 2] = rng.uniform(0, 12, (~ground).sum())
            normals[~ground, 1] = -1
            colors = rng.integers(0, 256, (n, 3)).astype(np.uint8)
            yield PointCloud(points, normals, colors, {"intensity": rng.integers(0, 4096, n).astype(np.uint16)})

    write_las_chunks(chunks(), path, np.array([[0, 0, -1.0], [215, 200, 13.0]]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000_000)
    parser.add_argument("--voxel", type=float, default=0.25)
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    path = OUT / f"city_{args.points // 1_000_000}M.laz"
    if not path.exists():
        start = time.perf_counter()
        generate(path, args.points)
        print(f"generated {path} ({path.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - start:.0f} s")
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, python {platform.python_version()}")
    for mode in ("laspy.read (baseline)", "read_cloud (whole)", f"streamed voxel {args.voxel} m"):
        result = subprocess.run([sys.executable, "-c", MEASURE, mode, str(path), str(args.voxel)],
                                capture_output=True, text=True, check=True)
        row = json.loads(result.stdout)
        print(f"{row['mode']:28s} {row['points']:>11,} points  {row['seconds']:7.1f} s  peak {row['peak_mb']:7.0f} MB")


if __name__ == "__main__":
    main()

"""Benchmark: phase 1 of reconstruction (normals -> segments -> planes -> polygons) on 1 million points.

A synthetic scan of the `balconies` block (seed 3, all scanners, noise 0.002 x diagonal,
without normals so that PCA normals are part of the run) is made at the density that gives
about 1 million points; the pipeline then runs in a fresh process, which reports the wall time
of each stage and its peak resident memory.

    .venv/bin/python bench/bench_reconstruct.py [--points 1000000]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"

MEASURE = r"""
import json, resource, sys, time
from snapwright.io import read_cloud
from snapwright.recon import reconstruct
cloud = read_cloud(sys.argv[1])
start = time.perf_counter()
result = reconstruct(cloud)
report = result.report()
report["wall_seconds"] = time.perf_counter() - start
report["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(report))
"""


def make_scan(path: Path, points: int) -> None:
    from snapwright.io import write_cloud
    from snapwright.synth import ScanSettings, make_building, simulate_scan

    truth = make_building("balconies", 3)
    probe = simulate_scan(truth, ScanSettings(density=50, noise=0.002, scanners="all", seed=3, normals=False))
    density = 50 * points / len(probe)
    cloud = simulate_scan(truth, ScanSettings(density=density, noise=0.002, scanners="all", seed=3, normals=False))
    write_cloud(cloud, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    path = OUT / f"balconies_{args.points // 1000}k.ply"
    if not path.exists():
        make_scan(path, args.points)
    print(f"machine: {platform.machine()}, {platform.system()}, python {platform.python_version()}")
    result = subprocess.run([sys.executable, "-c", MEASURE, str(path)], capture_output=True, text=True, check=True)
    row = json.loads(result.stdout)
    print(f"{row['points']:,} points -> {row['segments']} segments, {row['polygons']} polygons, "
          f"{row['unclaimed']:,} unclaimed")
    for stage, seconds in row["seconds"].items():
        print(f"  {stage:14s} {seconds:6.2f} s")
    print(f"wall time {row['wall_seconds']:.1f} s, peak memory {row['peak_mb']:.0f} MB")


if __name__ == "__main__":
    main()

"""Benchmark: the whole ``reconstruct`` of one synthetic house (issue 4: 100k points in <= 2 s).

The scan is the one bench/accept_snap.py makes (all scanners, noise 0.005 x diagonal, the
default density, normals from the simulator); the dormer house, seed 0, has 97,909 points. Each
run is a fresh process timed over ``--repeats`` reconstructions (the best and the median per
stage). With ``--against SRC``, the same scan is also reconstructed by another source tree
(``git worktree add /tmp/old HEAD`` then ``--against /tmp/old/src``), the runs alternating so
that both see the same machine load.

    .venv/bin/python bench/bench_house.py [--type dormer] [--seed 0] [--repeats 5] [--against SRC]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "out"

MEASURE = r"""
import json, sys, time
from snapwright.io import read_cloud
from snapwright.recon import reconstruct
cloud = read_cloud(sys.argv[1])
start = time.perf_counter()
result = reconstruct(cloud)
seconds = dict(result.seconds, wall=time.perf_counter() - start)
closed = bool(result.snapping and result.snapping.get("watertight"))
print(json.dumps({"points": len(cloud), "seconds": seconds, "closed": closed,
                  "polygons": len(set(result.mesh.objects))}))
"""


def make_scan(path: Path, kind: str, seed: int) -> None:
    from snapwright.io import write_cloud
    from snapwright.synth import ScanSettings, make_building, simulate_scan

    truth = make_building(kind, seed)
    write_cloud(simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed)), path)


def run_once(path: Path, source: str | None) -> dict:
    env = dict(os.environ)
    if source:
        env["PYTHONPATH"] = source
    result = subprocess.run([sys.executable, "-c", MEASURE, str(path)], capture_output=True, text=True,
                            check=True, env=env)
    return json.loads(result.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--type", default="dormer")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--against", help="another source tree (its src folder) to time on the same scan")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    path = OUT / f"house_{args.type}_{args.seed}.ply"
    if not path.exists():
        make_scan(path, args.type, args.seed)
    trees = {"this tree": None} if not args.against else {"against": args.against, "this tree": None}
    runs = {name: [] for name in trees}
    for _ in range(args.repeats):
        for name, source in trees.items():
            runs[name].append(run_once(path, source))
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.1f}")
    first = runs["this tree"][0]
    print(f"{args.type} seed {args.seed}: {first['points']:,} points, {args.repeats} runs per tree "
          f"(best / median seconds)")
    stages = list(first["seconds"])
    print(f"{'stage':14s}" + "".join(f"{name:>22s}" for name in trees))
    for stage in stages:
        cells = []
        for name in trees:
            values = [run["seconds"].get(stage, 0.0) for run in runs[name]]
            cells.append(f"{min(values):10.3f} / {np.median(values):6.3f}  ")
        print(f"{stage:14s}" + "".join(f"{cell:>22s}" for cell in cells))
    for name in trees:
        run = runs[name][0]
        print(f"{name}: closed {'yes' if run['closed'] else 'no'}, {run['polygons']} polygons")


if __name__ == "__main__":
    main()

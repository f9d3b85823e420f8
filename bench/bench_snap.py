"""Snapping speed: the whole snap of each building type's soup, and the editor's local re-snap.

1. For every building type (synthetic scan, noise 0.005 x diagonal, complete coverage, with
   windows and doors): the phase-1 soup is made once, then snapped, merged, welded and closed
   (``snap_polygons``); the seconds of that are printed with the polygon count.
2. A street of such buildings side by side (>= 200 polygons) is snapped once; then, many times
   over, one vertex of a random polygon is moved by up to 0.5 m in its plane and ``resnap``
   re-searches and re-optimizes around it. Median, 95th percentile and maximum are printed.

With ``--against SRC`` the re-snap trials run in fresh processes, alternating ``--rounds`` times
between this tree and another source tree (``git worktree add /tmp/old HEAD`` then ``--against
/tmp/old/src``) on the same street, so that both see the same machine load; the whole snaps of
part 1 are left out then.

    .venv/bin/python bench/bench_snap.py [--trials 100] [--against SRC --rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from snapwright.model import PlanarPolygon
from snapwright.recon import reconstruct
from snapwright.recon.pipeline import LENGTH_UNITS_PER_DIAGONAL
from snapwright.snap import SnapSettings, Soup, snap, snap_polygons
from snapwright.snap.snapping import resnap
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan

OUT = Path(__file__).resolve().parent / "out"

# run by a fresh interpreter (with another tree first on PYTHONPATH): the trials on a saved street
MEASURE = r"""
import json, pickle, sys
sys.path.insert(0, sys.argv[1])
from bench_snap import resnap_trials
polygons, diagonal = pickle.loads(open(sys.argv[2], "rb").read())
print(json.dumps(resnap_trials(polygons, diagonal, int(sys.argv[3]))))
"""


def soups() -> dict[str, tuple[list[PlanarPolygon], float]]:
    made = {}
    for kind in sorted(BUILDING_TYPES):
        scan = simulate_scan(make_building(kind, 0), ScanSettings(noise=0.005, scanners="all", seed=0))
        made[kind] = (reconstruct(scan, snap=False).soup, scan.diagonal)
    return made


def settings_for(diagonal: float) -> SnapSettings:
    return SnapSettings(r_max=0.04 * diagonal, length_unit=diagonal / LENGTH_UNITS_PER_DIAGONAL)


def street(made: dict, minimum: int) -> tuple[list[PlanarPolygon], float]:
    """Copies of the soups, 40 m apart along x, until there are ``minimum`` polygons."""
    polygons, shift, diagonal = [], 0.0, 0.0
    while len(polygons) < minimum:
        for soup, d in made.values():
            for p in soup:
                plane = type(p.plane)(p.plane.normal, p.plane.offset + p.plane.normal[0] * shift)
                # the frame of the shifted plane differs from the original's only by the offset
                ring = lambda r: plane.to_2d(p.plane.to_3d(r) + [shift, 0, 0])
                polygons.append(PlanarPolygon(plane, ring(p.exterior), [ring(h) for h in p.holes], p.segment))
            shift += 40.0
            diagonal = max(diagonal, d)
    return polygons, diagonal


def resnap_trials(polygons: list[PlanarPolygon], diagonal: float, trials: int) -> dict:
    """The street snapped once, then ``trials`` one-vertex moves each followed by a re-snap."""
    soup = Soup.from_polygons(polygons)
    settings = settings_for(diagonal)
    start = time.perf_counter()
    state = snap(soup, settings)
    first = time.perf_counter() - start
    rng = np.random.default_rng(0)
    times, rounds = [], []
    matches = state.matches
    for _ in range(trials):
        polygon = int(rng.integers(soup.polygon_count))
        vertex = int(rng.choice(np.flatnonzero(soup.polygon == polygon)))
        soup.xy[vertex] += rng.uniform(-0.5, 0.5, 2)
        start = time.perf_counter()
        again = resnap(soup, matches, np.array([polygon]), settings)
        times.append((time.perf_counter() - start) * 1000)
        matches = again.matches
        rounds.append(again.report["rounds"])
    return {"polygons": len(polygons), "vertices": soup.vertex_count, "first": first, "ms": times,
            "rounds": rounds, "matches": len(matches.vv) + len(matches.ve) + len(matches.vf),
            "positions": soup.positions().tolist()}


def summary(ms: list[float]) -> str:
    return f"median {np.median(ms):.1f} ms, 95th percentile {np.percentile(ms, 95):.1f} ms, max {max(ms):.1f} ms"


def alternate(polygons: list[PlanarPolygon], diagonal: float, against: str, rounds: int, trials: int) -> None:
    """The re-snap trials in fresh processes, this tree and ``against`` taking turns."""
    OUT.mkdir(exist_ok=True)
    street = OUT / "snap_street.pickle"
    street.write_bytes(pickle.dumps((polygons, diagonal)))
    trees = {"against": against, "this tree": None}
    runs: dict[str, list[dict]] = {name: [] for name in trees}
    for _ in range(rounds):
        for name, source in trees.items():
            env = dict(os.environ)
            if source:
                env["PYTHONPATH"] = source
            done = subprocess.run([sys.executable, "-c", MEASURE, str(Path(__file__).resolve().parent), str(street),
                                   str(trials)], capture_output=True, text=True, check=True, env=env)
            runs[name].append(json.loads(done.stdout.splitlines()[-1]))
            print(f"  {name:9s} {summary(runs[name][-1]['ms'])}; trials over 4 rounds: "
                  f"{sum(r > 4 for r in runs[name][-1]['rounds'])}; load {os.getloadavg()[0]:.1f}", flush=True)
    for name in trees:
        print(f"{name:9s} all {rounds * trials} trials: {summary([t for run in runs[name] for t in run['ms']])}")
    ours, theirs = runs["this tree"][0], runs["against"][0]
    gap = np.abs(np.array(ours["positions"]) - np.array(theirs["positions"])).max()
    print(f"after {trials} re-snaps: {ours['matches']} / {theirs['matches']} matches (this tree / against), "
          f"vertices at most {gap:.2e} apart")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--against", help="another source tree (its src folder) to alternate the re-snaps with")
    parser.add_argument("--rounds", type=int, default=3, help="with --against: runs per tree")
    args = parser.parse_args()
    made = soups()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.1f}")
    polygons, diagonal = street(made, 200)
    if args.against:
        print(f"re-snap after moving one vertex of a street of {len(polygons)} polygons, {args.trials} trials per run:")
        alternate(polygons, diagonal, args.against, args.rounds, args.trials)
        return
    print("whole snap (search, pruning, optimization, merging, welding, ground):")
    for kind, (soup, diagonal) in made.items():
        start = time.perf_counter()
        result = snap_polygons(soup, settings_for(diagonal))
        seconds = time.perf_counter() - start
        print(f"  {kind:10s} {len(soup):3d} polygons  {seconds:6.3f} s  watertight {result.report['watertight']}")
    run = resnap_trials(polygons, diagonal, args.trials)
    print(f"street of {run['polygons']} polygons ({run['vertices']} vertices): first snap {run['first']:.2f} s")
    print(f"re-snap after moving one vertex, {args.trials} trials: {summary(run['ms'])}; "
          f"trials over 4 rounds: {sum(r > 4 for r in run['rounds'])}")


if __name__ == "__main__":
    main()

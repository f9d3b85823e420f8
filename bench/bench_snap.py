"""Snapping speed: the whole snap of each building type's soup, and the editor's local re-snap.

1. For every building type (synthetic scan, noise 0.005 x diagonal, complete coverage, with
   windows and doors): the phase-1 soup is made once, then snapped, merged, welded and closed
   (``snap_polygons``); the seconds of that are printed with the polygon count.
2. A street of such buildings side by side (>= 200 polygons) is snapped once; then, many times
   over, one vertex of a random polygon is moved by up to 0.5 m in its plane and ``resnap``
   re-searches and re-optimizes around it. Median and 95th percentile are printed.

    .venv/bin/python bench/bench_snap.py [--trials 100]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from snapwright.model import PlanarPolygon
from snapwright.recon import reconstruct
from snapwright.recon.pipeline import LENGTH_UNITS_PER_DIAGONAL
from snapwright.snap import SnapSettings, Soup, snap, snap_polygons
from snapwright.snap.snapping import resnap
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    args = parser.parse_args()
    made = soups()
    print("whole snap (search, pruning, optimization, merging, welding, ground):")
    for kind, (soup, diagonal) in made.items():
        start = time.perf_counter()
        result = snap_polygons(soup, settings_for(diagonal))
        seconds = time.perf_counter() - start
        print(f"  {kind:10s} {len(soup):3d} polygons  {seconds:6.3f} s  watertight {result.report['watertight']}")

    polygons, diagonal = street(made, 200)
    soup = Soup.from_polygons(polygons)
    settings = settings_for(diagonal)
    start = time.perf_counter()
    state = snap(soup, settings)
    print(f"street of {len(polygons)} polygons ({soup.vertex_count} vertices): first snap {time.perf_counter() - start:.2f} s")
    rng = np.random.default_rng(0)
    times = []
    matches = state.matches
    for _ in range(args.trials):
        polygon = int(rng.integers(soup.polygon_count))
        vertex = int(rng.choice(np.flatnonzero(soup.polygon == polygon)))
        soup.xy[vertex] += rng.uniform(-0.5, 0.5, 2)
        start = time.perf_counter()
        matches = resnap(soup, matches, np.array([polygon]), settings).matches
        times.append(time.perf_counter() - start)
    times = np.array(times) * 1000
    print(f"re-snap after moving one vertex, {args.trials} trials: median {np.median(times):.1f} ms, "
          f"95th percentile {np.percentile(times, 95):.1f} ms, max {times.max():.1f} ms")


if __name__ == "__main__":
    main()

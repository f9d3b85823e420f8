"""Frame times of the browser editor's point cloud: 1M and 5M points in headless Chromium (SwiftShader).

For each size a synthetic scan of a gable house (every surface, noise 0.02% of its diagonal, at the density that
gives the count) is written into a project beside the house's model: the project is made from the
model's polygons and the cloud's arrays (points, colours, segment labels -1) are put into its store,
which skips a reconstruction of millions of points. ``snapwright serve`` runs it on 127.0.0.1 and
web/tests/frames.mjs loads the editor with the point budget at the cloud's size, waits until every
point is loaded, then times frames for a few seconds while the camera orbits (the moving budget of
250k points is drawn) and while it is still (every point is drawn).
Printed: points loaded, seconds to the first (coarse) drawing and to the full load, median / 95th
percentile frame time moving and still, and the 5M / 1M ratios. Software rendering makes the
absolute times machine-bound: compare ratios.

    .venv/bin/python bench/bench_editor.py [--sizes 1000000 5000000] [--seconds 3] [--viewport 1280x800]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from snapwright.model import polygons_from_mesh
from snapwright.model.project import Project
from snapwright.server.launch import running_server
from snapwright.synth import ScanSettings, make_building, simulate_scan

WEB = Path(__file__).resolve().parents[1] / "web"


def make_project(path: Path, count: int, seed: int = 0) -> int:
    """A gable house's model with a scan of it of exactly ``count`` points."""
    house = make_building("gable", seed, details=False)
    probe = simulate_scan(house, ScanSettings(density=100.0, scanners="all", seed=seed, normals=False))
    density = 100.0 * count / len(probe.points) * 1.02           # a little over, then trimmed
    cloud = simulate_scan(house, ScanSettings(density=density, noise=0.0002, scanners="all", seed=seed,
                                              normals=False))
    keep = np.sort(np.random.default_rng(seed).permutation(len(cloud.points))[:count])
    project = Project.from_polygons(path, polygons_from_mesh(house), r_max=0.1)
    with project.store.transaction():
        project.store.put_array("points", np.asarray(cloud.points[keep], dtype=np.float64))
        project.store.put_array("colors", np.asarray(cloud.colors[keep], dtype=np.uint8))
        project.store.put_array("labels", np.full(len(keep), -1, dtype=np.int32))
    project.close()
    return len(keep)


def frames(base: str, budget: int, seconds: float, viewport: str) -> dict:
    node = shutil.which("node")
    if node is None or not (WEB / "dist" / "index.html").is_file():
        raise SystemExit("needs node and the built editor: cd web && npm ci && npm run build")
    run = subprocess.run([node, str(WEB / "tests" / "frames.mjs"), base, str(budget), str(seconds), viewport],
                         cwd=WEB, capture_output=True, text=True, timeout=1800)
    if run.returncode != 0:
        raise SystemExit(f"frames.mjs failed:\n{run.stdout}\n{run.stderr}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000_000, 5_000_000])
    parser.add_argument("--seconds", type=float, default=3.0, help="timed seconds moving and again still")
    parser.add_argument("--viewport", default="1280x800")
    parser.add_argument("--json", type=Path, help="also write the raw results here")
    args = parser.parse_args()

    results = []
    with tempfile.TemporaryDirectory() as folder:
        for size in args.sizes:
            path = Path(folder) / f"cloud_{size}.snapwright"
            made = time.perf_counter()
            count = make_project(path, size)
            print(f"{count:,} points: project written in {time.perf_counter() - made:.1f} s", flush=True)
            with running_server(path, timeout=120) as (base, _):
                result = frames(base, size, args.seconds, args.viewport)
            results.append(result)
            path.unlink()

    print(f"\nviewport {args.viewport}, SwiftShader; frame = requestAnimationFrame to requestAnimationFrame")
    header = (f"{'points':>10} {'first drawn s':>13} {'loaded s':>9} {'moving drawn':>12} {'moving med ms':>13} "
              f"{'moving p95 ms':>13} {'still med ms':>12} {'still p95 ms':>12}")
    print(header)
    for r in results:
        print(f"{r['loaded']:>10,} {r['first_drawn_s']:>13.2f} {r['load_s']:>9.2f} {max(r['moving']['drawn']):>12,} "
              f"{r['moving']['median_ms']:>13.1f} {r['moving']['p95_ms']:>13.1f} "
              f"{r['still']['median_ms']:>12.1f} {r['still']['p95_ms']:>12.1f}")
    if len(results) >= 2:
        small, big = results[0], results[-1]
        ratio = lambda *keys: _get(big, keys) / _get(small, keys)  # noqa: E731
        print(f"ratio {big['loaded']:,} / {small['loaded']:,}: points {big['loaded'] / small['loaded']:.1f}x, "
              f"load {ratio('load_s'):.2f}x, moving median {ratio('moving', 'median_ms'):.2f}x, "
              f"moving p95 {ratio('moving', 'p95_ms'):.2f}x, still median {ratio('still', 'median_ms'):.2f}x")
    for r in results:
        print(f"{r['loaded']:,} points: still / moving median {r['still']['median_ms'] / r['moving']['median_ms']:.2f}x")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


def _get(result: dict, keys: tuple) -> float:
    for key in keys:
        result = result[key]
    return result


if __name__ == "__main__":
    main()

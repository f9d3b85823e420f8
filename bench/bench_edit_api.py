"""Edit latency through the HTTP API: one edit plus the incremental re-snap, as the editor sees it.

A bare gable house with 2 x 5 recessed windows on each of its two long facades is connected
window by window (each gets four reveals and a hole), which gives a model of about 100 polygons.
Then ``snapwright serve`` runs it on 127.0.0.1 and a client drags window corners and whole
windows by a few centimetres (snapping on), one request at a time over a kept-alive connection.
Printed: the polygon count, median / 95th percentile / max of the request's wall time, and the
share of it the server spent in the edit itself (operation + re-snap, the reply's "seconds").

    .venv/bin/python bench/bench_edit_api.py [--edits 300]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

from snapwright.model.project import Project
from snapwright.server.launch import running_server
from snapwright.synth.models import building_with_windows


def model_with_windows(path: Path) -> tuple[int, list[int]]:
    polygons, groups = building_with_windows("gable", 0, rows=2, columns=5, facades=2)
    project = Project.from_polygons(path, polygons, r_max=0.1)
    windows = []
    for wall, *panes in groups:
        for pane in panes:
            project.apply({"op": "connect", "child": pane, "parent": wall})
            windows.append(pane)
    count = len(project.model.polygons)
    project.close()
    return count, windows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edits", type=int, default=300)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="snapwright-bench-"))
    count, windows = model_with_windows(folder / "windows.snapwright")
    rng = np.random.default_rng(0)
    wall_times, server_times = [], []
    with running_server(folder / "windows.snapwright") as (base, _):
        with httpx.Client(base_url=base, timeout=30) as client:
            model = {p["id"]: p for p in client.get("/api/model").json()["polygons"]}
            assert model and client.get("/api/model").json()["closed"], "the benchmark model must start closed"
            for trial in range(args.edits + 10):
                window = int(rng.choice(windows))
                if trial % 2:
                    corner = int(rng.integers(4))
                    u, v = model[window]["outer"][corner]
                    request = {"op": "move_vertex", "polygon": window, "vertex": corner,
                               "to": [u + rng.uniform(-0.03, 0.03), v + rng.uniform(-0.03, 0.03)]}
                else:
                    request = {"op": "move_polygon", "polygon": window, "by": rng.uniform(-0.03, 0.03, 2).tolist()}
                clock = time.perf_counter()
                reply = client.post("/api/ops", json=request)
                elapsed = time.perf_counter() - clock
                reply.raise_for_status()
                body = reply.json()
                model = {p["id"]: p for p in body["polygons"]}
                if trial >= 10:   # the first requests warm caches and the connection
                    wall_times.append(elapsed)
                    server_times.append(body["result"]["seconds"])
            closed = client.get("/api/model").json()["closed"]
    wall, inner = np.array(wall_times) * 1000, np.array(server_times) * 1000
    print(f"model: {count} polygons, {args.edits} edits (snapping on), closed at the end: {closed}")
    print(f"request wall time: median {np.median(wall):.1f} ms, p95 {np.percentile(wall, 95):.1f} ms, "
          f"max {wall.max():.1f} ms")
    print(f"edit + re-snap in the server: median {np.median(inner):.1f} ms, p95 {np.percentile(inner, 95):.1f} ms "
          f"({np.median(inner) / np.median(wall):.0%} of the median request)")


if __name__ == "__main__":
    main()

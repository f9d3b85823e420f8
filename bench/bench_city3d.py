"""Benchmark: the automatic reconstruction of every real airborne cloud in ``../shared/data/city3d``.

Per file: points, model polygons, how the model was closed (``snapped``: snapping and extrusion
closed it; ``2.5d``: the roof-prism closure of :mod:`snapwright.snap.roofprisms`; ``lod1``: the
block fallback), whether the written mesh is closed by vertex index (every edge used by exactly
two faces, no welding tolerance), the mean distance of the input points to the model relative to
the cloud's diagonal (``evaluate_against_points``) and the seconds of ``reconstruct``. With
``--project``, also whether ``Project.from_reconstruction`` keeps the model closed (its own match
search judged afresh). Totals at the end.

    .venv/bin/python bench/bench_city3d.py [--files building_1 block_001] [--project]
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from snapwright.evaluate import evaluate_against_points
from snapwright.geometry import edge_use_counts
from snapwright.io import read_cloud
from snapwright.recon import reconstruct

CANDIDATES = [os.environ.get("SNAPWRIGHT_SHARED_DATA", ""), Path(__file__).resolve().parents[2] / "shared" / "data",
              "/work/shared/data"]


def city3d_files(names: list[str] | None) -> list[Path]:
    """The city3d clouds in natural order (building_2 before building_10), or the ``names`` asked for."""
    folder = next((Path(c) / "city3d" for c in CANDIDATES if c and (Path(c) / "city3d").is_dir()), None)
    if folder is None:
        raise SystemExit(f"city3d data not found in {', '.join(str(c) for c in CANDIDATES if c)}")
    natural = lambda p: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.stem)]  # noqa: E731
    files = sorted(folder.glob("*.ply"), key=natural)
    if names:
        files = [p for p in files if p.stem in set(names)]
    return files


def closed_by_index(mesh) -> bool:
    uses = edge_use_counts(mesh).values()
    return bool(mesh.faces) and all(count == 2 for count in uses)


def project_closed(path: Path, cloud, result) -> bool:
    from snapwright.model.project import Project

    with tempfile.TemporaryDirectory() as folder:
        project = Project.from_reconstruction(Path(folder) / "p.snapwright", cloud, result, {}, source=path)
        try:
            return project.closed
        finally:
            project.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", nargs="*", help="file stems (default: all)")
    parser.add_argument("--project", action="store_true", help="also check closedness as a project")
    args = parser.parse_args()
    header = (f"{'file':12s} {'points':>7s} {'polygons':>8s} {'closure':>8s} {'closed':>6s} {'mean (x D)':>10s}"
              f" {'seconds':>7s}")
    print(header + ("  project" if args.project else ""), flush=True)
    rows = []
    for path in city3d_files(args.files):
        cloud = read_cloud(path)
        start = time.perf_counter()
        result = reconstruct(cloud)
        seconds = time.perf_counter() - start
        snapping = result.snapping or {}
        closure = snapping.get("closure", "none")
        closed = closed_by_index(result.mesh)
        mean = (evaluate_against_points(result.mesh, cloud)["points_to_model"]["mean"] if result.mesh.faces
                else float("nan"))
        as_project = project_closed(path, cloud, result) if args.project else None
        rows.append((path.stem, len(cloud), len(result.polygons), closure, closed, mean, seconds, as_project))
        print(f"{path.stem:12s} {len(cloud):7,d} {len(result.polygons):8d} {closure:>8s}"
              f" {'yes' if closed else 'NO':>6s} {mean:10.5f} {seconds:7.2f}"
              + (f"  {'yes' if as_project else 'NO'}" if args.project else ""), flush=True)
    kinds = Counter(r[3] for r in rows)
    means = [r[5] for r in rows if np.isfinite(r[5])]
    print(f"\nclosed {sum(r[4] for r in rows)}/{len(rows)}; closure: "
          + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
          + f"; points-to-model mean x D: median {np.median(means):.5f}, mean {np.mean(means):.5f}; "
          f"polygons {sum(r[2] for r in rows)}; seconds {sum(r[6] for r in rows):.1f} "
          f"(largest {max(r[6] for r in rows):.1f})"
          + (f"; closed as projects {sum(bool(r[7]) for r in rows)}/{len(rows)}" if args.project else ""))


if __name__ == "__main__":
    main()

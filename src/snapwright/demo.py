"""``make demo`` until the editor exists: the command-line pipeline on a bundled synthetic scan."""

from __future__ import annotations

import json
from pathlib import Path

from snapwright.evaluate import evaluate_against_points
from snapwright.inspect import describe, format_summary
from snapwright.io import write_cloud, write_mesh
from snapwright.synth import ScanSettings, make_building, simulate_scan

DEMO_BUILDING = "dormer"
DEMO_SEED = 7
DEMO_SCAN = ScanSettings(density=300, noise=0.001, holes=2, outliers=0.005, scanners="ring", seed=DEMO_SEED)


def run_demo(folder: Path) -> dict[str, Path]:
    """Make the demo scan and its truth in ``folder``, describe and check them, print where they are."""
    folder.mkdir(parents=True, exist_ok=True)
    truth = make_building(DEMO_BUILDING, DEMO_SEED)
    cloud = simulate_scan(truth, DEMO_SCAN)
    paths = {"cloud": folder / "scan.ply", "truth": folder / "truth.obj", "report": folder / "scan_report.json"}
    write_cloud(cloud, paths["cloud"])
    write_mesh(truth, paths["truth"])
    print(format_summary(str(paths["cloud"]), describe(cloud)))
    print(format_summary(str(paths["truth"]), describe(truth)))
    report = evaluate_against_points(truth, cloud)
    paths["report"].write_text(json.dumps(report, indent=2))
    print(f"scan vs truth: mean distance {report['points_to_model']['mean']:.5f} x diagonal "
          f"({DEMO_SCAN.noise} noise, {DEMO_SCAN.outliers:.1%} outliers)")
    print("results:")
    for name, path in paths.items():
        print(f"  {name:7s} {path.resolve()}")
    return paths

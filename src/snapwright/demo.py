"""``make demo``: the command-line pipeline on a bundled synthetic scan, then the editor on its project.

Scan -> truth -> reconstruction (polygon soup, model, report, debug pictures) -> evaluation ->
a project file that ``snapwright serve`` opens for editing.
"""

from __future__ import annotations

import json
from pathlib import Path

from snapwright.evaluate import evaluate_against_points, evaluate_against_reference
from snapwright.summary import describe, format_summary
from snapwright.io import write_cloud, write_mesh
from snapwright.model import soup_to_mesh
from snapwright.model.project import Project
from snapwright.recon import reconstruct
from snapwright.synth import ScanSettings, make_building, simulate_scan

DEMO_BUILDING = "hip"  # it reconstructs closed from this scan; dormer and balconies do not yet (issue 4)
DEMO_SEED = 7
DEMO_SCAN = ScanSettings(density=300, noise=0.001, holes=2, outliers=0.005, scanners="ring", seed=DEMO_SEED)


def run_demo(folder: Path) -> dict[str, Path]:
    """Make the demo scan and its truth in ``folder``, describe and check them, print where they are."""
    folder.mkdir(parents=True, exist_ok=True)
    truth = make_building(DEMO_BUILDING, DEMO_SEED)
    cloud = simulate_scan(truth, DEMO_SCAN)
    paths = {"cloud": folder / "scan.ply", "truth": folder / "truth.obj", "soup": folder / "soup.obj",
             "model": folder / "model.obj", "report": folder / "report.json", "pictures": folder / "debug",
             "project": folder / "demo.snapwright"}
    write_cloud(cloud, paths["cloud"])
    write_mesh(truth, paths["truth"])
    print(format_summary(str(paths["cloud"]), describe(cloud)))
    print(format_summary(str(paths["truth"]), describe(truth)))
    scan_fit = evaluate_against_points(truth, cloud)
    print(f"scan vs truth: mean distance {scan_fit['points_to_model']['mean']:.5f} x diagonal "
          f"({DEMO_SCAN.noise} noise, {DEMO_SCAN.outliers:.1%} outliers)")
    result = reconstruct(cloud, debug_dir=paths["pictures"])
    write_mesh(soup_to_mesh(result.soup), paths["soup"])
    write_mesh(result.mesh, paths["model"])
    report = result.report()
    report["model_vs_truth"] = evaluate_against_reference(result.mesh, truth, samples=50_000)
    report["scan_vs_truth"] = scan_fit
    paths["report"].write_text(json.dumps(report, indent=2))
    for old in (paths["project"], Path(f"{paths['project']}-wal"), Path(f"{paths['project']}-shm")):
        old.unlink(missing_ok=True)     # the demo owns its folder: a rerun starts the project afresh
    Project.from_reconstruction(paths["project"], cloud, result, {}, source=paths["cloud"]).close()
    accuracy = report["model_vs_truth"]["model_to_reference"]
    closed = "watertight" if report["snapping"]["watertight"] else (
        f"{report['snapping']['boundary_edges']} boundary edges left open")
    print(f"reconstruction: {report['polygons']} polygons from {report['segments']} segments in "
          f"{report['seconds']['total']:.1f} s, {closed}; model to truth mean {accuracy['mean']:.5f}, "
          f"max {accuracy['max']:.4f} x diagonal")
    print("results:")
    for name, path in paths.items():
        print(f"  {name:8s} {path.resolve()}")
    print(f"edit the model: snapwright serve {paths['project']}")
    return paths

"""Benchmark: Snapwright side by side with the open-source peer PolyFit on the same clouds.

Clouds: a complete-coverage scan (all scanners, noise 0.005 x diagonal, default density,
optionally with holes and outliers) of every synthetic building type and seed, with its ground
truth; and every real airborne cloud in ``../shared/data/city3d`` (no truth: measured against
its own points). Each cloud is written once as a PLY with points and normals only (no labels or
truth attributes), and three programs reconstruct it, each in its own process and timed by wall
clock in the same run:

    snapwright     `snapwright reconstruct IN.ply -o OUT.obj --report report.json`
    polyfit        `polyfit_cli IN.ply OUT.obj`            (PolyFit as shipped in CGAL)
    polyfit+ground `polyfit_cli IN.ply OUT.obj --ground`   (plus a synthetic floor plane, as City3D)

Every model is then measured with snapwright.evaluate, all distances relative to the reference's
bounding-box diagonal: model-to-reference mean and max, reference-to-model mean (synthetic: the
truth mesh, Metro sampling both ways; real: reference-to-model is every cloud point's distance
to the model, model-to-reference the distance of model-surface samples to their nearest cloud
point), watertightness (boundary and non-manifold edges after welding), polygon count (faces of
the OBJ; truth: coplanar edge-connected faces merged, as in evaluate.faces.truth_regions),
seconds and success. A crash, time-out, empty or unreadable model is a failure of that program,
never of the harness. Figures go to bench/out/peer.json.

    .venv/bin/python bench/bench_peer.py [--types gable hip] [--seeds 3] [--holes 3 --outliers 0.01]
        [--skip-real] [--polyfit bench/out/polyfit-build/polyfit_cli] [--timeout 300] [--keep]

Build the peer first (see --polyfit): /work/shared/peers/polyfit/build.sh bench/out/polyfit-build
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.evaluate import evaluate_against_points, evaluate_against_reference, sample_surface
from snapwright.evaluate.faces import truth_regions
from snapwright.io import read_cloud, read_mesh, write_cloud
from snapwright.io.pointcloud import PointCloud
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "out"
DEFAULT_POLYFIT = OUT / "polyfit-build" / "polyfit_cli"
PEER_SOURCE = "/work/shared/peers/polyfit"
METHODS = ("snapwright", "polyfit", "polyfit+ground")
PEERS = ("polyfit+ground", "polyfit")   # the ratios divide Snapwright's figures by each of these
RATIOS = {"seconds": "time", "model_to_ref_mean": "mean model-to-reference",
          "ref_to_model_mean": "mean reference-to-model", "polygons": "polygon count"}


def shared_data() -> Path:
    """The team's real data: $SNAPWRIGHT_SHARED_DATA, else ../shared/data beside the checkout."""
    candidates = [os.environ.get("SNAPWRIGHT_SHARED_DATA", ""), ROOT.parent / "shared" / "data", "/work/shared/data"]
    return next((Path(c) for c in candidates if c and Path(c).is_dir()), Path("/nonexistent"))


def snapwright_command() -> Path:
    """The console script beside the running interpreter (.venv/bin/snapwright under `make`)."""
    script = Path(sys.executable).parent / "snapwright"
    return script if script.exists() else ROOT / ".venv" / "bin" / "snapwright"


# ---------------------------------------------------------------------------------------------
# clouds


def synthetic_clouds(types: list[str], seeds: int, holes: int, outliers: float, details: bool = True):
    """(name, cloud, truth) for every type and seed, scanned as in bench/accept_reconstruct.py."""
    for kind in types:
        for seed in range(seeds):
            truth = make_building(kind, seed, details=details)
            scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=holes,
                                                     outliers=outliers))
            yield f"{kind} s{seed}", scan, truth


def real_clouds():
    """(name, cloud, None) for every point-cloud file in city3d, in natural order (building_2 before _10)."""
    folder = shared_data() / "city3d"
    natural = lambda p: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.stem)]  # noqa: E731
    for path in sorted(folder.glob("*.ply"), key=natural):   # the footprint .obj is not a cloud
        yield path.stem, read_cloud(path), None


# ---------------------------------------------------------------------------------------------
# running the three programs


def run_program(command: list[str], timeout: float) -> dict:
    """Run one reconstruction; wall-clock seconds, exit status and the tail of its output."""
    start = time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"seconds": time.perf_counter() - start, "rc": None, "error": f"timed out after {timeout:g} s",
                "stdout": "", "stderr": ""}
    seconds = time.perf_counter() - start
    lines = (done.stderr.strip() or done.stdout.strip()).splitlines()
    return {"seconds": seconds, "rc": done.returncode, "stdout": done.stdout, "stderr": done.stderr,
            "error": None if done.returncode == 0 else (lines[-1] if lines else f"exit status {done.returncode}")}


def reconstruct_all(cloud_path: Path, folder: Path, polyfit: Path, timeout: float) -> dict:
    """Each method's output model path and run record (the tool's own JSON report kept as 'tool')."""
    runs = {}
    model = folder / "snapwright.obj"
    report = folder / "snapwright-report.json"
    run = run_program([str(snapwright_command()), "reconstruct", str(cloud_path), "-o", str(model),
                       "--report", str(report)], timeout)
    run["tool"] = json.loads(report.read_text()) if run["rc"] == 0 and report.exists() else None
    runs["snapwright"] = (model, run)
    for method, extra in (("polyfit", []), ("polyfit+ground", ["--ground"])):
        model = folder / f"{method.replace('+', '-')}.obj"
        run = run_program([str(polyfit), str(cloud_path), str(model), *extra], timeout)
        try:   # polyfit_cli prints one JSON line, also on failure ("ok": false, "error")
            run["tool"] = json.loads(run["stdout"].strip().splitlines()[-1])
        except (json.JSONDecodeError, IndexError):
            run["tool"] = None
        if run["tool"] and not run["tool"].get("ok", False) and run["tool"].get("error"):
            run["error"] = run["tool"]["error"]
        runs[method] = (model, run)
    return runs


# ---------------------------------------------------------------------------------------------
# measuring the models


def model_to_points(model, cloud: PointCloud, samples: int) -> dict:
    """Area samples of the model to their nearest cloud point, relative to the cloud's diagonal."""
    distances, _ = cKDTree(cloud.points).query(sample_surface(model, samples, seed=0))
    d = distances / cloud.diagonal
    return {"mean": float(d.mean()), "max": float(d.max())}


def measure(model_path: Path, run: dict, cloud: PointCloud, truth, samples: int) -> dict:
    """Figures of one model; success only for a readable model with at least one face of non-zero area."""
    row = {"ok": False, "seconds": run["seconds"], "error": run["error"], "tool_report": run.get("tool")}
    if run["error"] is None:
        try:
            model = read_mesh(model_path)
            if len(model.faces) == 0:
                raise SnapwrightError("the model has no faces", str(model_path))
            if truth is not None:
                m = evaluate_against_reference(model, truth, samples=samples)
                forward, backward = m["model_to_reference"], m["reference_to_model"]
            else:
                m = evaluate_against_points(model, cloud)
                forward, backward = model_to_points(model, cloud, samples), m["points_to_model"]
        except (SnapwrightError, OSError, ValueError) as exc:
            row["error"] = f"unusable model: {exc}"
        else:
            row.update(ok=True, model_to_ref_mean=forward["mean"], model_to_ref_max=forward["max"],
                       ref_to_model_mean=backward["mean"], ref_to_model_max=backward["max"],
                       polygons=m["polygons"], boundary_edges=m["boundary_edges"],
                       nonmanifold_edges=m["nonmanifold_edges"],
                       watertight=m["boundary_edges"] == 0 and m["nonmanifold_edges"] == 0)
    return row


# ---------------------------------------------------------------------------------------------
# printing and summarising


HEADER = (f"  {'method':15s} {'ok':>3s} {'seconds':>8s} {'m>ref mean':>10s} {'m>ref max':>9s} "
          f"{'ref>m mean':>10s} {'closed':>6s} {'bnd/nm edges':>12s} {'polygons':>8s}")


def print_cloud(entry: dict) -> None:
    truth = f", truth {entry['truth_polygons']} polygons" if entry["truth_polygons"] is not None else \
        " (real: reference = its points)"
    print(f"\n{entry['name']}: {entry['points']:,} points{truth}")
    print(HEADER)
    for method in METHODS:
        r = entry["results"][method]
        if r["ok"]:
            print(f"  {method:15s} {'yes':>3s} {r['seconds']:8.2f} {r['model_to_ref_mean']:10.5f} "
                  f"{r['model_to_ref_max']:9.4f} {r['ref_to_model_mean']:10.5f} "
                  f"{'yes' if r['watertight'] else 'no':>6s} "
                  f"{str(r['boundary_edges']) + '/' + str(r['nonmanifold_edges']):>12s} {r['polygons']:8d}")
        else:
            print(f"  {method:15s} {'no':>3s} {r['seconds']:8.2f}  {r['error']}"[:150])
    sys.stdout.flush()   # one cloud at a time, also when the output goes to a file


def geometric_mean(values: list[float]) -> float | None:
    values = [v for v in values if v > 0 and math.isfinite(v)]
    return math.exp(sum(map(math.log, values)) / len(values)) if values else None


def summarise(entries: list[dict]) -> dict:
    """Success rates of every method; Snapwright / peer ratios (geometric mean) where both succeeded."""
    def ratios(peer: str) -> dict:
        both = [e["results"] for e in entries if e["results"]["snapwright"]["ok"] and e["results"][peer]["ok"]]
        return {"clouds": len(both),
                **{key: geometric_mean([r["snapwright"][key] / r[peer][key] for r in both if r[peer][key] > 0])
                   for key in RATIOS}}

    return {"clouds": len(entries),
            "success": {m: sum(e["results"][m]["ok"] for e in entries) for m in METHODS},
            "watertight": {m: sum(e["results"][m].get("watertight", False) for e in entries) for m in METHODS},
            "snapwright_snapped": sum(bool((e["results"]["snapwright"]["tool_report"] or {}).get("snapped"))
                                      for e in entries),
            "ratios": {peer: ratios(peer) for peer in PEERS}}


def print_summary(title: str, s: dict) -> None:
    n = s["clouds"]
    if n == 0:
        return
    print(f"\n{title}: {n} clouds")
    for m in METHODS:
        print(f"  {m:15s} success {s['success'][m]:3d}/{n} ({s['success'][m] / n:4.0%}), "
              f"watertight {s['watertight'][m]:3d}/{n}")
    print(f"  Snapwright's report says snapped on {s['snapwright_snapped']}/{n}")
    print("  Snapwright / peer, geometric mean over the clouds both reconstructed:")
    print(f"    {'':26s} " + " ".join(f"{peer:>15s}" for peer in PEERS))
    print(f"    {'clouds':26s} " + " ".join(f"{s['ratios'][peer]['clouds']:15d}" for peer in PEERS))
    for key, name in RATIOS.items():
        cells = [s["ratios"][peer][key] for peer in PEERS]
        print(f"    {name:26s} " + " ".join(f"{'n/a' if v is None else f'{v:.3g}':>15s}" for v in cells))


# ---------------------------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--types", nargs="+", choices=sorted(BUILDING_TYPES), default=sorted(BUILDING_TYPES),
                        metavar="TYPE", help="synthetic building types (default: all)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 per type (default 3)")
    parser.add_argument("--holes", type=int, default=0, help="occlusion holes per synthetic scan (default 0)")
    parser.add_argument("--outliers", type=float, default=0.0, help="outlier fraction of synthetic scans (default 0)")
    parser.add_argument("--skip-real", action="store_true", help="leave out the real city3d clouds")
    parser.add_argument("--no-details", action="store_true", help="bare volumes: no windows, doors or openings")
    parser.add_argument("--polyfit", type=Path, default=DEFAULT_POLYFIT, help=f"polyfit_cli (default {DEFAULT_POLYFIT})")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per program and cloud (default 300)")
    parser.add_argument("--samples", type=int, default=100_000, help="surface samples per direction (default 100000)")
    parser.add_argument("--keep", action="store_true", help="keep the clouds and models (folder printed at the end)")
    args = parser.parse_args()

    if not (args.polyfit.is_file() and os.access(args.polyfit, os.X_OK)):
        print(f"bench_peer: no PolyFit at {args.polyfit}. Build it with\n"
              f"  apt-get install -y libcgal-dev libglpk-dev libeigen3-dev cmake g++\n"
              f"  {PEER_SOURCE}/build.sh {args.polyfit.parent}\n"
              f"or pass --polyfit PATH.", file=sys.stderr)
        sys.exit(2)
    if not snapwright_command().exists():
        print(f"bench_peer: no snapwright command at {snapwright_command()} (run `make setup`)", file=sys.stderr)
        sys.exit(2)

    OUT.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="peer-", dir=OUT))
    print(f"machine: {platform.machine()}, {platform.system()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; distances relative to the reference's diagonal")
    sources = list(synthetic_clouds(args.types, args.seeds, args.holes, args.outliers, not args.no_details))
    sources = [(n, c, t, "synthetic") for n, c, t in sources]
    if not args.skip_real:
        sources += [(n, c, t, "real") for n, c, t in real_clouds()]

    entries = []
    try:
        for index, (name, cloud, truth, kind) in enumerate(sources):
            folder = work / f"{index:03d}-{re.sub(r'[^A-Za-z0-9_.-]', '_', name)}"
            folder.mkdir()
            # the same input for every program: points and normals, nothing that could leak the truth
            cloud = PointCloud(cloud.points, cloud.normals)
            cloud_path = folder / "cloud.ply"
            write_cloud(cloud, cloud_path)
            runs = reconstruct_all(cloud_path, folder, args.polyfit, args.timeout)
            entry = {"name": name, "kind": kind, "points": len(cloud), "diagonal": cloud.diagonal,
                     "truth_polygons": len(truth_regions(truth)[0]) if truth is not None else None,
                     "truth_faces": len(truth.faces) if truth is not None else None,
                     "results": {m: measure(path, run, cloud, truth, args.samples) for m, (path, run) in runs.items()}}
            entries.append(entry)
            print_cloud(entry)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)

    summary = {kind: summarise([e for e in entries if e["kind"] == kind]) for kind in ("synthetic", "real")}
    print_summary(f"synthetic (noise 0.005, all scanners, holes {args.holes}, outliers {args.outliers:.0%})",
                  summary["synthetic"])
    print_summary("real (city3d, AHN3 airborne)", summary["real"])
    result = {"machine": {"arch": platform.machine(), "system": platform.system(), "cores": os.cpu_count(),
                          "python": platform.python_version()},
              "settings": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
              "methods": {"snapwright": "snapwright reconstruct IN.ply -o OUT.obj --report report.json",
                          "polyfit": "polyfit_cli IN.ply OUT.obj", "polyfit+ground": "polyfit_cli IN.ply OUT.obj --ground"},
              "summary": summary, "clouds": entries}
    (OUT / "peer.json").write_text(json.dumps(result, indent=1))
    print(f"\nfigures: {OUT / 'peer.json'}" + (f"; clouds and models kept in {work}" if args.keep else ""))


if __name__ == "__main__":
    main()

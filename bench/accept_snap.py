"""Issue 4's accuracy acceptance: the whole automatic reconstruction against ground truth.

For every building type and seed: a complete-coverage scan (all scanners) at noise 0.005 x
diagonal, of the bare volumes (``--details`` adds windows, doors and other openings; ``--holes 3
--outliers 0.01`` adds occlusion holes and outliers), reconstructed with default parameters and
measured against the truth: watertight by vertex indices (boundary / non-manifold edges), Metro
distances relative to the diagonal (model-to-truth mean and max, truth-to-model mean), polygon
count against the truth's (coplanar edge-connected truth faces count as one), openings (recessed
windows and doors modeled / found / the truth's), seconds. The widest gap the scan leaves at a
truth crease is given as a multiple of r_max (``snapwright.evaluate.gaps``); a model left open is
marked ``gap>r`` where every open edge lies at a crease gap wider than r_max (which the issue
allows to stay open), ``OPEN`` where some does not. ``floor`` is the largest offset error of a
face fitted by least squares with its true normal to its own true points
(``snapwright.evaluate.faces.offset_floor``, faces of at least 50 points): what a face-by-face fit
cannot beat, so a max near it is at the data's limit. ``mean floor`` is its counterpart for the
mean (``snapwright.evaluate.floors.mean_floor``): the area-weighted offset errors of those fits,
with the unscanned ground at the maximum-likelihood height of where its walls' points end. The
ground holds a fifth to a third of a low building's area, and its height is known only to about
sqrt(noise / (0.9 x wall points per unit of height)) (the Cramer-Rao bound, ``crb``): ``ground``
gives the model's ground height error and the best fit's, in units of that bound.
``--faces`` splits each run's mean by the truth region nearest each sample, beside the mean floor's
part of that region.

    .venv/bin/python bench/accept_snap.py [--seeds 3] [--details] [--holes 3 --outliers 0.01] [--faces]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from snapwright.evaluate import evaluate_against_reference, mean_by_reference_face
from snapwright.evaluate.faces import offset_floor, truth_regions
from snapwright.evaluate.floors import mean_floor
from snapwright.evaluate.gaps import crease_gaps
from snapwright.recon import reconstruct
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--details", action="store_true", help="windows, doors and other openings")
    parser.add_argument("--holes", type=int, default=0)
    parser.add_argument("--outliers", type=float, default=0.0)
    parser.add_argument("--types", nargs="*", default=sorted(BUILDING_TYPES))
    parser.add_argument("--faces", action="store_true", help="each run's mean split by truth region")
    args = parser.parse_args()
    print(f"{'type':10s} seed  closed  mean      max       t2m       polygons  openings  seconds  gap/r_max"
          "  floor (points)     mean floor  ground (model, best; / crb)")
    rows = []
    for kind in args.types:
        for seed in range(args.seeds):
            truth = make_building(kind, seed, details=args.details)
            scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=args.holes,
                                                     outliers=args.outliers))
            start = time.perf_counter()
            result = reconstruct(scan)
            seconds = time.perf_counter() - start
            measured = evaluate_against_reference(result.mesh, truth, samples=50_000)
            polygons, truth_polygons = len(set(result.mesh.objects)), len(truth_regions(truth)[0])
            closed = bool(result.snapping and result.snapping["watertight"])
            r_max = result.resolved.get("r_max", np.inf)
            gaps = crease_gaps(truth, scan, result.resolved["spacing"])
            floor, floor_points = offset_floor(truth, scan)
            mean_allowed = mean_floor(truth, scan)
            ground_errors = _ground_errors(result.snapping, mean_allowed)
            verdict = "" if closed else ("gap>r" if gaps.open_edges_explained(result.mesh, r_max) else "OPEN")
            row = (kind, seed, closed, measured["model_to_reference"]["mean"], measured["model_to_reference"]["max"],
                   measured["reference_to_model"]["mean"], polygons, truth_polygons, seconds, mean_allowed.mean,
                   ground_errors)
            rows.append(row)
            # modeled / found (recessed windows and doors, recon.recesses) against the truth's panes
            openings = result.report()["openings"] or {"found": 0, "modeled": 0}
            panes = sum(1 for name in set(truth.objects) if name.startswith(("window", "door")))
            print(f"{kind:10s} {seed:4d}  {'yes' if closed else 'NO ':6s}  {row[3]:.6f}  {row[4]:.6f}  {row[5]:.6f}"
                  f"  {polygons:3d}/{truth_polygons:<3d}   {openings['modeled']:2d}/{openings['found']:<2d}/{panes:<3d}"
                  f"  {seconds:6.2f}   {gaps.largest() / r_max:4.2f} {verdict:5s}  {floor:.6f} ({floor_points})"
                  f"  {mean_allowed.mean:.6f}   {_signed(ground_errors[0])} {_signed(ground_errors[1])}", flush=True)
            if args.faces:
                _print_regions(result.mesh, truth, mean_allowed)
    closed = [r for r in rows if r[2]]
    print(f"\nwatertight {len(closed)}/{len(rows)}; over all runs: mean {np.mean([r[3] for r in rows]):.6f}, "
          f"worst max {max(r[4] for r in rows):.6f}, truth-to-model mean {np.mean([r[5] for r in rows]):.6f}; "
          f"polygon count equal to the truth's in {sum(r[6] == r[7] for r in rows)}/{len(rows)}, "
          f"within 1.2 x in {sum(abs(r[6] - r[7]) <= 0.2 * r[7] for r in rows)}/{len(rows)}; "
          f"median {np.median([r[8] for r in rows]):.2f} s")
    ground = np.array([r[10] for r in rows], dtype=float)
    print(f"mean above 0.0001 in {sum(r[3] > 1e-4 for r in rows)}/{len(rows)}, mean floor above it in "
          f"{sum(r[9] > 1e-4 for r in rows)}/{len(rows)}; median mean / mean floor "
          f"{np.median([r[3] / r[9] for r in rows]):.2f}; ground error rms / crb: model "
          f"{np.sqrt(np.nanmean(ground[:, 0] ** 2)):.2f}, best fit {np.sqrt(np.nanmean(ground[:, 1] ** 2)):.2f}")


def _print_regions(model, truth, allowed) -> None:
    """The model's mean split by truth region (the samples of evaluate_against_reference), largest
    part first, beside the mean floor's part."""
    regions, region_of = truth_regions(truth)
    shares, parts = mean_by_reference_face(model, truth, samples=50_000)
    share = np.bincount(region_of, weights=shares, minlength=len(regions))
    part = np.bincount(region_of, weights=parts, minlength=len(regions))
    for r in np.argsort(-part):
        print(f"    region {r:3d} {truth.groups[regions[r].faces[0]]:8s} area {100 * share[r]:5.1f}%"
              f"  mean {part[r] / max(share[r], 1e-300):.6f} (part {part[r]:.6f})"
              f"  floor {allowed.offsets[r]:.6f} (part {allowed.shares[r] * allowed.offsets[r]:.6f})")


def _ground_errors(snapping: dict | None, allowed) -> tuple[float, float]:
    """(model, best fit) ground height errors in units of the Cramer-Rao bound (NaN without a
    ground, or with several: one height each)."""
    if len(allowed.grounds) != 1:
        return np.nan, np.nan
    [fit] = allowed.grounds
    model = (snapping or {}).get("ground_z")
    return (np.nan if model is None else (model - fit.height) / fit.bound), (fit.estimate - fit.height) / fit.bound


def _signed(value: float) -> str:
    return "   -  " if np.isnan(value) else f"{value:+6.2f}"


if __name__ == "__main__":
    main()

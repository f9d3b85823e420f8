"""Issue 3's acceptance check, face by face: how many truth faces meet each criterion.

For every building type and seed: a complete-coverage scan (all scanners) at noise 0.005 x
diagonal and the default density (optionally with holes and 1% outliers) is reconstructed, and
every truth face (coplanar edge-connected faces merged) holding at least 1% of the points is
checked: exactly one polygon; plane normal within 0.2 degrees; offset within 0.02% of the
diagonal; every true corner the scan saw within 1% of the diagonal of a polygon vertex (a
corner in an occlusion hole has no points around it: ``snapwright.evaluate.faces.seen_corners``;
how many were left out is printed); at most twice the true vertex count. Polygons made mostly
of outliers (which no truth face asks for) are counted too.

Beside each face's plane criteria, the least-squares plane of the face's own scan points (the
points the simulator put on it: an oracle segmentation) is checked too. Least squares is the
efficient estimator for isotropic Gaussian noise, so where the oracle misses 0.2 degrees, no
segmentation can be expected to meet it: that is the statistical floor of the criterion.

    .venv/bin/python bench/accept_reconstruct.py [--seeds 3] [--holes 3 --outliers 0.01] [--verbose]
                                                 [--types dormer ...]
"""

from __future__ import annotations

import argparse

import numpy as np

from snapwright.evaluate.faces import compare_faces, stray_polygons, truth_regions
from snapwright.recon import reconstruct
from snapwright.recon.planes import fit_plane
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan

CRITERIA = {
    "one polygon": lambda f: f.polygons == 1,
    "normal <= 0.2 deg": lambda f: f.normal_degrees <= 0.2,
    "offset <= 0.0002 D": lambda f: f.offset <= 0.0002,
    "corners <= 0.01 D": lambda f: f.corner_error <= 0.01,
    "vertices <= 2x": lambda f: f.vertices <= 2 * f.truth_vertices,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--holes", type=int, default=0)
    parser.add_argument("--outliers", type=float, default=0.0)
    parser.add_argument("--verbose", action="store_true", help="print every failing face and what it misses")
    parser.add_argument("--types", nargs="+", choices=sorted(BUILDING_TYPES), default=sorted(BUILDING_TYPES),
                        help="the building types to check (default: all)")
    args = parser.parse_args()
    passed = {name: 0 for name in CRITERIA}
    oracle = {"normal <= 0.2 deg": 0, "offset <= 0.0002 D": 0}
    faces = complete = unseen = stray = 0
    for kind in args.types:
        for seed in range(args.seeds):
            truth = make_building(kind, seed)
            scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=args.holes,
                                                     outliers=args.outliers))
            result = reconstruct(scan, snap=False)   # the soup is made before snapping
            strays = stray_polygons(result.soup, result.segments, scan)
            stray += len(strays)
            if args.verbose and strays:
                print(f"{kind:10s} seed {seed}: {len(strays)} polygon(s) mostly of outliers, areas "
                      + ", ".join(f"{p.area:.2f}" for p in strays))
            regions, region_of = truth_regions(truth)
            point_face = scan.attributes["face"]
            point_region = np.where(point_face >= 0, region_of[np.clip(point_face, 0, None)], -1)
            for face in compare_faces(result.soup, result.segments, scan, truth):
                normal_error, offset_error = _oracle(scan.points[point_region == face.region],
                                                     regions[face.region], truth.diagonal)
                oracle["normal <= 0.2 deg"] += normal_error <= 0.2
                oracle["offset <= 0.0002 D"] += offset_error <= 0.0002
                faces += 1
                unseen += face.unseen_corners
                ok = {name: test(face) for name, test in CRITERIA.items()}
                for name, good in ok.items():
                    passed[name] += good
                complete += all(ok.values())
                if args.verbose and not all(ok.values()):
                    missed = ", ".join(name for name, good in ok.items() if not good)
                    print(f"{kind:10s} seed {seed} region {face.region:3d} ({face.points} points) misses {missed}: "
                          f"{face.polygons} polygon(s), normal {face.normal_degrees:.3f} deg, offset "
                          f"{face.offset:.6f} D, worst corner {face.corner_error:.4f} D, "
                          f"{face.vertices} vertices of {face.truth_vertices} ({face.unseen_corners} corners unseen)")
    print(f"{faces} truth faces with >= 1% of the points ({len(args.types)} types x {args.seeds} seeds, "
          f"holes {args.holes}, outliers {args.outliers:.0%})")
    for name, count in passed.items():
        floor = f"   least squares on the face's own points: {oracle[name]:4d} ({oracle[name] / faces:.0%})" \
            if name in oracle else ""
        print(f"  {name:20s} {count:4d}  ({count / faces:.0%}){floor}")
    print(f"  {'all criteria':20s} {complete:4d}  ({complete / faces:.0%})")
    print(f"  true corners the scan did not see (not judged): {unseen}")
    print(f"  polygons mostly of outliers (or of no points): {stray}")


def _oracle(points: np.ndarray, region, diagonal: float) -> tuple[float, float]:
    """Normal error (degrees) and offset error (x diagonal) of the least-squares plane of ``points``."""
    normal, offset = fit_plane(points)
    cosine = min(abs(float(normal @ region.plane.normal)), 1.0)
    centre = region.plane.to_3d(np.asarray(region.shape.centroid.coords))[0]
    return float(np.degrees(np.arccos(cosine))), abs(float(normal @ centre) - offset) / diagonal


if __name__ == "__main__":
    main()

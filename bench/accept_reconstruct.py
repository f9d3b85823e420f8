"""Issue 3's acceptance check, face by face: how many truth faces meet each criterion.

For every building type and seed: a complete-coverage scan (all scanners) at noise 0.005 x
diagonal and the default density (optionally with holes and 1% outliers) is reconstructed, and
every truth face (coplanar edge-connected faces merged) holding at least 1% of the points is
checked: exactly one polygon; plane normal within 0.2 degrees; offset within 0.02% of the
diagonal; every true corner within 1% of the diagonal of a polygon vertex; at most twice the
true vertex count.

    .venv/bin/python bench/accept_reconstruct.py [--seeds 3] [--holes 3 --outliers 0.01] [--verbose]
"""

from __future__ import annotations

import argparse

from snapwright.evaluate.faces import compare_faces
from snapwright.recon import reconstruct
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
    parser.add_argument("--verbose", action="store_true", help="print every failing face")
    args = parser.parse_args()
    passed = {name: 0 for name in CRITERIA}
    faces = complete = 0
    for kind in sorted(BUILDING_TYPES):
        for seed in range(args.seeds):
            truth = make_building(kind, seed)
            scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=args.holes,
                                                     outliers=args.outliers))
            result = reconstruct(scan)
            for face in compare_faces(result.soup, result.segments, scan, truth):
                faces += 1
                ok = {name: test(face) for name, test in CRITERIA.items()}
                for name, good in ok.items():
                    passed[name] += good
                complete += all(ok.values())
                if args.verbose and not all(ok.values()):
                    print(f"{kind:10s} seed {seed} {face}")
    print(f"{faces} truth faces with >= 1% of the points ({len(BUILDING_TYPES)} types x {args.seeds} seeds, "
          f"holes {args.holes}, outliers {args.outliers:.0%})")
    for name, count in passed.items():
        print(f"  {name:20s} {count:4d}  ({count / faces:.0%})")
    print(f"  {'all criteria':20s} {complete:4d}  ({complete / faces:.0%})")


if __name__ == "__main__":
    main()

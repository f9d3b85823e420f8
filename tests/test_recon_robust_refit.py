"""The robust (LMedS) refit of a RANSAC shape never turns the plane off the shape's own face.

The chimney's opposite sides on the dormer house stand within the wide LMedS band of each other:
the robust refit once fitted a plane across both, 80 degrees off the side RANSAC had found.
"""

from __future__ import annotations

import numpy as np

from snapwright.recon.planes import fit_plane
from snapwright.recon.ransac import RansacSettings, segment_planes
from snapwright.summary import mean_spacing
from snapwright.synth import ScanSettings, make_building, simulate_scan


def test_no_segment_of_the_dormer_house_turns_off_its_face():
    # accept_snap's scan of the dormer house, seed 1, segmented with the pipeline's defaults
    truth = make_building("dormer", 1, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=1))
    settings = RansacSettings(0.01 * scan.diagonal, 5 * mean_spacing(scan.points), max(12, int(0.003 * len(scan))))
    labels, planes = segment_planes(scan.points, scan.normals, settings)
    face = scan.attributes["face"]
    for segment, (normal, _) in enumerate(planes):
        mine = face[labels == segment]
        main = np.bincount(mine[mine >= 0]).argmax()
        truth_normal, _ = fit_plane(scan.points[face == main])
        angle = np.degrees(np.arccos(min(abs(float(normal @ truth_normal)), 1.0)))
        assert angle < 3.0, f"segment {segment}: {angle:.1f} degrees off face {main}"

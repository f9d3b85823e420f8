"""PCA normals agree with the true surface normals of a synthetic scan."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright import SnapwrightError
from snapwright.recon import estimate_normals
from snapwright.synth import ScanSettings, make_building, simulate_scan


def test_normals_match_the_truth_on_a_noisy_scan():
    truth = make_building("hip", 2)
    scan = simulate_scan(truth, ScanSettings(density=150, noise=0.0005, scanners="ring", seed=1))
    estimated = estimate_normals(scan.points)
    cosine = np.einsum("ij,ij->i", estimated, scan.normals)
    angle = np.degrees(np.arccos(np.clip(np.abs(cosine), -1, 1)))
    assert np.median(angle) < 3            # PCA errs only near edges and small recesses
    assert np.mean(angle < 10) > 0.8
    assert np.mean(cosine < 0) < 0.01      # oriented outwards
    assert np.allclose(np.linalg.norm(estimated, axis=1), 1)


def test_too_few_points_or_absurd_k_is_refused():
    with pytest.raises(SnapwrightError, match="at least 16"):
        estimate_normals(np.zeros((5, 3)))
    with pytest.raises(SnapwrightError, match="between 3 and 1000"):
        estimate_normals(np.zeros((50, 3)), k=1)

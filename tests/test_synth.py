"""Synthetic buildings are closed, labelled and varied; scans behave as documented."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from snapwright.evaluate import point_to_mesh_distances, watertightness
from snapwright.labels import LABEL_CODE, UNLABELLED
from snapwright.synth import BUILDING_TYPES, ScanSettings, make_building, simulate_scan

EXPECTED_LABELS = {
    "gable": {"wall", "roof", "ground", "window", "door"},
    "hip": {"wall", "roof", "ground", "window", "door"},
    "setback": {"wall", "roof", "ground", "window", "door"},
    "l-shaped": {"wall", "roof", "ground", "window", "door"},
    "mono-pitch": {"wall", "roof", "ground", "window", "door"},
    "tower": {"wall", "roof", "ground", "window", "door"},
    "balconies": {"wall", "roof", "ground", "window", "door", "balcony"},
    "dormer": {"wall", "roof", "ground", "window", "door"},
}


def test_at_least_eight_types():
    assert set(BUILDING_TYPES) == set(EXPECTED_LABELS)


@pytest.mark.parametrize("kind", sorted(BUILDING_TYPES))
def test_every_type_is_a_closed_conforming_labelled_model(kind):
    sizes = set()
    for seed in range(4):
        truth = make_building(kind, seed)
        closed = watertightness(truth)
        assert closed.closed, (kind, seed, closed)
        assert closed.t_junctions == 0, (kind, seed)
        assert set(truth.groups) == EXPECTED_LABELS[kind], (kind, seed)
        sizes.add(tuple(np.round(truth.bounds[1] - truth.bounds[0], 3)))
        assert truth.bounds[0][2] == pytest.approx(0, abs=1e-6)  # standing on the ground
    assert len(sizes) == 4  # seeds give different dimensions


def test_type_specific_features():
    tower = make_building("tower", 1)
    assert Counter(tower.groups)["roof"] == 4
    roofs = Counter(make_building("dormer", 2).groups)["roof"]
    assert roofs > 4  # house, dormer and chimney roofs
    mono = make_building("mono-pitch", 0)
    ground = mono.faces[mono.groups.index("ground")]
    assert len(ground) >= 6  # chamfered, not a rectangle
    assert Counter(make_building("hip", 0).groups)["roof"] == 4


def test_same_seed_same_scan_and_different_seed_different_scan():
    truth = make_building("gable", 5)
    a = simulate_scan(truth, ScanSettings(density=50, noise=0.002, seed=1))
    b = simulate_scan(truth, ScanSettings(density=50, noise=0.002, seed=1))
    c = simulate_scan(truth, ScanSettings(density=50, noise=0.002, seed=2))
    np.testing.assert_array_equal(a.points, b.points)
    assert len(a) != len(c) or not np.array_equal(a.points, c.points)


def test_density_is_points_per_square_metre():
    truth = make_building("setback", 0)
    scan = simulate_scan(truth, ScanSettings(density=100, scanners="all"))
    triangles_area = sum(_face_area(truth, i) for i, g in enumerate(truth.groups) if g != "ground")
    assert len(scan) == pytest.approx(100 * triangles_area, rel=0.02)


def _face_area(mesh, index):
    from snapwright.geometry import newell_normal
    ring = mesh.vertices[mesh.faces[index]]
    normal = newell_normal(ring)
    return 0.5 * abs(np.sum(np.cross(ring, np.roll(ring, -1, axis=0)) @ normal))


def test_noise_is_a_fraction_of_the_diagonal():
    truth = make_building("hip", 0)
    scan = simulate_scan(truth, ScanSettings(density=60, noise=0.002, scanners="all"))
    distance = point_to_mesh_distances(scan.points, truth)
    # the distance to the surface of an isotropic Gaussian offset is |N(0, sigma)| near a face
    sigma = 0.002 * truth.diagonal
    assert np.median(distance) == pytest.approx(0.6745 * sigma, rel=0.1)
    clean = simulate_scan(truth, ScanSettings(density=60, scanners="all"))
    assert point_to_mesh_distances(clean.points, truth).max() < 1e-6


def test_street_scan_sees_no_flat_roof_and_leaves_shadows_behind_balconies():
    block = make_building("setback", 1)
    street = simulate_scan(block, ScanSettings(density=80, scanners="street"))
    everything = simulate_scan(block, ScanSettings(density=80, scanners="all"))
    roof = LABEL_CODE["roof"]
    assert (everything.attributes["label"] == roof).sum() > 1000
    assert (street.attributes["label"] == roof).sum() == 0
    # the back facade (+y) cannot be seen from the street in front
    back = block.bounds[1][1]
    assert np.sum(np.abs(street.points[:, 1] - back) < 1e-6) == 0

    flats = make_building("balconies", 2)
    street = simulate_scan(flats, ScanSettings(density=150, scanners="street"))
    full = simulate_scan(flats, ScanSettings(density=150, scanners="all"))

    slab_tops = []
    for face, group in zip(flats.faces, flats.groups):
        ring = flats.vertices[face]
        if group == "balcony" and np.ptp(ring[:, 2]) < 1e-9 and ring[0, 2] > 2 and np.ptp(ring[:, 1]) > 0.5:
            slab_tops.append((ring[:, 0].min(), ring[:, 0].max(), ring[0, 2]))
    assert len(slab_tops) >= 2

    def wall_just_above_slabs(scan):
        p, lab = scan.points, scan.attributes["label"]
        on_front_wall = (np.abs(p[:, 1]) < 1e-6) & (lab == LABEL_CODE["wall"])
        behind = np.zeros(len(p), dtype=bool)
        for x0, x1, top in slab_tops:
            behind |= (p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 2] > top) & (p[:, 2] < top + 0.8)
        return int(np.sum(on_front_wall & behind))

    assert wall_just_above_slabs(street) < 0.2 * wall_just_above_slabs(full)


def test_holes_and_outliers():
    truth = make_building("gable", 0)
    base = simulate_scan(truth, ScanSettings(density=80, scanners="ring", seed=3))
    holed = simulate_scan(truth, ScanSettings(density=80, scanners="ring", seed=3, holes=5))
    assert len(holed) < 0.97 * len(base)
    noisy = simulate_scan(truth, ScanSettings(density=80, scanners="ring", seed=3, outliers=0.05))
    outliers = noisy.attributes["label"] == UNLABELLED
    assert outliers.sum() == round(0.05 * len(base))
    assert (noisy.attributes["face"][outliers] == -1).all()


def test_aerial_scan_sees_roofs_but_not_the_walls_behind_them():
    truth = make_building("l-shaped", 0)
    aerial = simulate_scan(truth, ScanSettings(density=40, scanners="aerial"))
    labels = Counter(aerial.attributes["label"].tolist())
    assert labels[LABEL_CODE["roof"]] > labels[LABEL_CODE["wall"]]
    assert labels[LABEL_CODE["ground"]] == 0

"""Phase 1 keeps small faces that stand out of the noise and chance (issues 3 and 4: the dormer house).

A chimney's top or a dormer's cheek holds a hundred or two points, fewer than the default support of
0.3 % of the cloud; recon.small_faces looks at the unclaimed points again. Clutter of as many points
must still make no segment.
"""

from __future__ import annotations

import functools

import numpy as np

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.recon import reconstruct
from snapwright.recon.normals import estimate_normals
from snapwright.recon.planes import fit_plane
from snapwright.recon.ransac import RansacSettings, segment_planes
from snapwright.summary import mean_spacing
from snapwright.synth import ScanSettings, make_building, simulate_scan

NOISE = 0.04
SPACING = 0.06


def _patch(rng, origin, size):
    """Points at SPACING on a horizontal size[0] x size[1] rectangle at ``origin``, noisy in z."""
    count = int(size[0] * size[1] / SPACING ** 2)
    flat = rng.uniform(0, 1, (count, 2)) * size
    return origin + np.column_stack([flat, rng.normal(0, NOISE, count)])


def _scene(seed):
    """A 12 x 8 m roof, a 0.7 x 0.7 m face 2 m above it and, as far from both, a cube of clutter with
    as many points: (points, part) with part 0 roof, 1 face, 2 clutter."""
    rng = np.random.default_rng(seed)
    roof = _patch(rng, np.zeros(3), (12.0, 8.0))
    face = _patch(rng, np.array([2.0, 2.0, 2.0]), (0.7, 0.7))
    clutter = np.array([9.0, 5.0, 1.6]) + rng.uniform(0, 0.7, (len(face), 3))
    parts = [roof, face, clutter]
    return np.vstack(parts), np.repeat(np.arange(3), [len(p) for p in parts])


def _segment(points):
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    normals = estimate_normals(points, 16, scale=max(SPACING, 0.005 * diagonal))
    # the pipeline's defaults: epsilon 0.01 D, connectivity cell 5 spacings; the support 0.3 % of a
    # house's 100,000 points
    settings = RansacSettings(0.01 * diagonal, 5 * SPACING, 300)
    return settings, *segment_planes(points, normals, settings)


def test_compact_face_under_the_default_support_becomes_a_segment_and_clutter_does_not():
    for seed in range(3):
        points, part = _scene(seed)
        settings, labels, planes = _segment(points)
        face = part == 1
        assert 100 <= face.sum() < settings.min_points     # the main extraction cannot take it
        mine = labels[face]
        assert (mine >= 0).mean() > 0.8, f"seed {seed}"
        segment = np.bincount(mine[mine >= 0]).argmax()
        assert (mine == segment).mean() > 0.8 and np.all(part[labels == segment] == 1), f"seed {seed}"
        normal, offset = planes[segment]
        assert abs(normal[2]) > np.cos(np.radians(3)) and abs(abs(offset) - 2.0) < 3 * NOISE
        # no segment of clutter; at most a few of its points join the roof's or the face's
        assert np.mean(labels[part == 2] >= 0) < 0.05, f"seed {seed}"


def test_scattered_outliers_make_no_segment():
    rng = np.random.default_rng(7)
    points, part = _scene(0)
    scattered = rng.uniform(points.min(axis=0), points.max(axis=0) + [0, 0, 2], (int(0.01 * len(points)), 3))
    _, labels, planes = _segment(np.vstack([points, scattered]))
    labels = labels[:len(points)]
    # every segment is mostly roof or face: outliers join segments, they make none of their own
    assert len(planes) == len(np.unique(labels[labels >= 0]))
    assert np.sum(labels[part == 2] >= 0) < 0.05 * np.sum(part == 2)


def _tip_scene(seed, shape):
    """The 12 x 8 m roof and, 2 m above it, a vertical face of the noise's ~70 points, both with
    isotropic noise and their true normals (as the synthetic scans): a gable's tip 1.5 cells high
    and 3.7 wide (``triangle``, the dormer's back above the main ridge) or a strip 0.4 cells wide
    (``strip``, a reveal's width). (points, normals, part) with part 0 roof, 1 face."""
    rng = np.random.default_rng(seed)
    cell = 5 * SPACING
    roof_count = int(12 * 8 / SPACING ** 2)
    roof = np.column_stack([rng.uniform(0, 1, (roof_count, 2)) * (12, 8), np.zeros(roof_count)])
    if shape == "triangle":
        base, height = 1.1, 1.5 * cell
        count = int(base * height / 2 / SPACING ** 2)
        a, b = rng.uniform(0, 1, (2, count))
        fold = a + b > 1     # uniform on the parallelogram, folded onto the triangle
        a[fold], b[fold] = 1 - a[fold], 1 - b[fold]
        flat = np.outer(a, [base, 0]) + np.outer(b, [base / 2, height])
    else:
        width, length = 0.4 * cell, 2.0
        count = int(width * length / SPACING ** 2)
        flat = rng.uniform(0, 1, (count, 2)) * (length, width)
    face = np.column_stack([4 + flat[:, 0], np.full(count, 3.0), 2 + flat[:, 1]])
    points = np.vstack([roof, face]) + rng.normal(0, NOISE, (roof_count + count, 3))
    normals = np.repeat([[0, 0, 1.0], [0, -1.0, 0]], [roof_count, count], axis=0)
    return points, normals, np.repeat([0, 1], [roof_count, count])


def test_a_gable_tip_a_cell_high_becomes_a_segment_and_a_narrower_strip_does_not():
    """A triangle's variance across its height h is h^2 / 18, not a strip's h^2 / 12, and its ~70
    points never fill a 3 x 3 block of whole cells: the tip was refused (so was the dormer's back
    above the main ridge, seeds 4 and 6, and those houses stayed open). A strip of as many points
    under half a cell wide stays unclaimed."""
    for seed in range(3):
        for shape in ("triangle", "strip"):
            points, normals, part = _tip_scene(seed, shape)
            diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
            settings = RansacSettings(0.01 * diagonal, 5 * SPACING, 300)
            labels, planes = segment_planes(points, normals, settings)
            mine = labels[part == 1]
            assert 30 < len(mine) < settings.min_points
            if shape == "strip":
                assert np.all(mine < 0) and len(planes) == 1, f"seed {seed}: the strip made a segment"
                continue
            assert len(planes) == 2 and np.mean(mine == 1) > 0.9, f"seed {seed}: the tip made no segment"
            assert np.all(part[labels == 1] == 1)
            assert abs(planes[1][0][1]) > np.cos(np.radians(8))


@functools.lru_cache(maxsize=1)
def _dormer_segments():
    """accept_snap's scan of the dormer house, seed 1, segmented with the pipeline's defaults."""
    truth = make_building("dormer", 1, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=1))
    settings = RansacSettings(0.01 * scan.diagonal, 5 * mean_spacing(scan.points), max(12, int(0.003 * len(scan))))
    labels, planes = segment_planes(scan.points, scan.normals, settings)
    return scan, settings, labels, planes


def _degrees(normal, points):
    truth_normal, _ = fit_plane(points)
    return np.degrees(np.arccos(min(abs(float(normal @ truth_normal)), 1.0)))


def test_no_segment_of_the_dormer_house_turns_off_its_face():
    """The chimney's opposite sides stand within the wide LMedS band of each other: the robust refit
    once fitted a plane across both, 80 degrees off the side RANSAC had found."""
    scan, _, labels, planes = _dormer_segments()
    face = scan.attributes["face"]
    for segment, (normal, _) in enumerate(planes):
        mine = face[labels == segment]
        main = np.bincount(mine[mine >= 0]).argmax()
        angle = _degrees(normal, scan.points[face == main])
        assert angle < 3.0, f"segment {segment}: {angle:.1f} degrees off face {main}"


def test_every_face_of_the_dormer_house_gets_a_segment():
    """The dormer's cheeks, a chimney side and the chimney's top hold 100-300 points, under the
    default support of 345."""
    scan, settings, labels, planes = _dormer_segments()
    face = scan.attributes["face"]
    faces = [f for f in np.unique(face[face >= 0]) if np.sum(face == f) >= 100]
    assert min(np.sum(face == f) for f in faces) < settings.min_points
    for f in faces:
        mine = labels[face == f]
        assert (mine >= 0).mean() > 0.5, f"face {f} ({np.sum(face == f)} points) has no segment"
        segment = np.bincount(mine[mine >= 0]).argmax()
        angle = _degrees(planes[segment][0], scan.points[face == f])
        assert angle < 3.0, f"face {f}: {angle:.1f} degrees off"


def test_small_faces_on_balcony_plates_leave_the_house_closed():
    """The balconies house, seed 1 (accept_snap's scan): the pass finds faces on the slabs and
    parapets (their edges and tops), which have no thickness of their own; they are left out of the
    snapping with the plates, which come back as boxes (recon.protrusions), and the house closes with
    the truth's polygon count (open, 31/60, when they stayed in the soup)."""
    truth = make_building("balconies", 1, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=1))
    result = reconstruct(scan)
    sizes = np.bincount(result.segments[result.segments >= 0], minlength=len(result.planes))
    assert np.sum(sizes < result.resolved["min_points"]) >= 2     # the small faces are there
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    assert result.snapping["protrusions"]["modeled"] == 6
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])


def test_a_house_that_closes_without_its_small_faces_is_not_left_open_for_them():
    """The balconies block scanned without normals (PCA normals are unoriented, so no thin plate is
    found and nothing takes the slabs' small faces out of the snap; the 1-million-point benchmark's
    scan at 60k points): the slab faces, left open as pieces touching nothing, are dropped (by the
    closing, snap.close.drop_open_fragments, or else by snapping again without the small faces),
    and the model is closed with its openings (open, 8 polygons, when they stayed in)."""
    truth = make_building("balconies", 3)
    scan = simulate_scan(truth, ScanSettings(density=60, noise=0.002, scanners="all", seed=3, normals=False))
    result = reconstruct(scan)
    assert result.snapping.get("small_faces_dropped", 0) + result.snapping["fragments_dropped"] >= 1
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    assert result.snapping["openings"]["modeled"] >= 40

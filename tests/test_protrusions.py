"""Protrusions (recon.protrusions): thin plates told apart by their normals, boxes cut into the closed model."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.evaluate import evaluate_against_reference
from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.plates import thin_plates
from snapwright.recon.protrusions import _spread
from snapwright.synth import ScanSettings, simulate_scan
from snapwright.synth.parts import box
from snapwright.synth.surface import surface_mesh, union_pieces


def _faces(rng: np.random.Generator, count: int, gap: float, sigma: float, oriented: bool):
    """Points of two faces ``gap`` apart across z (or one face where gap is 0) with noise ``sigma``;
    their normals face out of each face, or either way at random where not ``oriented``."""
    flat = rng.uniform(0, 3, size=(count, 2))
    side = rng.integers(0, 2, count) * 2 - 1
    z = np.where(side > 0, gap / 2, -gap / 2)
    points = np.column_stack([flat, z]) + rng.normal(0, sigma, (count, 3))
    facing = side if oriented else rng.integers(0, 2, count) * 2 - 1
    return points, np.column_stack([np.zeros((count, 2)), facing]).astype(float)


def test_a_plate_thinner_than_the_noise_is_told_apart_by_its_normals():
    rng = np.random.default_rng(0)
    plane = Plane(np.array([0.0, 0.0, 1.0]), 0.0)
    # 0.1 m apart at a noise of 0.1 m: one unimodal spread of offsets (two faces part only beyond 2 sigma)
    plate, plate_normals = _faces(rng, 1500, 0.1, 0.1, oriented=True)
    # one face whose normals came unoriented: two groups, but at one offset
    flat, flat_normals = _faces(rng, 1500, 0.0, 0.1, oriented=False)
    points = np.concatenate([plate, flat + [10, 0, 0]])
    normals = np.concatenate([plate_normals, flat_normals])
    found = thin_plates([plane, plane], [np.arange(1500), np.arange(1500, 3000)], points, normals)
    assert list(found) == [0]
    assert thin_plates([plane], [np.arange(1500)], points, None) == {}


def test_the_width_of_an_even_spread_is_read_through_the_noise():
    rng = np.random.default_rng(1)
    values = rng.uniform(1.0, 3.0, 3000) + rng.normal(0, 0.15, 3000)
    low, high, precision = _spread(values, 0.15)
    assert abs(low - 1.0) < 0.05 and abs(high - 3.0) < 0.05
    # the outermost values stand a noise deviation or more beyond the ends; the spread does not
    assert values.min() < 1.0 - 0.3 and values.max() > 3.0 + 0.3
    assert 1 / np.sqrt(precision) < 0.05


@pytest.fixture(scope="module")
def slab_house():
    """A box house with a 0.1 m slab standing 1.5 m out of its front wall, thinner than 2 sigma
    of the scan's noise (0.0625 m), so one segment holds both its faces."""
    parts = [box(0, 8, 0, 6, 0, 6, "house"),
             box(2.5, 5.5, -1.5, 0, 2.9, 3.0, "slab", side="balcony", top="balcony", bottom="balcony")]
    truth = surface_mesh(union_pieces(parts), [])
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=3))
    return truth, scan, reconstruct(scan)


def test_a_thin_slab_becomes_a_box_in_the_closed_model(slab_house):
    truth, scan, result = slab_house
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    assert result.snapping["protrusions"] == {"plates": 1, "modeled": 1, "skipped": 0}
    measured = evaluate_against_reference(result.mesh, truth, samples=20_000)
    # the box's faces are where the slab's are (its edges within 0.02 m at a noise of 0.06 m),
    # the slab is in the model (without it its faces would be up to 1.5 m from the model)
    assert measured["model_to_reference"]["max"] < 0.003
    assert measured["reference_to_model"]["max"] < 0.005
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])
    slab = [o for o in set(result.mesh.objects) if o.startswith("protrusion_")]
    assert len(slab) == 5          # top, bottom, front and two sides; its back is the wall's hole

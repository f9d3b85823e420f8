"""Poisson blending on its own: pieces of one surface under different exposures and white balance
come out as the one surface at the pieces' mean level."""

from __future__ import annotations

import cv2
import numpy as np
from snapwright.texture import blend


def _pieces(height: int, width: int):
    """A smooth random surface (H, W, 3), a label per texel (three sources, a hole without one)
    and the RGB gain of each source."""
    rng = np.random.default_rng(7)
    surface = cv2.resize(rng.uniform(0.15, 0.85, (height // 8, width // 8, 3)).astype(np.float32), (width, height),
                         interpolation=cv2.INTER_CUBIC)
    surface = np.clip(surface, 0.05, 0.95)
    label = np.zeros((height, width), np.int32)
    label[:, width // 3:] = 1
    cv2.circle(label, (2 * width // 3, height // 2), height // 4, 2, thickness=-1)
    label[: height // 10, : width // 10] = -1
    gains = np.array([[0.7, 0.72, 0.68], [1.0, 1.0, 1.0], [1.3, 1.25, 1.35]], np.float32)
    return surface, label, gains


def test_exposure_steps_vanish_and_the_level_is_the_sources_mean():
    surface, label, gains = _pieces(600, 900)
    seen = label >= 0
    composite = np.where(seen[..., None], surface * gains[np.maximum(label, 0)], 0.0).astype(np.float32)
    log_image = blend.to_log(composite)
    edges = blend.boundary_edges(label)
    # each source sees both texels of a seam pair: its own log difference is the surface's
    truth_log = blend.to_log(surface).reshape(-1, 3)
    guidance = truth_log[edges.q] - truth_log[edges.p]
    out = blend.from_log(blend.poisson_blend(log_image, label, edges, guidance))
    level = np.exp(np.log(gains[label[seen]]).mean(axis=0))
    before = np.abs(composite[seen] - surface[seen] * level).mean() * 255
    after = np.abs(out[seen] - surface[seen] * level).mean() * 255
    steps = np.abs((out.reshape(-1, 3)[edges.q] - out.reshape(-1, 3)[edges.p])
                   - (surface.reshape(-1, 3)[edges.q] - surface.reshape(-1, 3)[edges.p]) * level).mean() * 255
    assert before > 20
    assert after < 0.5 and steps < 0.2, (after, steps)
    assert np.array_equal(out[~seen], composite[~seen])


def test_a_region_with_no_constraint_keeps_its_level():
    surface, label, gains = _pieces(120, 180)
    label[:] = 1
    composite = (surface * gains[1]).astype(np.float32)
    out = blend.from_log(blend.poisson_blend(blend.to_log(composite), label, blend.boundary_edges(label),
                                             np.zeros((0, 3), np.float32)))
    assert np.abs(out - composite).max() < 1e-5

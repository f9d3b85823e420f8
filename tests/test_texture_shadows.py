"""Shadow compensation (issue 11): photos with the model's own cast shadows under a known sun
per photo; the shadowed texels' error against the albedo with compensation on and off."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from snapwright.synth.photos import PhotoSettings
from snapwright.texture.blobs import decode_mask, decode_png
from snapwright.texture.grid import TexelGrid

EDGE = 2                      # texels
from tests.texture_network import texel_errors, texel_truth, truth_project

SETTINGS = PhotoSettings(photos=14, width=640, height=480, seed=1, exposure=0.3, sun_shadows=True)


def _shadowed_errors(made, project) -> tuple[np.ndarray, np.ndarray]:
    """Errors (8-bit levels, against albedo x the lit level) of the interior texels in a cast
    shadow of their source photo, and of the lit ones. Interior: at least EDGE texels inside the
    polygon; at a polygon's edge the photos mix the neighbouring face in, and the truth's shadow
    ray from within a centimetre of an edge grazes the neighbour (a dark line along every eave)."""
    shadowed, lit = [], []
    for pid in sorted(project.model.textures):
        record, (_, png, mask_bytes, _) = project.texture(pid)
        image, mask = decode_png(png), decode_mask(mask_bytes)
        texels = texel_truth(made, record, mask)
        inside = TexelGrid.of_record(record).inside(project.model.rings_3d(pid)).astype(np.uint8)
        interior = cv2.erode(inside, np.ones((2 * EDGE + 1, 2 * EDGE + 1), np.uint8)).ravel() > 0
        keep = (texels.faces >= 0) & interior[texels.flat]
        if not keep.any():
            continue
        faces = np.asarray(made.scene.truth_face)[texels.faces[keep]]
        errors = texel_errors(image, texels)[keep]
        dark = np.zeros(keep.sum(), bool)
        for shot in np.unique(texels.source[keep]).tolist():
            at = texels.source[keep] == shot
            light = made.lighting[shot]
            full = light.ambient + light.sun_strength * max(0.0, float(texels_normal(record) @ light.sun))
            dark[at] = made.irradiance_at(texels.points[keep][at], faces[at], shot) < full - 1e-3
        shadowed.append(errors[dark])
        lit.append(errors[~dark])
    return np.concatenate(shadowed), np.concatenate(lit)


def texels_normal(record: dict) -> np.ndarray:
    return -np.cross(record["u"], record["v"])


@pytest.fixture(scope="module")
def shadowed(tmp_path_factory):
    truth = truth_project(tmp_path_factory.mktemp("shadows"), "l-shaped", SETTINGS)
    project = truth.open()
    yield truth, project
    project.close()


def test_cast_shadows_fade_with_compensation(shadowed):
    truth, project = shadowed
    project.apply({"op": "texture_polygons", "texels_per_metre": 50})
    assert all(r["shadows"] for r in project.model.textures.values())
    on, on_lit = _shadowed_errors(truth.made, project)
    project.undo()
    project.apply({"op": "texture_polygons", "texels_per_metre": 50, "shadows": False})
    off, off_lit = _shadowed_errors(truth.made, project)
    print(f"{len(on)} shadowed interior texels: mean error {off.mean():.2f}/255 as photographed, {on.mean():.2f}/255 "
          f"compensated ({100 * (1 - on.mean() / off.mean()):.0f} % less); lit texels {off_lit.mean():.2f} "
          f"and {on_lit.mean():.2f}")
    assert len(on) > 10_000
    assert on.mean() <= 0.3 * off.mean()
    assert on_lit.mean() < 8.0

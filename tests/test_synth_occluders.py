"""Synthetic photo networks for texturing: occluders, cast sun shadows, exposure and white balance,
and the truth queries (albedo, irradiance, occlusion) a texturing test measures against."""

from __future__ import annotations

import json
from datetime import datetime

import numpy as np
import pytest

from snapwright.errors import SnapwrightError
from snapwright.geometry import triangulate_polygon
from snapwright.synth.occluders import building_footprint
from snapwright.synth.photos import PhotoSettings, seeded_sun, synthesize_network
from snapwright.synth.render import Lighting, camera_rays, render, solar_direction
from tests.command_line import snapwright

SETTINGS = PhotoSettings(photos=12, width=320, height=240, seed=3, occluders=6, sun_shadows=True,
                         exposure=0.3, white_balance=0.05)


@pytest.fixture(scope="module")
def made():
    return synthesize_network("gable", SETTINGS)


def _occluder_of(made) -> np.ndarray:
    """Per scene face the index of the occluder it belongs to (-1: none)."""
    owner = np.full(len(made.scene.rings), -1)
    for k, occluder in enumerate(made.occluders):
        owner[occluder.faces] = k
    return owner


def _pixel_points(shot, rendered) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) world points of every pixel centre from the render's depth, and a hit mask."""
    xy = camera_rays(shot.camera)
    rays = np.concatenate([xy, np.ones(xy.shape[:2] + (1,))], axis=2)
    hit = np.isfinite(rendered.depth)
    depth = np.where(hit, rendered.depth, 0.0)
    return shot.center + (rays * depth[..., None]) @ shot.R, hit


def _facade_samples(made, spacing: float = 0.12) -> tuple[np.ndarray, np.ndarray]:
    """Points about ``spacing`` apart on every vertical truth face: (N, 3) points, (N,) scene faces."""
    rng = np.random.default_rng(0)
    points, faces = [], []
    scene = made.scene
    for face, ring in enumerate(scene.rings):
        if scene.truth_face[face] < 0 or abs(scene.normals[face][2]) > 1e-6:
            continue
        for triangle in ring[triangulate_polygon(ring)]:
            area = np.linalg.norm(np.cross(triangle[1] - triangle[0], triangle[2] - triangle[0])) / 2
            a, b = rng.random((2, max(1, int(area / spacing ** 2))))
            flip = a + b > 1
            a, b = np.where(flip, 1 - a, a), np.where(flip, 1 - b, b)
            o, e1, e2 = triangle[0], triangle[1] - triangle[0], triangle[2] - triangle[0]
            points.append(o + a[:, None] * e1 + b[:, None] * e2)
            faces.append(np.full(len(a), face))
    return np.concatenate(points), np.concatenate(faces)


def test_occluders_stand_on_the_ground_clear_of_the_building_without_points(made):
    assert sorted({o.kind for o in made.occluders}) == ["car", "pole", "tree"] and len(made.occluders) == 6
    building = building_footprint(made.truth)
    scene = made.scene
    for occluder in made.occluders:
        rings = [scene.rings[f] for f in occluder.faces]
        assert abs(min(r[:, 2].min() for r in rings)) < 1e-9              # on the ground
        assert 0.2 < occluder.footprint().distance(building) < 4.0         # clear of a facade, near it
        assert all(scene.truth_face[f] == -1 and scene.labels[f] == "occluder" for f in occluder.faces)
    assert not any(scene.labels[f] == "occluder" for f in made.point_faces)    # no sparse points on them
    assert len(made.summary["occluders"]) == 6


def test_each_occluder_hides_part_of_a_facade_from_some_shots_only(made):
    scene = made.scene
    owner = _occluder_of(made)
    points, faces = _facade_samples(made)
    normals = np.asarray(scene.normals)[faces]
    hidden = np.zeros((len(made.occluders), len(points)), bool)   # hidden by occluder k in some shot
    shots_hiding = np.zeros(len(made.occluders), int)
    clear = np.zeros(len(points), int)                             # shots that see a point unoccluded
    for shot in made.network.shots.values():
        pixels, _ = shot.project(points)
        to_camera = shot.center - points
        facing = np.einsum("ij,ij->i", normals, to_camera) > 0.2 * np.linalg.norm(to_camera, axis=1)
        with np.errstate(invalid="ignore"):
            inside = facing & (pixels[:, 0] >= 0) & (pixels[:, 0] < 320) & (pixels[:, 1] >= 0) & (pixels[:, 1] < 240)
        at = np.flatnonzero(inside)
        directions = -to_camera[at] / np.linalg.norm(to_camera[at], axis=1, keepdims=True)
        first, _ = scene.cast(np.ascontiguousarray(np.broadcast_to(shot.center, directions.shape)), directions)
        blocker = np.where(first >= 0, owner[np.maximum(first, 0)], -1)
        seen = made.unoccluded(points[at], shot.id)
        assert not (seen & (blocker >= 0)).any()                 # the truth query agrees with the ray cast
        clear[at] += seen
        for k in np.unique(blocker[blocker >= 0]):
            hidden[k, at[blocker == k]] = True
            shots_hiding[k] += 1
    assert (shots_hiding >= 1).all() and (shots_hiding < len(made.network.shots)).all(), shots_hiding
    for k in range(len(made.occluders)):
        # what an occluder hides in one shot another shot sees: texturing can fill it in
        assert (clear[hidden[k]] >= 1).mean() > 0.8, (made.occluders[k].kind, (clear[hidden[k]] >= 1).mean())


def test_cast_shadows_darken_by_the_ambient_ratio(made):
    scene = made.scene
    checked = 0
    for shot_id in (1, 5, 6):
        shot, light = made.network.shots[shot_id], made.lighting[shot_id]
        shaded = render(scene, shot, light, antialias=False)
        unshaded = render(scene, shot, Lighting(sun=light.sun, exposure=light.exposure,
                                                white_balance=light.white_balance), antialias=False)
        assert np.array_equal(shaded.face, unshaded.face)
        face = shaded.face
        hit = face >= 0
        sun_term = np.zeros(face.shape)
        sun_term[hit] = np.maximum(np.asarray(scene.normals)[face[hit]] @ light.sun, 0)
        bright = (unshaded.image.min(axis=2) > 60) & hit & (sun_term > 0.2)
        ratio = shaded.image.astype(float).sum(axis=2) / np.maximum(unshaded.image.astype(float).sum(axis=2), 1)
        expected = light.ambient / (light.ambient + light.sun_strength * sun_term)
        dark = bright & (ratio < 0.98)
        assert np.abs(ratio[bright & ~dark] - 1).max() < 0.01                      # lit: untouched
        assert np.abs(ratio[dark] - expected[dark]).max() < 0.03                   # shadowed: the ratio
        points, _ = _pixel_points(shot, shaded)
        truth = np.asarray(scene.truth_face)[face[dark]]
        on_truth = truth >= 0
        lit = made.irradiance_at(points[dark][on_truth], truth[on_truth], shot_id)
        assert np.mean(np.abs(lit - light.ambient) < 1e-6) > 0.98                  # the truth query agrees
        checked += int(on_truth.sum())
    assert checked > 300, checked


def test_occluders_cast_shadows_on_the_sunlit_facades(made):
    scene = made.scene
    owner = _occluder_of(made)
    points, faces = _facade_samples(made, 0.2)
    sun = made.lighting[1].sun
    normals = np.asarray(scene.normals)[faces]
    lit = normals @ sun > 0
    start = points[lit] + 1e-3 * normals[lit]
    caster, _ = scene.cast(start, np.ascontiguousarray(np.broadcast_to(sun, start.shape)))
    by_occluder = np.bincount(owner[caster[caster >= 0]] + 1, minlength=len(made.occluders) + 1)[1:]
    assert by_occluder.sum() > 0.03 * lit.sum(), (by_occluder, lit.sum())      # a visible share of the wall
    shadowed = made.irradiance_at(points[lit], np.asarray(scene.truth_face)[faces[lit]], 1) <= made.lighting[1].ambient
    assert np.array_equal(shadowed, caster >= 0)


def test_albedo_lookup_is_the_rendered_colour_over_irradiance_and_gain(made):
    scene = made.scene
    pixel_errors, albedo_errors, light_levels = [], [], []
    for shot_id in (1, 5, 6):                          # all in shade; mostly lit; lit with cast shadows
        shot, light = made.network.shots[shot_id], made.lighting[shot_id]
        rendered = render(scene, shot, light, antialias=False)
        points, _ = _pixel_points(shot, rendered)
        face = rendered.face
        truth = np.where(face >= 0, np.asarray(scene.truth_face)[np.maximum(face, 0)], -1)
        materials = np.array([t.material for t in scene.textures])[np.asarray(scene.texture_of)[np.maximum(face, 0)]]
        smooth = (truth >= 0) & np.isin(materials, ["plaster", "reveal"])       # the pixel's mip level is moot
        albedo = made.albedo_at(points[smooth], truth[smooth])
        irradiance = made.irradiance_at(points[smooth], truth[smooth], shot_id)
        pixel_errors.append(np.abs(albedo * irradiance[:, None] * light.gain * 255 - rendered.image[smooth]).ravel())
        recovered = rendered.image[smooth] / 255.0 / (irradiance[:, None] * light.gain)
        albedo_errors.append(np.abs(recovered - albedo).ravel() * 255)
        light_levels.append(irradiance - light.ambient)
    light_levels = np.concatenate(light_levels)
    assert len(light_levels) > 20000
    assert (light_levels < 1e-6).mean() > 0.2 and (light_levels > 0.1).mean() > 0.2    # shadowed and lit
    pixel_errors, albedo_errors = np.concatenate(pixel_errors), np.concatenate(albedo_errors)
    # 8-bit rounding alone: half a level per pixel, (at most) 1.3 levels of albedo in the shade
    assert pixel_errors.mean() < 0.4 and np.percentile(pixel_errors, 99.5) < 1.0, np.percentile(pixel_errors, 99.5)
    assert albedo_errors.mean() < 0.8
    with pytest.raises(SnapwrightError, match="truth face 999999"):
        made.albedo_at(np.zeros((1, 3)), [999999])


def test_gains_sun_and_site_are_recorded_and_photos_do_not_saturate(made):
    lights = [made.lighting[k] for k in sorted(made.lighting)]
    exposures = np.array([light.exposure for light in lights])
    balance = np.array([light.white_balance for light in lights])
    assert exposures.max() / exposures.min() > 1.5                       # the +-30 % range is used
    assert np.abs(balance - 1).max() <= 0.05 and np.abs(balance - 1).max() > 0.03
    assert np.allclose([light.gain for light in lights], exposures[:, None] * balance)
    for shot_id in (1, 4):
        rendered = render(made.scene, made.network.shots[shot_id], made.lighting[shot_id])
        building = np.asarray(made.scene.truth_face)[np.maximum(rendered.face, 0)] >= 0
        assert (rendered.image[building & (rendered.face >= 0)] < 255).all()
    record = made.summary["lighting"]["IMG_0003.jpg"]
    assert 25 <= record["elevation_degrees"] <= 60 and abs(record["azimuth_degrees"] - 180) <= 60
    sun = solar_direction(datetime.fromisoformat(record["timestamp"]), record["latitude"], record["longitude"])
    assert np.allclose(sun, record["sun"], atol=1e-5) and np.allclose(sun, made.lighting[3].sun)
    assert np.allclose(record["gain"], made.lighting[3].gain, atol=1e-5)
    assert np.allclose(seeded_sun(3, 12)[0].direction, made.lighting[1].sun)
    assert not np.allclose(seeded_sun(4, 12)[0].direction, made.lighting[1].sun)     # a sun per seed


def test_cli_writes_occluders_sun_and_gains(tmp_path):
    out = tmp_path / "net"
    made = snapwright("synth", "hip", "--photos", "4", "-o", str(out), "--width", "160", "--height", "120",
                      "--occluders", "3", "--sun-shadows", "--exposure", "0.3", "--white-balance", "0.05")
    assert made.returncode == 0, made.stderr
    summary = json.loads((out / "synth.json").read_text())
    assert [o["kind"] for o in summary["occluders"]].count("tree") == 1 and len(summary["occluders"]) == 3
    first = summary["lighting"]["IMG_0001.jpg"]
    assert first["shadows"] and {"timestamp", "latitude", "longitude", "white_balance", "gain"} <= set(first)
    assert len(list((out / "images").iterdir())) == 4


@pytest.mark.parametrize("options, message", [
    ({"occluders": 99}, "--occluders: must be between 0 and 30"),
    ({"occluders": -1}, "--occluders: must be between 0 and 30"),
    ({"white_balance": 0.9}, "--white-balance: must be in [0, 0.5]"),
    ({"white_balance": float("nan")}, "--white-balance: must be in [0, 0.5]"),
    ({"exposure": 1.3}, "--exposure: must be in [0, 1)"),
])
def test_absurd_settings_are_refused_naming_the_option(options, message):
    with pytest.raises(SnapwrightError) as refused:
        PhotoSettings(photos=4, **options).check()
    assert message in str(refused.value)


def test_more_occluders_than_fit_are_refused():
    with pytest.raises(SnapwrightError, match="--occluders: only [0-9]+ of the 30 asked fit"):
        synthesize_network("tower", PhotoSettings(photos=4, width=64, height=48, occluders=30))


@pytest.mark.parametrize("args, message", [
    (["synth", "gable", "--photos", "4", "--white-balance", "0.9", "-o", "net"],
     "--white-balance: must be in [0, 0.5]"),
    (["synth", "gable", "--sun-shadows", "-o", "scan.ply"], "--sun-shadows: applies to photos only"),
])
def test_cli_refuses_bad_occluder_and_light_options(tmp_path, args, message):
    result = snapwright(*args, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr

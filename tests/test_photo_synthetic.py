"""Photo sketching on a synthetic photo network (issue 10, acceptance): edge snapping, single-shot
and three-shot 3D corners, suggestions across a facade of repeated windows, the guidance colours.

One network for the module: the photographer's 12 photos (640 x 480, OPENCV distortion) of the
gable house of ``snapwright synth gable``, seed 1: a brick front with a row of windows, plaster
gable ends where the sparse cloud has no points. Every photo is rendered once, undistorted, and its
LSD segments detected once.

The truth outline of a window is its opening in the wall plane: the outer ring of the reveal faces
of the truth OBJ (the pane sits back in the reveal), which is what a lift onto the wall's plane lands
on.

The suggestions across the facade's repeated windows lift each window sketch onto the facade's
plane (an existing polygon's, 6.4.3), not onto a plane facing the source shot: the front is seen
obliquely, and a camera-facing stand-in rotates and shrinks the projected edges in the neighbour
shots beyond what repositioning by a translation can make up for (measured 0 of 14 top suggestions
correct). On its plane the projection is exact up to the sketch, and the 2 px finishing snap keeps
the outline from being pulled onto the frame and glass lines inside it.

Not here: edge snapping of sketches with corners up to 10 px off onto these windows, against the
same truth (the opening): tests/test_photo_sketch_synthetic.py (50 % within 2 px, measured there).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.geometry import newell_normal
from snapwright.io.pointcloud import PointCloud
from snapwright.photo.guidance import guidance
from snapwright.photo.lines import detect_segments
from snapwright.photo.single_shot import prepare_segment_cloud, score_segments, single_shot_polygon
from snapwright.photo.sketch import prepare_segments
from snapwright.photo.triangulate import triangulate_polygon
from snapwright.photo.undistort import undistort_image, undistort_shot
from snapwright.recon import reconstruct
from snapwright.synth.photos import PhotoSettings, synthesize_network
from snapwright.synth.render import render

WIDTH, HEIGHT = 640, 480


class Views:
    """The network, its undistorted pinhole shots with their photos and segments, the windows'
    truth openings and the sparse cloud's segments."""

    def __init__(self):
        self.made = synthesize_network("gable", PhotoSettings(photos=12, width=WIDTH, height=HEIGHT, seed=1))
        truth = self.made.truth
        self.diagonal = float(np.linalg.norm(np.ptp(truth.vertices, axis=0)))
        self.shots, self.images, self.segments = {}, {}, {}
        for sid, shot in self.made.network.shots.items():
            rendered = render(self.made.scene, shot, self.made.lighting[sid])
            image, _ = undistort_image(shot, np.ascontiguousarray(rendered.image[:, :, ::-1]))
            self.shots[sid], self.images[sid] = undistort_shot(shot), image
            self.segments[sid] = prepare_segments(detect_segments(image))
        self.openings = {}
        for w, group in enumerate(truth.groups):
            if group == "window":
                ring = opening(truth, w)
                if ring is not None:
                    self.openings[w] = ring
        points = self.made.network.points
        found = reconstruct(PointCloud(points), snap=False)
        self.cloud = prepare_segment_cloud(points, found.segments, found.planes)
        self.planes = found.planes

    def sees(self, sid: int, ring: np.ndarray, margin: float = 5.0, facing: float = 0.5) -> bool:
        """Whether shot ``sid`` sees the whole opening ``ring``: in the frame, facing the wall within
        60 degrees, no corner hidden (rays to points 3 cm outside each corner, in the wall)."""
        shot = self.shots[sid]
        pixels, depth = shot.project(ring)
        if np.any(depth <= 0) or np.any(pixels < margin) or np.any(pixels > [WIDTH - margin, HEIGHT - margin]):
            return False
        normal, towards = newell_normal(ring), shot.center - ring.mean(axis=0)
        if normal @ towards < facing * np.linalg.norm(towards):
            return False
        centre = ring.mean(axis=0)
        outside = ring + 0.03 * (ring - centre) / np.linalg.norm(ring - centre, axis=1, keepdims=True)
        rays = outside - shot.center
        distance = np.linalg.norm(rays, axis=1)
        _, hit = self.made.scene.cast(np.repeat(shot.center[None], len(ring), axis=0), rays / distance[:, None])
        return bool(np.all(hit >= distance - 1e-3))

    def points_near(self, ring: np.ndarray, reach: float = 0.5, depth: float = 0.05) -> int:
        """Sparse points within ``depth`` metres of the opening's (wall) plane and inside the opening
        grown by ``reach`` metres."""
        normal = newell_normal(ring)
        points = self.made.network.points
        off = np.abs((points - ring[0]) @ normal)
        u = ring[1] - ring[0]
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        flat = np.column_stack([(points - ring[0]) @ u, (points - ring[0]) @ v])
        shape = shapely.Polygon(np.column_stack([(ring - ring[0]) @ u, (ring - ring[0]) @ v])).buffer(reach)
        return int(np.sum(shapely.contains_xy(shape, flat[:, 0], flat[:, 1]) & (off < depth)))


def opening(truth, pane: int) -> np.ndarray | None:
    """(4, 3) the opening of window face ``pane`` in its wall plane: the pane's corners moved along
    its normal to the outer ring of the reveal faces that share its edges."""
    face = truth.faces[pane]
    ring = truth.vertices[face]
    if len(ring) != 4:
        return None
    inner = {int(k) for k in face}
    outer = set()
    for i, other in enumerate(truth.faces):
        if i != pane and truth.groups[i] == "wall" and sum(int(k) in inner for k in other) >= 2:
            outer.update(int(k) for k in other if int(k) not in inner)
    if not outer:
        return None
    normal = newell_normal(ring)
    level = max(float(truth.vertices[k] @ normal) for k in outer)
    return ring + (level - float(ring.mean(axis=0) @ normal)) * normal


@pytest.fixture(scope="module")
def views() -> Views:
    return Views()


def _sightings(views: Views, window: int, facing: float = 0.5) -> list[int]:
    return [sid for sid in views.shots if views.sees(sid, views.openings[window], facing=facing)]


def _walls(views: Views, normal) -> tuple[np.ndarray, list[int]]:
    """(N, 3) the corners of the truth wall faces with ``normal`` at offset 0 or beyond (one facade),
    and the windows in it."""
    truth, normal = views.made.truth, np.asarray(normal, dtype=np.float64)
    faces = [i for i, g in enumerate(truth.groups) if g == "wall"
             and np.allclose(newell_normal(truth.vertices[truth.faces[i]]), normal, atol=1e-3)]
    level = max(float(truth.vertices[truth.faces[i]][0] @ normal) for i in faces)
    faces = [i for i in faces if abs(float(truth.vertices[truth.faces[i]][0] @ normal) - level) < 1e-2]
    windows = [w for w, ring in views.openings.items() if np.allclose(newell_normal(ring), normal, atol=1e-3)
               and abs(float(ring[0] @ normal) - level) < 1e-2]
    return np.concatenate([truth.vertices[truth.faces[i]] for i in faces]), windows


def _facing(views: Views, sid: int, points: np.ndarray, normal) -> float:
    """The cosine between the wall's outward ``normal`` and the direction to shot ``sid``."""
    towards = views.shots[sid].center - points.mean(axis=0)
    return float(np.asarray(normal) @ towards / np.linalg.norm(towards))


def _front_facade(views: Views):
    """The brick front (y = 0) sketched (its truth corners' projected outline) in the shot that
    faces it most squarely among those seeing it whole, lifted onto its best-scoring segment: (the
    shot, the single-shot polygon)."""
    corners, _ = _walls(views, [0.0, -1.0, 0.0])
    seeing = [sid for sid, shot in views.shots.items() if _facing(views, sid, corners, [0.0, -1.0, 0.0]) > 0
              and np.all(shot.project(corners)[1] > 0)
              and np.all((shot.project(corners)[0] > 0) & (shot.project(corners)[0] < [WIDTH, HEIGHT]))]
    assert seeing
    sid = max(seeing, key=lambda k: _facing(views, k, corners, [0.0, -1.0, 0.0]))
    shot = views.shots[sid]
    pixels, _ = shot.project(corners)
    outline = np.array(shapely.MultiPoint(pixels).convex_hull.exterior.coords)[:-1]
    return shot, single_shot_polygon(shot, outline, views.cloud)


def test_single_shot_corners_within_half_a_percent_of_the_diagonal(views):
    """The brick front (y = 0) sketched in one shot (its truth corners' projected outline) lands on
    the best-scoring segment `reconstruct` finds in the sparse points, which is the facade's plane:
    its corners within 0.5% of the building's diagonal. Each window of the front, in every shot that
    sees it whole, is then lifted onto that plane (the plane of an existing polygon, 6.4.3): the
    opening's corners, each moved by up to 2 px (the snapping target) in a random direction, within
    0.5% of the diagonal too. (The sparse points are exact, so the facade's plane is; the error is
    that of the pixels.)

    On its own, a window sketch scores best on the segment of its pane's points (10 cm behind the
    opening: the wall has a hole there, so the facade's segment has no points inside the window);
    lifted there, the opening's corners are off by more (printed, not required)."""
    corners, windows = _walls(views, [0.0, -1.0, 0.0])
    shot, facade = _front_facade(views)
    assert guidance(scores=facade.scores).colour == "green"
    wall_error = float(np.max(np.abs(facade.corners @ [0.0, -1.0, 0.0])))
    assert wall_error < 0.005 * views.diagonal
    worst, on_pane, count = 0.0, 0.0, 0
    rng = np.random.default_rng(5)
    for window in windows:
        ring = views.openings[window]
        for k in _sightings(views, window):
            pixels, _ = views.shots[k].project(ring)
            angle, radius = rng.uniform(0, 2 * np.pi, 4), 2.0 * np.sqrt(rng.uniform(0, 1, 4))
            pixels = pixels + radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
            lifted = single_shot_polygon(views.shots[k], pixels, plane=facade.plane)
            worst = max(worst, float(np.linalg.norm(lifted.corners - ring, axis=1).max()))
            alone = score_segments(views.shots[k], pixels, views.cloud)
            if alone.best is not None:
                own = single_shot_polygon(views.shots[k], pixels, views.cloud)
                on_pane = max(on_pane, float(np.linalg.norm(own.corners - ring, axis=1).max()))
            count += 1
    print(f"single shot: facade (shot {shot.name}) {wall_error:.4f} m off its plane; {count} window sightings, "
          f"worst corner {worst:.4f} m = {worst / views.diagonal:.3%} of the {views.diagonal:.2f} m diagonal; "
          f"window on its own best segment: worst {on_pane:.3f} m")
    assert count >= 3
    assert worst < 0.005 * views.diagonal


def test_suggestions_across_the_facades_repeated_windows(views):
    """Each window of the brick front, sketched (its opening's projected outline, the snapping
    target) in a shot that sees it whole, lifted onto the facade's plane (the plane of an existing
    polygon, found as in the single-shot test) and suggested in every other shot that sees it whole:
    the top suggestion is the window's outline there (every corner within 2 px of the projected
    truth opening) in at least 85% of these neighbour shots (the acceptance: 80%; measured 13 of 14,
    12 without the refinement on the photo), although the front has a row of identical windows
    (and their frames and glass edges a few pixels inside the outline)."""
    windows, tops = _front_suggestions(views, refine=True)
    errors = {pair: float(corners.max()) for pair, corners in tops.items()}
    correct = sum(error < 2.0 for error in errors.values())
    pairs = len(errors)
    misses = [f"window {w} shot {s} -> {t}: top {e:.1f} px off" for (w, s, t), e in errors.items() if e >= 2.0]
    print(f"suggestions: {len(windows)} front windows, top suggestion correct in {correct} of {pairs} "
          f"neighbour shots ({correct / max(pairs, 1):.0%}); " + "; ".join(misses))
    assert len(windows) >= 3 and pairs >= 10
    assert correct >= 0.85 * pairs, (correct, pairs, misses)


def _front_suggestions(views: Views, refine: bool) -> tuple[list[int], dict]:
    """The front's windows, and per (window, source shot, target shot) the corner errors (K,) of the
    top suggestion against the projected truth opening (inf without a suggestion)."""
    from snapwright.photo.suggest import provisional_corners, suggest_polygons

    _, facade = _front_facade(views)
    _, windows = _walls(views, [0.0, -1.0, 0.0])
    tops = {}
    for window in windows:
        ring = views.openings[window]
        seen = _sightings(views, window)
        for s in seen:
            source = views.shots[s]
            sketch, _ = source.project(ring)
            corners3d = provisional_corners(source, sketch, plane=facade.plane)
            for t in seen:
                if t == s:
                    continue
                target = views.shots[t]
                found = suggest_polygons(source, views.images[s], sketch, corners3d, target, views.images[t],
                                         views.segments[t], on_plane=True, refine=refine)
                assert all(found[i].score >= found[i + 1].score for i in range(len(found) - 1))
                expected, _ = target.project(ring)
                tops[window, s, t] = np.hypot(*(found[0].corners - expected).T) if found else np.full(len(ring), np.inf)
    return windows, tops


def test_suggestions_refined_on_the_photo_rank_and_fit_better(views):
    """The same suggestions with and without the refinement on the target photo (suggest.py, step
    7): refined, the top suggestion is right in at least as many neighbour shots, and the corners
    of the right ones lie closer to the truth (measured 12 -> 13 of 14, median corner error 0.41 ->
    0.34 px)."""
    _, plain = _front_suggestions(views, refine=False)
    _, refined = _front_suggestions(views, refine=True)

    def right(tops):
        return {pair: corners for pair, corners in tops.items() if corners.max() < 2.0}

    before, after = right(plain), right(refined)
    median_before = float(np.median(np.concatenate(list(before.values()))))
    median_after = float(np.median(np.concatenate(list(after.values()))))
    print(f"suggestions refined on the photo: top right in {len(before)} -> {len(after)} of {len(plain)}; "
          f"median corner error {median_before:.2f} -> {median_after:.2f} px")
    assert len(after) >= len(before)
    assert median_after < median_before


def test_three_shot_dlt_where_the_cloud_has_no_points(views):
    """The windows of a plaster gable end (x = 0), where the sparse cloud has no points on the wall
    and `reconstruct` no plane for it: each window's corners in three shots, each corner moved by up
    to 2 px (the snapping target) in a random direction. The DLT corners lie within 0.5% of the
    building's diagonal of the truth opening."""
    rng = np.random.default_rng(3)
    corners, windows = _walls(views, [-1.0, 0.0, 0.0])
    normal = np.array([-1.0, 0.0, 0.0])
    level = float(corners[0] @ normal)
    assert not any(abs(plane.normal @ normal) > np.cos(np.radians(5)) and abs(abs(plane.offset) - abs(level)) < 0.05
                   for plane in views.planes)
    checked, worst = 0, 0.0
    for window in windows:
        ring = views.openings[window]
        assert views.points_near(ring) == 0
        seen = _sightings(views, window, facing=0.3)
        if len(seen) < 3:
            continue
        # three sightings spread along the photographer's path: the first, middle and last by bearing
        order = sorted(seen, key=lambda k: np.arctan2(*(views.shots[k].center - ring.mean(axis=0))[:2]))
        shots = [views.shots[k] for k in (order[0], order[len(order) // 2], order[-1])]
        sketches = []
        for shot in shots:
            pixels, _ = shot.project(ring)
            angle, radius = rng.uniform(0, 2 * np.pi, 4), 2.0 * np.sqrt(rng.uniform(0, 1, 4))
            sketches.append(pixels + radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)]))
        result = triangulate_polygon(shots, sketches)
        worst = max(worst, float(np.linalg.norm(result.corners - ring, axis=1).max()))
        checked += 1
    print(f"three-shot DLT: {checked} gable windows, worst corner {worst:.4f} m = {worst / views.diagonal:.3%} "
          f"of the diagonal")
    assert checked >= 2
    assert worst < 0.005 * views.diagonal


def test_guidance_colours_on_the_network(views):
    """A window sketch with no segment passing the threshold is red in one shot, yellow in two and
    green in three; a facade sketch on its one significant segment is green (the latter is checked
    with the single-shot test)."""
    cases = 0
    for window, ring in views.openings.items():
        for k in _sightings(views, window):
            pixels, _ = views.shots[k].project(ring)
            scores = score_segments(views.shots[k], pixels, views.cloud)
            if scores.best is not None:
                continue
            assert guidance(scores=scores).colour == "red"
            assert guidance(shots=2, scores=scores).colour == "yellow"
            assert guidance(shots=3, scores=scores).colour == "green"
            cases += 1
    print(f"guidance: {cases} window sightings without an accepted segment")
    assert cases >= 1

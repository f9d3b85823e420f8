"""Texturing polygons from a network's photos: the steps of :mod:`snapwright.texture` in order.

1. per polygon: its texel grid, which shots see which texels (visibility against the model),
   the best shot per texel (or a given source mask, after brushing), cast shadows per photo's
   sun, and the texels each shot must give: its own texels, the texels across each seam that
   the neighbouring source needs for guidance, and the bands along its shadow edges;
2. per shot: its photo read once (the next one decoding meanwhile) and every polygon's texels
   sampled from it;
3. the sun-to-ambient light ratio from every polygon's shadow edges (:func:`_shadow_ratios`);
4. per polygon: shadowed samples compensated, the composite, Poisson blending across region
   boundaries (regions: a source shot, lit or in its shadow), unseen texels filled from the
   nearest seen one, 8-bit RGB.

Seam steps are measured before and after blending on the texel pairs whose sources differ: the
difference across the pair less what the sources say the surface does there (the mean of their
own differences), in 8-bit levels.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import ndimage

from snapwright.photo.network import Shot
from snapwright.photo.undistort import distort_pixels
from snapwright.texture import blend
from snapwright.texture.best_view import NO_SOURCE, BestView, ranked_sources
from snapwright.texture.grid import TexelGrid
from snapwright.texture.sample import load_photo, sample_texels
from snapwright.texture.shadows import EDGE, cast_shadow, edge_bands, grown, lit_to_shadowed
from snapwright.texture.visibility import Occluders, seen_by

Progress = Callable[[str, float], None]
BYTES_PER_TEXEL = 64        # what texturing holds per texel at its peak (masks, samples, blending)


@dataclass
class Surface:
    """A polygon to texture: id, 3D rings (outline, holes) and plane (unit normal, offset)."""

    polygon: int
    rings: list[np.ndarray]
    plane: tuple[np.ndarray, float]


@dataclass
class View:
    """A shot twice: ``pinhole`` (undistorted, for geometry) and ``photo`` (as taken, to sample)."""

    pinhole: Shot
    photo: Shot
    margin: float           # pixels of the pinhole frame that may fall outside the photo

    @staticmethod
    def of(pinhole: Shot, photo: Shot) -> "View":
        camera = photo.camera
        w, h = camera.width, camera.height
        border = np.concatenate([np.column_stack([np.linspace(0, w, 33), np.full(33, y)]) for y in (0, h)] +
                                [np.column_stack([np.full(33, x), np.linspace(0, h, 33)]) for x in (0, w)])
        shift = np.abs(distort_pixels(camera, border) - border).max() if camera.model not in ("PINHOLE",
                                                                                               "SIMPLE_PINHOLE") else 0
        return View(pinhole, photo, float(shift) + 1.5)


@dataclass
class TextureResult:
    grid: TexelGrid
    image: np.ndarray                  # (H, W, 3) uint8 RGB
    mask: np.ndarray                   # (H, W) int16 source shot per texel, -1: none
    sources: list[int]                 # shots that see the polygon, best first
    stats: dict = field(default_factory=dict)


@dataclass
class _Job:
    surface: Surface
    grid: TexelGrid
    inside: np.ndarray
    source: np.ndarray
    seen: dict[int, np.ndarray]                     # shot -> flat bool
    shadow: dict[int, np.ndarray]                   # shot -> flat bool (cast shadow of its sun)
    label: np.ndarray
    edges: blend.Edges
    needed: dict[int, np.ndarray] = field(default_factory=dict)      # shot -> sorted flat indices
    samples: dict[int, np.ndarray] = field(default_factory=dict)     # shot -> (len(needed), 3) float32


def estimated_bytes(grids: list[TexelGrid]) -> int:
    return BYTES_PER_TEXEL * sum(g.size for g in grids)


def texture_surfaces(surfaces: list[Surface], occluders: Occluders, views: dict[int, View],
                     texels_per_metre: float, *, suns: dict[int, np.ndarray] | None = None,
                     masks: dict[int, tuple[TexelGrid, np.ndarray]] | None = None,
                     progress: Progress | None = None) -> dict[int, TextureResult]:
    """Textures of ``surfaces`` (polygons no shot sees are left out). ``suns``: shot id -> unit
    vector towards its sun, for shadow compensation; ``masks``: polygon -> (grid, source mask)
    to keep instead of choosing the best shots (brushing)."""
    report = progress or (lambda stage, fraction: None)
    jobs = []
    for k, surface in enumerate(surfaces):
        report("visibility", 0.5 * k / max(1, len(surfaces)))
        given = (masks or {}).get(surface.polygon)
        grid = given[0] if given else TexelGrid.of_polygon(surface.rings, _plane(surface), texels_per_metre)
        job = _prepare(surface, grid, occluders, views, suns or {}, None if given is None else given[1])
        if job is not None:
            jobs.append(job)
    wanted = sorted({sid for job in jobs for sid in job.needed})
    with ThreadPoolExecutor(max_workers=1) as reader:      # the next photo decodes while this one is sampled
        coming = [reader.submit(load_photo, views[sid].photo) for sid in wanted[:1]]
        for k, sid in enumerate(wanted):
            report("sampling", 0.5 + 0.3 * k / max(1, len(wanted)))
            photo = coming.pop(0).result()
            if k + 1 < len(wanted):
                coming.append(reader.submit(load_photo, views[wanted[k + 1]].photo))
            for job in jobs:
                if sid in job.needed:
                    job.samples[sid] = sample_texels(photo, views[sid].photo, job.grid, job.needed[sid])
    k = _shadow_ratios(jobs, suns or {})
    results = {}
    for done, job in enumerate(jobs):
        report("blending", 0.8 + 0.2 * done / max(1, len(jobs)))
        results[job.surface.polygon] = _finish(job, suns or {}, k)
    report("done", 1.0)
    return results


def _plane(surface: Surface):
    from snapwright.model.plane import Plane

    return Plane(surface.plane[0], surface.plane[1])


def _prepare(surface: Surface, grid: TexelGrid, occluders: Occluders, views: dict[int, View],
             suns: dict[int, np.ndarray], given: np.ndarray | None) -> _Job | None:
    inside = grid.inside(surface.rings)
    best = BestView(grid, surface.plane, inside)
    seen: dict[int, np.ndarray] = {}
    for sid, view in sorted(views.items()):
        mask = seen_by(grid, surface.plane, view.pinhole, occluders, surface.polygon, view.margin)
        if mask is None:
            continue
        mask &= inside
        if mask.any():
            seen[sid] = mask.ravel()
            best.offer(view.pinhole, mask)
    if not seen:
        return None
    source = best.source.ravel()
    if given is not None:
        source = given.astype(np.int16).ravel().copy()
        for sid in np.unique(source[source >= 0]).tolist():
            lost = (source == sid) & ~(seen[sid] if sid in seen else False)
            source[lost] = NO_SOURCE
    shadows: dict[int, np.ndarray] = {}
    cast: dict[tuple, np.ndarray | None] = {}
    for sid in np.unique(source[source >= 0]).tolist():       # only a source's shadows matter
        if sid in suns:
            key = tuple(np.round(suns[sid], 6))
            if key not in cast:
                found = cast_shadow(grid, surface.plane, occluders, suns[sid], surface.polygon)
                cast[key] = None if found is None or not (found & inside).any() else (found & inside).ravel()
            if cast[key] is not None:
                shadows[sid] = cast[key]
    label = np.where(source >= 0, source.astype(np.int32) * 2, -1)
    for sid, shadow in shadows.items():
        label[(source == sid) & shadow] += 1
    label = label.reshape(grid.height, grid.width)
    edges = blend.boundary_edges(label)
    job = _Job(surface, grid, inside, source, seen, shadows, label, edges)
    needs = {sid: source == sid for sid in seen}
    a, b = source[edges.p], source[edges.q]
    across = a != b
    for sid in np.unique(np.r_[a[across], b[across]]).tolist():
        want = needs[sid]
        at_q = edges.q[across & (a == sid)]
        at_p = edges.p[across & (b == sid)]
        want[at_q[seen[sid][at_q]]] = True
        want[at_p[seen[sid][at_p]]] = True
    for sid, shadow in shadows.items():
        if (needs[sid] & shadow).any():
            lit_band, shadow_band = edge_bands(shadow.reshape(inside.shape), inside)
            needs[sid] |= (lit_band | shadow_band).ravel() & seen[sid]
    job.needed = {sid: np.flatnonzero(want) for sid, want in needs.items() if want.any()}
    return job


def _shadow_ratios(jobs: list[_Job], suns: dict[int, np.ndarray]) -> np.ndarray | None:
    """(C,) k of the light model the ratios follow: lit / shadowed = 1 + k max(0, n . s) for a
    plane with normal n under a photo's sun s (k: the sun's strength over the ambient light's,
    per channel, the same in every photo of one session). Each polygon's own ratio along its
    shadows' edges (see :mod:`snapwright.texture.shadows`) gives an estimate of k; the texel-
    weighted median of them is used everywhere. So a strip wholly in shadow, or a window pane
    whose frame lies in the shadow and whose glass in the light (either would fool its own
    medians), is compensated with what the large walls say."""
    estimates, weights = [], []
    for job in jobs:
        normal = job.surface.plane[0]
        for sid, shadow in job.shadow.items():
            facing = float(normal @ suns[sid]) if sid in suns else 0.0
            if sid not in job.needed or facing < 0.05:
                continue
            lit_band, shadow_band = edge_bands(shadow.reshape(job.inside.shape), job.inside)
            idx, values = job.needed[sid], job.samples[sid]
            lit, dark = values[lit_band.ravel()[idx]], values[shadow_band.ravel()[idx]]
            ratio = lit_to_shadowed(lit, dark)
            if ratio is not None:
                estimates.append((ratio - 1.0) / facing)
                weights.append(min(len(lit), len(dark)))
    if not estimates:
        return None
    estimates, weights = np.array(estimates), np.array(weights, np.float64)
    k = np.empty(estimates.shape[1], np.float32)
    for c in range(estimates.shape[1]):
        order = np.argsort(estimates[:, c])
        cumulative = np.cumsum(weights[order])
        k[c] = estimates[order[np.searchsorted(cumulative, 0.5 * cumulative[-1])], c]
    return k


def _finish(job: _Job, suns: dict[int, np.ndarray], k: np.ndarray | None) -> TextureResult:
    grid, source = job.grid, job.source
    h, w = grid.height, grid.width
    ratios = {}
    for sid, shadow in job.shadow.items():
        if sid in job.needed and k is not None:
            ratio = (1.0 + k * max(0.0, float(job.surface.plane[0] @ suns[sid]))).astype(np.float32)
            ratios[sid] = ratio
            job.samples[sid][shadow[job.needed[sid]]] *= ratio   # in place: every later use wants it

    def value(sid: int, at: np.ndarray) -> np.ndarray:
        idx = job.needed[sid]
        return job.samples[sid][np.searchsorted(idx, at)]

    composite = np.zeros((h * w, 3), np.float32)
    for sid in job.needed:
        own = np.flatnonzero(source == sid)
        if len(own):
            composite[own] = value(sid, own)
    edges = job.edges
    guidance, linear, counted = _guidance(job, value)
    log_image = blend.to_log(composite).reshape(h, w, 3)
    blended = blend.from_log(blend.poisson_blend(log_image, job.label, edges, guidance,
                                                 flat_zone=_shadow_edges(job, ratios))).reshape(-1, 3)
    seam = (source[edges.p] != source[edges.q]) & counted
    stats = {"texels": int(job.inside.sum()), "unseen": int((job.inside.ravel() & (source < 0)).sum()),
             "seam_pairs": int(seam.sum()),
             "seam_step_before": _step(composite, edges, linear, seam),
             "seam_step_after": _step(blended, edges, linear, seam),
             "shadow_ratios": {str(s): r.round(4).tolist() for s, r in ratios.items()}}
    image = _filled(blended.reshape(h, w, 3), job.label >= 0)
    seen_counts = {sid: int(mask.sum()) for sid, mask in job.seen.items()}
    return TextureResult(grid, np.clip(np.round(image * 255), 0, 255).astype(np.uint8), source.reshape(h, w),
                         ranked_sources(source, seen_counts), stats)


def _shadow_edges(job: _Job, ratios: dict) -> np.ndarray | None:
    """(H, W) bool texels within EDGE of a compensated shadow's edge in their own source: the
    photos blur the edge over them, so their differences are not guidance."""
    if not ratios:
        return None
    shape = job.inside.shape
    zone = np.zeros(shape, bool)
    for sid in ratios:
        shadow = job.shadow[sid].reshape(shape)
        near = grown(shadow, EDGE) & grown(~shadow & job.inside, EDGE)
        zone |= near & (job.source == sid).reshape(shape)
    return zone


def _guidance(job: _Job, value) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per boundary edge: the log guidance (E, 3), the same in linear levels, and whether any
    source gave one (else zero: the step is left to the solve)."""
    edges, source = job.edges, job.source
    count = len(edges.p)
    total_log = np.zeros((count, 3), np.float64)
    total_linear = np.zeros((count, 3), np.float64)
    votes = np.zeros(count, np.int64)
    for side in (edges.p, edges.q):
        for sid in np.unique(source[side]).tolist():
            mine = source[side] == sid
            if side is edges.q:
                mine &= source[edges.p] != sid           # an edge inside one source votes once
            p, q = edges.p[mine], edges.q[mine]
            ok = job.seen[sid][p] & job.seen[sid][q]
            if sid in job.shadow:
                ok &= job.shadow[sid][p] == job.shadow[sid][q]
            at = np.flatnonzero(mine)[ok]
            if not len(at):
                continue
            a, b = value(sid, edges.p[at]), value(sid, edges.q[at])
            total_log[at] += blend.to_log(b) - blend.to_log(a)
            total_linear[at] += b - a
            votes[at] += 1
    counted = votes > 0
    scale = 1.0 / np.maximum(votes, 1)[:, None]
    return (total_log * scale).astype(np.float32), (total_linear * scale).astype(np.float32), counted


def _step(image: np.ndarray, edges: blend.Edges, linear: np.ndarray, chosen: np.ndarray) -> float | None:
    """Mean absolute step (8-bit levels) over the chosen pairs and channels."""
    if not chosen.any():
        return None
    difference = image[edges.q[chosen]] - image[edges.p[chosen]] - linear[chosen]
    return float(np.abs(difference).mean() * 255)


def _filled(image: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Texels not known (no source, or outside the polygon) take the nearest known texel's colour,
    so filtering and mip-mapping at the polygon's edges read the polygon's own colours."""
    if known.all() or not known.any():
        return image
    nearest = ndimage.distance_transform_edt(~known, return_distances=False, return_indices=True)
    return image[nearest[0], nearest[1]]

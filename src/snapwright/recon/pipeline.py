"""Automatic reconstruction: point cloud -> planar segments -> coarse polygon soup -> snapped, closed model.

Phase 1 (this module and its neighbours in ``recon``) makes the soup; phase 2 (:mod:`snapwright.snap`)
closes it.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Callable

import numpy as np
import shapely
from scipy.spatial import cKDTree
from shapely.geometry.polygon import orient
from threadpoolctl import threadpool_limits

from snapwright.errors import SnapwrightError
from snapwright.summary import mean_spacing
from snapwright.io.pointcloud import PointCloud
from snapwright.io.mesh import PolygonMesh
from snapwright.model import PlanarPolygon, Plane, soup_to_mesh
from snapwright.recon.boundary import alpha_components
from snapwright.recon.edges import refine_edges
from snapwright.recon.neighbour_corners import NeighbourLines
from snapwright.recon.normals import estimate_normals
from snapwright.recon.panes import recessed_panes
from snapwright.recon.planes import claimed_noise
from snapwright.recon.regularize import regularize_planes
from snapwright.recon.ransac import RansacSettings, segment_planes
from snapwright.recon.straighten import StraightenSettings, straighten_ring
from snapwright.recon.plates import thin_plates
from snapwright.recon.protrusions import model_protrusions, plate_pieces
from snapwright.recon.recesses import model_openings
from snapwright.recon.small_faces import faces_in_openings
from snapwright.snap import SnapSettings, Weights, model_polygons, snap_polygons
from snapwright.snap.lod1 import lod1_block


@dataclass(frozen=True)
class ReconstructParams:
    """Every parameter of phase 1; None means the default relative to the cloud.

    s is the mean nearest-neighbour spacing, D the bounding-box diagonal, N the point count.
    """

    normal_neighbours: int = 16
    normal_scale: float | None = None       # voxel of the PCA neighbourhoods; default max(s, 0.005 D)
    epsilon: float | None = None            # RANSAC inlier distance; default 0.01 D
    normal_threshold: float = 0.9           # RANSAC: |cos| of normal deviation (about 25 degrees)
    cluster_epsilon: float | None = None    # RANSAC connectivity cell; default 5 s
    min_points: int | None = None           # smallest segment; default max(12, 0.003 N) (recon.small_faces: fewer)
    alpha_factor: float = 3.0               # alpha = alpha_factor x in-plane mean spacing of the segment
    d_max: float | None = None              # straightening feature size; default max(0.03 D, 4 s)
    sigma_degrees: float = 20.0
    lam: float = 0.1
    mu: float = 0.1
    seed: int = 0
    r_max: float | None = None              # snapping: largest gap closed; default max(0.04 D, 5 s)
    lambda_snap: float = 1.0
    lambda_ref: float = 0.5
    lambda_perp: float = 0.01
    lambda_cur: float = 0.1
    ground_z: float | None = None           # height of the ground face; default where the walls' points end
    snap: bool = True                       # False: stop at the polygon soup
    open_ground: bool = False               # True: leave the unscanned bottom open
    openings: bool = True                   # False: leave recessed windows and doors (recon.recesses) and
                                            # protrusions (recon.protrusions: thin plates stay in the soup) out
    regularize: bool = True                 # False: every segment keeps its own fit (recon.regularize)

    HELP = {
        "normal_neighbours": "neighbours for PCA normals (used when the cloud has none)",
        "normal_scale": "voxel size of the cloud the PCA neighbourhoods are taken from "
                        "(default max(spacing, 0.005 x diagonal))",
        "epsilon": "RANSAC: largest point-to-plane distance of an inlier (default 0.01 x diagonal)",
        "normal_threshold": "RANSAC: smallest |cos| between point normal and plane normal",
        "cluster_epsilon": "RANSAC: cell size of the connectivity bitmap (default 5 x spacing)",
        "min_points": "fewest points of a segment or polygon (default max(12, 0.3%% of the points)); "
                      "smaller faces are kept where their points stand out of the noise and of chance",
        "alpha_factor": "alpha-shape radius as a multiple of the segment's in-plane point spacing",
        "d_max": "straightening: diameter of smooth regions, the smallest feature kept "
                 "(default max(0.03 x diagonal, 4 x spacing); per outline at most a third of its width, "
                 "not below 4 x spacing)",
        "sigma_degrees": "straightening: width of the normal-similarity weight (degrees)",
        "lam": "straightening: weight keeping normals near their PCA start (lambda)",
        "mu": "straightening: weight keeping vertices near their start (mu)",
        "seed": "random seed (RANSAC, LMedS): the same seed gives the same result",
        "r_max": "snapping: the largest gap between polygons that is closed (default max(0.04 x diagonal, 5 x spacing): sparse outlines stand a few spacings apart)",
        "lambda_snap": "snapping: weight of matched elements' distances",
        "lambda_ref": "snapping: weight keeping polygons on their fitted planes",
        "lambda_perp": "snapping: weight pulling near-right angles (within 20 degrees) to 90 degrees",
        "lambda_cur": "snapping: weight keeping each step small",
        "ground_z": "height of the ground face that closes the bottom (default: where the walls' points end)",
    }

    def check(self) -> None:
        for name in ("normal_scale", "epsilon", "cluster_epsilon", "d_max", "r_max"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise SnapwrightError(f"must be a positive length, got {value}", f"--{name.replace('_', '-')}")
        checks = {"normal_neighbours": 3 <= self.normal_neighbours <= 1000,
                  "normal_threshold": 0 < self.normal_threshold < 1,
                  "alpha_factor": 0.5 <= self.alpha_factor <= 100,
                  "sigma_degrees": 0 < self.sigma_degrees <= 180,
                  "lam": self.lam > 0, "mu": self.mu > 0,
                  "lambda_snap": 0 < self.lambda_snap < 1e6, "lambda_ref": 0 <= self.lambda_ref < 1e6,
                  "lambda_perp": 0 <= self.lambda_perp < 1e6, "lambda_cur": 0 < self.lambda_cur < 1e6,
                  "ground_z": self.ground_z is None or bool(np.isfinite(self.ground_z)),
                  "min_points": self.min_points is None or self.min_points >= 3}
        for name, ok in checks.items():
            if not ok:
                raise SnapwrightError(f"value {getattr(self, name)} is out of range", f"--{name.replace('_', '-')}")


@dataclass
class Reconstruction:
    """The model (``mesh``, snapped and closed unless snapping was off) and how it was made."""

    polygons: list[PlanarPolygon]             # the model's polygons (the soup when not snapped)
    soup: list[PlanarPolygon]                 # phase 1's coarse polygons (with snap=False recessed panes' too)
    mesh: PolygonMesh                         # what is written: welded and closed when snapped
    segments: np.ndarray                      # (N,) segment per point, -1 unclaimed
    planes: list[Plane]                       # one per segment
    seconds: dict[str, float] = field(default_factory=dict)
    resolved: dict[str, float] = field(default_factory=dict)   # the parameter values used
    snapping: dict | None = None              # the snapping report; None when not snapped

    def report(self) -> dict:
        return {"points": int(len(self.segments)), "segments": len(self.planes),
                "unclaimed": int(np.sum(self.segments < 0)), "soup_polygons": len(self.soup),
                "polygons": len(self.polygons), "faces": len(self.mesh.faces),
                "vertices": int(len(self.mesh.vertices)), "snapped": self.snapping is not None,
                "snapping": self.snapping, "openings": (self.snapping or {}).get("openings"),
                "seconds": self.seconds, "parameters": self.resolved}


def reconstruct(cloud: PointCloud, debug_dir: str | os.PathLike | None = None,
                progress: Callable[[str, float], None] | None = None, **params) -> Reconstruction:
    """The model of ``cloud``; ``params`` are :class:`ReconstructParams` fields.

    With ``debug_dir``, pictures of every stage are written there (see :mod:`snapwright.recon.debug`).
    ``progress(stage, fraction)`` is called as the work advances (fraction 0..1).
    """
    with one_blas_thread():
        return _reconstruct(cloud, debug_dir, progress, **params)


@contextmanager
def one_blas_thread():
    """BLAS on one thread while a reconstruction runs, the caller's setting given back after.

    Its products are skinny ((N, 3) by (3, k)), so a second BLAS thread gains little, and on a busy
    machine each call waits for it to get a core: under load, the phase 1 of eight houses took twice
    as long with two threads, with identical results. (Where OpenBLAS's setting is global and two
    server jobs overlap, the one leaving last may leave BLAS on one thread: a slower matrix product
    elsewhere in the server, never a different result.)
    """
    with threadpool_limits(1, user_api="blas"):
        yield


def _reconstruct(cloud: PointCloud, debug_dir, progress, **params) -> Reconstruction:
    report = progress or (lambda stage, fraction: None)
    unknown = set(params) - {f.name for f in fields(ReconstructParams)}
    if unknown:
        raise SnapwrightError(f"unknown parameter(s) {', '.join(sorted(unknown))}", "reconstruct")
    settings = ReconstructParams(**params)
    settings.check()
    if len(cloud) < 3 or cloud.diagonal <= 0:
        raise SnapwrightError("needs at least 3 distinct points", "cloud")
    seconds: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        seconds[stage] = seconds.get(stage, 0.0) + now - clock   # a stage may come back (pictures)
        clock = now

    points = cloud.points
    report("normals", 0.0)
    tree = cKDTree(points)   # one tree for the spacing and RANSAC's neighbourhoods
    diagonal, spacing = cloud.diagonal, mean_spacing(points, tree=tree)
    normals = cloud.normals
    if normals is None:
        normals = estimate_normals(points, min(settings.normal_neighbours, len(points)),
                                   scale=settings.normal_scale or max(spacing, 0.005 * diagonal))
    lap("normals")
    report("planar segments", 0.1)

    resolved = {"diagonal": diagonal, "spacing": spacing,
                "epsilon": settings.epsilon or 0.01 * diagonal,
                "cluster_epsilon": settings.cluster_epsilon or 5 * spacing,
                "min_points": settings.min_points or max(12, int(0.003 * len(points))),
                "d_max": settings.d_max or max(0.03 * diagonal, FEATURE_SPACINGS * spacing)}
    labels, fitted = segment_planes(points, normals, RansacSettings(
        resolved["epsilon"], resolved["cluster_epsilon"], int(resolved["min_points"]),
        settings.normal_threshold, seed=settings.seed), tree=tree)
    lap("segmentation")

    centre = points.mean(axis=0)
    # each segment's points in index order, from one sort rather than a scan per segment
    order = np.argsort(labels, kind="stable")
    members = np.split(order, np.searchsorted(labels[order], np.arange(len(fitted) + 1)))[1:-1]
    planes = [Plane(*_outward(normal, offset, normals[index], points[index], centre))
              for index, (normal, offset) in zip(members, fitted)]
    if settings.regularize:
        # small faces take the building's relations their normals allow; the snap starts from and
        # is held near these planes
        planes = regularize_planes(planes, members, points).planes
        lap("regularization")

    # the noise of the claimed points and how far behind its wall an opening's pane may lie
    noise = _noise(points, labels, planes)
    band = resolved["epsilon"] + 3 * noise
    # panes within their walls' bands (recon.panes) become segments of their own once the walls'
    # planes are regularized (a pane is parallel to its wall): in phase 1's soup only, since the
    # snap sees walls whole and the openings stage models their panes in the closed model (finding
    # them for the soup too cost a snapped house a third of its time, 0.5 s of 1.5)
    panes = recessed_panes(planes, members, labels, points, normals, noise, band, int(resolved["min_points"]),
                           spacing) if settings.openings and not settings.snap else []
    segments = labels.copy()
    for k, pane in enumerate(panes):
        segments[pane.members] = len(planes) + k
    every = planes + [pane.plane for pane in panes]
    own = [index[segments[index] == k] for k, index in enumerate(members)] + [pane.members for pane in panes]
    lap("panes")

    straighten = StraightenSettings(resolved["d_max"], settings.sigma_degrees, settings.lam, settings.mu)
    soup: list[PlanarPolygon] = []        # phase 1's: every segment outlined from its own points
    boundary_seconds = 0.0
    pictures = _debug_folder(debug_dir)
    drawings = []
    if pictures:
        from snapwright.recon import debug   # matplotlib only when pictures are asked for
    polygonize = PolygonizeSettings(straighten, int(resolved["min_points"]), settings.alpha_factor, spacing)
    # edges along other segments from their planes (recon.neighbour_corners), as the editor finds
    # them when it outlines a segment again
    lines = NeighbourLines(segments, every, tree, resolved["cluster_epsilon"], resolved["d_max"])
    for segment, (plane, index) in enumerate(zip(every, own)):
        report("polygons", 0.4 + 0.2 * segment / max(len(every), 1))
        made, flat, components, seconds_spent = segment_polygons(plane, points[index], segment, polygonize, lines)
        boundary_seconds += seconds_spent
        soup += made
        if pictures:
            drawings.append((segment, flat, [shape for shape, _ in components],
                             [ring for p in made for ring in (p.exterior, *p.holes)]))
    seconds["boundaries"] = boundary_seconds
    lap("straightening")
    seconds["straightening"] -= boundary_seconds
    if pictures:
        for segment, flat, boundaries, rings in drawings:
            debug.draw_polygons(segment, flat, boundaries, rings, pictures / "polygons" / f"segment_{segment:03d}.png")
        debug.draw_segments(cloud, segments, pictures / "segments.png")
        lap("debug pictures")
    model, mesh, snapping = soup, soup_to_mesh(soup), None
    if settings.snap and soup:   # snapped runs have no panes: every wall is whole
        report("snapping", 0.6)
        resolved["r_max"] = settings.r_max or max(0.04 * diagonal, 5 * spacing)

        def snapped_soup(soup: list[PlanarPolygon]):
            return snap_polygons(
                soup, SnapSettings(resolved["r_max"], diagonal / LENGTH_UNITS_PER_DIAGONAL,
                                   Weights(settings.lambda_snap, settings.lambda_ref, settings.lambda_perp,
                                           settings.lambda_cur)),
                open_ground=settings.open_ground, ground_z=settings.ground_z, points=points,
                point_segments=labels, noise=noise)

        # thin plates (balcony slabs, parapets) have no thickness as polygons: the building is
        # closed without them and they come back as blocks (recon.protrusions)
        plates = thin_plates(planes, members, points, normals) if settings.openings else {}
        # the small faces on them (a slab's edge, a parapet's top: recon.small_faces) go with them:
        # the boxes stand for those faces, and their points stay spare for the plates too small
        # for a segment (recon.protrusions)
        small = {k for k, index in enumerate(members) if len(index) < int(resolved["min_points"])}
        on_plates = _on_plates(plates, small, members, labels, points, tree, resolved["cluster_epsilon"])
        # a recessed window's reveals, seen through its wall, are the openings stage's to model
        reveals = faces_in_openings(small, planes, members, points, normals, noise, band,
                                    resolved["cluster_epsilon"], normal_threshold=settings.normal_threshold
                                    ) if settings.openings and small else set()
        left_out = plates.keys() | on_plates | reveals
        snapped = snapped_soup([p for p in soup if p.segment not in left_out])
        if plates and not _closes(snapped):
            plates, snapped = {}, snapped_soup([p for p in soup if p.segment not in reveals])   # as before
        if small and not snapped.report["watertight"]:
            # the small faces are phase 1's second look (recon.small_faces): a building that closes
            # without them is not left open for them (balconies scanned without oriented normals,
            # where no plate takes their slab edges out of the snap)
            without = snapped_soup([p for p in soup if p.segment not in plates and p.segment not in small])
            if without.report["watertight"]:
                snapped = without
                snapped.report["small_faces_dropped"] = len(small)
        model, mesh, snapping = snapped.polygons, snapped.mesh, snapped.report
        snapping["reveals_left_to_openings"] = len(reveals)
        lap("snapping")
        if settings.openings and snapping["watertight"] and snapping["closure"] == "snapped":
            # recessed windows and doors: within the RANSAC band their panes were the walls' points
            report("openings", 0.9)
            opened = model_openings(mesh, snapped.soup, points, normals, noise, band=band, rim=spacing)
            if opened.modeled:
                mesh, model = opened.mesh, model_polygons(opened.mesh, snapped.soup)
                snapping["faces"] = len(mesh.faces)
            snapping["openings"] = opened.report()
            if plates:
                # faces of blocks and walls within 3 sigma are one plane
                protruded = model_protrusions(mesh, plate_pieces(soup, plates, points, 3 * noise), points,
                                              normals, noise, reach=3 * noise,
                                              spare=np.flatnonzero((labels < 0) | np.isin(labels, list(on_plates))))
                if protruded.modeled:
                    mesh, model = protruded.mesh, model_polygons(protruded.mesh, snapped.soup)
                    snapping["faces"] = len(mesh.faces)
                snapping["protrusions"] = protruded.report()
            lap("openings")
    elif settings.snap:
        block = lod1_block(points, resolved["d_max"], settings.ground_z)
        if block is not None:
            mesh = block
            snapping = {"lod1": True, "closure": "lod1", "watertight": True, "faces": len(block.faces),
                        "boundary_edges": 0, "nonmanifold_edges": 0}
        lap("snapping")
    if pictures and mesh.faces:
        debug.draw_model(mesh, pictures / "model.png")
        lap("debug pictures")
    seconds["total"] = sum(seconds.values())
    return Reconstruction(model, soup, mesh, segments, every, seconds, resolved, snapping)


# The energy's distances are measured in this fraction of the diagonal, so that its balance with
# the dimensionless orthogonality terms does not depend on the cloud's unit; 30 makes the unit
# about a metre for a typical house, the scale the thesis's weights were chosen at.
LENGTH_UNITS_PER_DIAGONAL = 30
FEATURE_SPACINGS = 4  # the smallest feature (d_max) spans at least this many point spacings


def _closes(snapped) -> bool:
    """Did the snap close the building by itself (not by a 2.5D or LoD1 fallback)?"""
    return bool(snapped.report["watertight"] and snapped.report["closure"] == "snapped")


def _noise(points: np.ndarray, labels: np.ndarray, planes: list[Plane]) -> float:
    """Robust scale (1.4826 x median absolute distance) of the claimed points off their planes."""
    return claimed_noise(points, labels, np.array([p.normal for p in planes]).reshape(-1, 3),
                         np.array([p.offset for p in planes]))


def _on_plates(plates: dict[int, np.ndarray], small: set[int], members: list[np.ndarray], labels: np.ndarray,
               points: np.ndarray, tree: cKDTree, reach: float) -> set[int]:
    """The ``small`` segments (under min_points: recon.small_faces) with a point within ``reach``
    of a thin plate's points."""
    found = set()
    for segment in small if plates else ():
        if segment not in plates:
            near = np.concatenate(tree.query_ball_point(points[members[segment]], reach)).astype(np.int64)
            if np.isin(labels[near], list(plates)).any():
                found.add(segment)
    return found


def _thin_2d(flat: np.ndarray, cell: float) -> np.ndarray:
    """Indices of one point per grid cell: the outline at alpha scale needs no more."""
    key = np.floor((flat - flat.min(axis=0)) / cell).astype(np.int64)
    _, first = np.unique(key[:, 0] * (key[:, 1].max() + 1) + key[:, 1], return_index=True)
    return np.sort(first)


def _outward(normal: np.ndarray, offset: float, point_normals: np.ndarray, members: np.ndarray,
             centre: np.ndarray) -> tuple[np.ndarray, float]:
    """The plane with its normal turned outwards.

    The points' normals decide when nine in ten of them agree. Otherwise (normals that came with
    the file unoriented, as in many airborne sets) the building's shape does: sloped and flat
    faces look up, since a face seen from below is rare in scans and none is seen from the air;
    walls look away from the cloud's centre.
    """
    votes = np.sign(point_normals @ normal)
    if abs(votes.mean()) >= 0.8:
        flip = votes.mean() < 0
    elif abs(normal[2]) > 0.2:
        flip = normal[2] < 0
    else:
        flip = (members.mean(axis=0) - centre)[:2] @ normal[:2] < 0
    return (-normal, -offset) if flip else (normal, offset)


def _debug_folder(debug_dir) -> Path | None:
    if debug_dir is None:
        return None
    folder = Path(debug_dir)
    try:
        (folder / "polygons").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SnapwrightError(f"cannot create the folder ({exc.strerror})", folder) from None
    return folder


@dataclass(frozen=True)
class PolygonizeSettings:
    straighten: StraightenSettings
    min_points: int          # fewest points of a polygon
    alpha_factor: float      # alpha = this x the in-plane mean spacing
    spacing: float = 0.0     # the cloud's mean spacing: no ring's d_max goes below FEATURE_SPACINGS of it


def segment_polygons(plane: Plane, points: np.ndarray, segment: int, settings: PolygonizeSettings,
                     lines: NeighbourLines | None = None) -> tuple[list[PlanarPolygon], np.ndarray, list, float]:
    """The straightened polygons of one segment's (N, 3) points on ``plane``, their outlines
    taken from the neighbouring planes where ``lines`` bound them (recon.neighbour_corners).

    Also returns the thinned 2D points and alpha-shape components (for pictures) and the
    seconds the boundaries took.
    """
    start = time.perf_counter()
    raw = plane.to_2d(points)
    # outline detail below an eighth of the smallest feature never reaches a polygon
    kept = _thin_2d(raw, settings.straighten.d_max / 8)
    flat = raw[kept]
    # a segment under min_points passed ransac's small-face test as one face: its polygon is
    # the component that holds most of its points
    least = settings.min_points if len(raw) >= settings.min_points else len(raw) // 2
    components = alpha_components(flat, settings.alpha_factor,
                                  max(3, int(least * len(kept) / max(len(raw), 1))))
    seconds = time.perf_counter() - start
    made, scales = [], []
    for shape, _ in components:
        own = _within(settings, _width(shape.exterior))
        polygon = _straightened(orient(shape, 1.0), plane, segment, settings, own, raw)
        if polygon is not None:
            made.append(polygon)
            scales.append(own.d_max)
    if lines is not None:
        # each exterior judged against the lines at the scale it was straightened at: a chimney's
        # side, straightened at a few spacings, keeps no corner cut off by more than that allows
        made = [lines.refit(polygon, [shape for shape, _ in components], raw, d_max)
                for polygon, d_max in zip(made, scales)]
    return made, flat, components, seconds


RING_FEATURES = 3   # a ring's width spans at least this many of its smallest features


def _width(ring) -> float:
    """The short side of the ring's minimum rotated rectangle."""
    box = np.asarray(shapely.Polygon(ring).minimum_rotated_rectangle.exterior.coords)
    return float(np.linalg.norm(np.diff(box[:3], axis=0), axis=1).min())


def _within(settings: PolygonizeSettings, width: float) -> StraightenSettings:
    """The straightening of a ring ``width`` wide: its feature size bounded by the ring's own size.

    d_max is the smallest feature kept (thesis 5.4.2: no larger, or sharp features are smoothed
    away); a ring only a few d_max wide (a chimney's side, a dormer's cheek) has edges of about
    d_max, which the corner detection (5.4.3) cannot tell from rounded corners. The bound stops
    where d_max's default does, at a few point spacings: below, a smooth region holds too few
    points for its line (on sparse airborne roofs the outlines turned ragged).
    """
    d_max = settings.straighten.d_max
    bound = max(width / RING_FEATURES, FEATURE_SPACINGS * settings.spacing)
    return replace(settings.straighten, d_max=min(d_max, bound))


def _straightened(shape, plane: Plane, segment: int, settings: PolygonizeSettings, own: StraightenSettings,
                  raw: np.ndarray) -> PlanarPolygon | None:
    """The polygon of one alpha component, its exterior straightened with ``own`` (see _within)."""
    exterior = straighten_ring(np.asarray(shape.exterior.coords), own)
    if exterior is None:
        return None
    refined = refine_edges(exterior, raw, own.d_max)
    if shapely.Polygon(refined).is_valid:
        exterior = refined
    outline = shapely.Polygon(exterior)
    holes, taken = [], []
    for interior in shape.interiors:
        width = _width(interior)
        if width < settings.straighten.d_max:
            continue   # narrower than the smallest feature: a sampling gap, not an opening
        hole = straighten_ring(np.asarray(interior.coords)[::-1], _within(settings, width))
        if hole is None:
            continue
        ring = shapely.Polygon(hole)
        # straightening each ring on its own may move a hole onto the outline or another hole
        if outline.contains(ring) and not any(ring.intersects(other) for other in taken):
            holes.append(hole[::-1])
            taken.append(ring)
    return PlanarPolygon(plane, exterior, holes, segment)

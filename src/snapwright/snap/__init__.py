"""O-Snap: pull a polygon soup together into a closed model (thesis section 5.5).

:func:`snap_polygons` runs the whole automatic phase 2: adjacency search, pruning and
optimization alternating until the soup stops changing, coplanar neighbours merged, matched
vertices welded, the bottom closed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from snapwright.geometry import closed_by_index, connected_labels, edge_use_counts, newell_normal
from snapwright.io.mesh import PolygonMesh
from snapwright.model import PlanarPolygon, Plane
from snapwright.snap.close import STRAY_SHARE, ClosedModel, close_mesh
from snapwright.snap.corners import missed_corners, with_corners
from snapwright.snap.lod1 import lod1_block
from snapwright.snap.merge import merge_coplanar
from snapwright.snap.optimize import Weights
from snapwright.snap.roofprisms import close_airborne, looks_airborne
from snapwright.snap.search import edge_edge_matches
from snapwright.snap.snapping import SnapSettings, SnapState, snap
from snapwright.snap.soup import Soup

MERGE_PASSES = 3   # merging can bring further coplanar neighbours into contact; a few passes settle it
CORNER_PASSES = 3  # a corner given back can show the next one (the other side of a dormer's gable)

__all__ = ["SnapResult", "SnapSettings", "Weights", "snap_polygons", "snap", "Soup"]


@dataclass
class SnapResult:
    polygons: list[PlanarPolygon]   # the snapped (and merged) polygons
    mesh: PolygonMesh               # welded and closed
    state: SnapState
    report: dict
    soup: Soup                      # the snapped soup the mesh's ``polygon_i`` objects come from


def snap_polygons(polygons: list[PlanarPolygon], settings: SnapSettings, *, open_ground: bool = False,
                  ground_z: float | None = None, points: np.ndarray | None = None,
                  point_segments: np.ndarray | None = None, noise: float = 0.0,
                  coplanar_tolerance: float | None = None) -> SnapResult:
    """Snap, merge coplanar neighbours, snap again if anything merged, weld and close."""
    clock = time.perf_counter()
    soup = Soup.from_polygons(polygons)
    evidence = {"points": points, "point_segments": point_segments}
    state = snap(soup, settings, **evidence)
    given_back = 0
    for _ in range(CORNER_PASSES):
        polygons, inserted = with_corners(polygons, missed_corners(soup, state.matches, settings.r_max))
        if not inserted:
            break
        # edges phase 1 ran straight past a corner: snapped again from phase 1's planes with them
        given_back += inserted
        soup, state = _snap_again(polygons, settings, state, evidence)
    tolerance = coplanar_tolerance or settings.r_max / 4
    soup, state, merged = _merge_coplanar(soup, state, settings, evidence, tolerance)
    unmatched = unmatched_holes(soup, state.matches)
    if unmatched:
        # a hole whose rim meets no other polygon along an edge is a gap in the scan (an occluded
        # patch), not an opening: an opening has reveals or a recessed pane, a solid standing on
        # the face has walls, that its rim edges snap to (a corner of the rim that comes near
        # another polygon by chance does not make it one)
        polygons_now = soup.to_polygons()
        for polygon, hole in sorted(unmatched, reverse=True):
            del polygons_now[polygon].holes[hole]
        soup, state = _snap_again(polygons_now, settings, state, evidence)
        # a piece that lay in the hole now lies on the filled face (a pane pulled onto its wall)
        soup, state, count = _merge_coplanar(soup, state, settings, evidence, tolerance)
        merged += count
    stray = stray_polygons(soup, state.matches)
    if len(stray):
        # pieces that touch nothing and are small beside the building (a chimney fragment, a patch
        # of terrace, a plane fitted to a few wall points) cannot be closed: they are left out
        keep = [p for i, p in enumerate(soup.to_polygons()) if i not in set(stray.tolist())]
        soup, state = _snap_again(keep, settings, state, evidence)
    closing = time.perf_counter()
    closed = close_mesh(soup, state.matches, open_ground, ground_z, ground_band=settings.r_max,
                        points=points, point_segments=point_segments, noise=noise)
    closure = "snapped"
    if not open_ground and closed.mesh.faces and looks_airborne(soup.normals(), point_segments, soup.segments):
        # roofs seen from the air: where extruding the outlines leaves the model open, puts an
        # upper roof's walls through a lower roof or closes it only by bending faces, the roof
        # planes stand on the ground as 2.5D prisms instead
        ground = closed.ground_z if closed.ground_z is not None else ground_z
        ground = float(closed.mesh.vertices[:, 2].min()) if ground is None else ground
        prisms = close_airborne(soup, closed.mesh, ground, settings.r_max, points, noise)
        if prisms is not None:
            closed, closure = ClosedModel(prisms.mesh, True, prisms.ground_z, prisms.walls), "2.5d"
        elif not closed_by_index(closed.mesh):
            # the last resort: an airborne model is never left open, its LoD1 block stands in
            block = lod1_block(points if points is not None and len(points) >= 3 else soup.positions(),
                               settings.r_max, ground)
            if block is not None:
                closed, closure = ClosedModel(block, True, ground, len(block.faces) - 2), "lod1"
    uses = list(edge_use_counts(closed.mesh).values())   # by vertex index: no welding tolerance
    boundary, nonmanifold = sum(1 for c in uses if c == 1), sum(1 for c in uses if c > 2)
    report = dict(state.report)
    report["seconds"]["closing"] = time.perf_counter() - closing
    report["seconds"]["total"] = time.perf_counter() - clock
    report.update({"corners_given_back": given_back, "merged_coplanar": merged, "ground_added": closed.ground_added,
                   "walls_extruded": closed.walls_added, "stray_dropped": int(len(stray)),
                   "holes_filled": len(unmatched), "caps_added": closed.caps_added,
                   "seated_on_faces": closed.seated, "corners_filled": closed.corners_filled,
                   "spikes_cut": closed.spikes_cut, "closures_joined": closed.joined,
                   "creases_closed": closed.creases_closed, "folds_capped": closed.folds_capped,
                   "fragments_dropped": closed.fragments_dropped, "ground_z": closed.ground_z,
                   "faces": len(closed.mesh.faces), "boundary_edges": boundary,
                   "nonmanifold_edges": nonmanifold, "watertight": boundary == 0 and nonmanifold == 0,
                   "closure": closure, "lod1": closure == "lod1"})
    return SnapResult(model_polygons(closed.mesh, soup), closed.mesh, state, report, soup)


def _merge_coplanar(soup: Soup, state: SnapState, settings: SnapSettings, evidence: dict,
                    tolerance: float) -> tuple[Soup, SnapState, int]:
    """Coplanar neighbours merged (snap.merge) and the soup snapped again, until none are left or
    MERGE_PASSES; also how many merged."""
    merged = 0
    for _ in range(MERGE_PASSES):
        merged_polygons, count = merge_coplanar(soup, state.matches, tolerance, seam=settings.r_max / 8,
                                                min_hole=settings.r_max)
        if not count:
            break
        merged += count
        soup, state = _snap_again(merged_polygons, settings, state, evidence)
    return soup, state, merged


def _snap_again(polygons: list[PlanarPolygon], settings: SnapSettings, before: SnapState,
                evidence: dict) -> tuple[Soup, SnapState]:
    """Snap a changed soup afresh (``evidence``: snap's points and point_segments); the report
    counts the work of both passes."""
    soup = Soup.from_polygons(polygons)
    state = snap(soup, settings, **evidence)
    for stage, seconds in before.report["seconds"].items():
        state.report["seconds"][stage] += seconds
    for counter in ("rounds", "gauss_newton_steps"):
        state.report[counter] += before.report[counter]
    return soup, state


def stray_polygons(soup: Soup, matches) -> np.ndarray:
    """Polygons in groups (connected by matches) with less than STRAY_SHARE of the largest group's area."""
    pairs = np.concatenate([soup.polygon[matches.vv], soup.polygon[matches.ve],
                            np.column_stack([soup.polygon[matches.vf[:, 0]], matches.vf[:, 1]])])
    group = connected_labels(soup.polygon_count, pairs)
    area = np.array([soup.shape(i).area for i in range(soup.polygon_count)])
    totals = {g: area[group == g].sum() for g in np.unique(group)}
    largest = max(totals.values()) if totals else 0.0
    return np.flatnonzero([totals[g] < STRAY_SHARE * largest for g in group])


def unmatched_holes(soup: Soup, matches) -> list[tuple[int, int]]:
    """(polygon, hole number) of every hole none of whose edges has an edge-edge match (edges are
    named by their start vertex)."""
    touched = np.zeros(soup.vertex_count, dtype=bool)
    touched[edge_edge_matches(soup, matches.vv, matches.ve).ravel()] = True
    found = []
    for polygon in range(soup.polygon_count):
        for number, ring in enumerate(soup.rings_of(polygon)[1:]):
            if not touched[ring].any():
                found.append((polygon, number))
    return found


def model_polygons(mesh: PolygonMesh, soup: Soup) -> list[PlanarPolygon]:
    """The closed mesh's polygons, one per object (pieces of a polygon with holes united again).

    Snapped polygons keep their plane; faces that closing added (ground, walls, caps) get the
    plane of their vertices and their group as label.
    """
    by_object: dict[str, list[int]] = {}
    for index, name in enumerate(mesh.objects):
        by_object.setdefault(name, []).append(index)
    normals, offsets = soup.normals(), soup.offsets()
    result = []
    for name, faces in by_object.items():
        rings = [mesh.vertices[mesh.faces[f]] for f in faces]
        if name.startswith("polygon_"):
            index = int(name.split("_")[1])
            plane = Plane(normals[index], float(offsets[index]))
            segment, label = int(soup.segments[index]), soup.labels[index]
        else:
            corners = np.concatenate(rings)
            normal = newell_normal(rings[0])
            plane = Plane(normal, float(normal @ corners.mean(axis=0)))
            segment, label = -1, mesh.groups[faces[0]]
        pieces = [shapely.Polygon(plane.to_2d(r)) for r in rings]
        # a welded face may fold over itself (two of its corners matched across it): its valid
        # pieces are what it covers, and GEOS refuses to unite the invalid ring
        pieces = [p if p.is_valid else shapely.make_valid(p) for p in pieces]
        shape = shapely.union_all(pieces, grid_size=None)
        # pieces meeting only at a corner (a ground face around a courtyard's tip) stay apart
        for piece in getattr(shape.buffer(0), "geoms", [shape.buffer(0)]):
            if isinstance(piece, shapely.Polygon) and not piece.is_empty:
                piece = orient(piece, 1.0)
                result.append(PlanarPolygon(plane, np.asarray(piece.exterior.coords)[:-1],
                                            [np.asarray(h.coords)[:-1] for h in piece.interiors], segment, label))
    return result

"""Closing what no scanner saw: walls down from open roof edges, and the ground face.

Airborne scans see roofs and few walls, and no scan sees under a building. After welding, the
model's open boundary is a set of loops. Every loop vertex above the ground gets a copy below it
on the ground; every boundary edge gets a wall down to the ground (runs of edges that are
collinear seen from above make one wall; the edges of one wall polygon make one wall in that
polygon's plane, which fills what an occlusion took from the wall's foot); the copies and the
loop vertices already on the ground outline the ground face, holes (courtyards) included.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.geometry import convex_pieces, drop_cyclic_repeats, newell_normal, signed_area
from snapwright.io.mesh import PolygonMesh

COLLINEAR_SINE = np.sin(np.radians(2.0))   # boundary edges this close in direction (from above) share a wall
WALL_SINE = np.sin(np.radians(10.0))       # faces steeper than 80 degrees count as walls
CORNER_SINE = np.sin(np.radians(10.0))     # walls closer than this to parallel (from above) make no corner
# a vertex this close to the ground (a share of the band, r_max) stands on it: moved onto it, its
# faces bend by 4e-5 of the diagonal where r_max is 0.04 D, far below the scans' noise and the
# accuracy bounds; a snapped face on the ground (a photo network's terrain, its points exact)
# stays within 6e-5 r_max of it
ON_GROUND = 1e-3


def close_down(mesh: PolygonMesh, loops: list[np.ndarray], ground: float, band: float
               ) -> tuple[PolygonMesh, int, int]:
    """``mesh`` with walls from every open loop down to height ``ground`` and the ground face.

    Loop vertices within ``band`` above the ground that only walls use are taken as on it (moved
    down onto it, which keeps the walls planar), and so are those of any face that stand on it
    within ON_GROUND of ``band`` (a roof or terrace reaching down to the ground: a wall below them
    would have no height); any other vertex gets a wall below it, however low, since moving a
    roof's corner would bend the roof. Returns the new mesh, the number of walls and of ground
    faces added.

    A wall below a wall polygon's edges lies in that polygon's plane, and so does its bottom
    corner shared with the next wall (on both walls' planes, where they cross within ``band`` of
    straight below); any other copy lies straight below its vertex.
    """
    vertices = [mesh.vertices.copy()]
    count = len(mesh.vertices)
    bottom: dict[int, int] = {}
    height = mesh.vertices[:, 2] - ground
    grounded = ((height <= band) & _only_on_walls(mesh)) | (np.abs(height) <= ON_GROUND * band)
    owners = _wall_owners(mesh)

    def below(v: int, sides: tuple[np.ndarray, np.ndarray] | None = None) -> int:
        nonlocal count
        if grounded[v]:
            vertices[0][v, 2] = ground
            return v
        if v not in bottom:
            vertices.append(_foot(vertices[0][v], sides, ground, band)[None])
            bottom[v] = count
            count += 1
        return bottom[v]

    walls: list[np.ndarray] = []
    outlines: list[list[int]] = []
    for loop in loops:
        runs = _runs(mesh.vertices, loop, grounded, owners)
        planes = [_run_plane(mesh.vertices, run, owners) for run in runs]
        # a run's first vertex is the previous run's last: its copy lies on both runs' planes
        for k, run in enumerate(runs):
            below(run[0], (planes[k - 1], planes[k]))
        outline: list[int] = []
        for run in runs:
            first, last = run[0], run[-1]
            ring = list(reversed(run))
            for v in (first, last):
                b = below(v)
                if b != v:
                    ring.append(b)
            if len(set(ring)) >= 3 and not all(grounded[v] for v in run):
                walls.append(np.asarray(drop_cyclic_repeats(ring), dtype=np.int64))
            outline.append(below(first))
        outlines.append(drop_cyclic_repeats(outline))
    positions = np.concatenate(vertices)
    grounds = ground_faces(positions, [o for o in outlines if len(o) >= 3])
    faces = list(mesh.faces) + walls + grounds
    groups = list(mesh.groups) + ["wall"] * len(walls) + ["ground"] * len(grounds)
    objects = list(mesh.objects) + [f"wall_{k}" for k in range(len(walls))] + ["ground"] * len(grounds)
    return PolygonMesh(positions, faces, groups, objects), len(walls), len(grounds)


def _wall_owners(mesh: PolygonMesh) -> dict[tuple[int, int], tuple[str, np.ndarray, np.ndarray]]:
    """Per directed edge of a steep face: its polygon (object), the face's unit normal and centre."""
    owners = {}
    for face, name in zip(mesh.faces, mesh.objects):
        ring = mesh.vertices[face]
        normal = newell_normal(ring)
        if abs(normal[2]) <= WALL_SINE:
            for edge in edge_faces([face]):
                owners[edge] = (name, normal, ring.mean(axis=0))
    return owners


def _run_plane(vertices: np.ndarray, run: list[int], owners: dict) -> np.ndarray:
    """(4,) plane (unit normal, offset) a run's wall lies in: its wall polygon's, else the vertical
    plane through its ends seen from above (zeros where those coincide)."""
    owner = owners.get((run[0], run[1]))
    if owner is not None:
        _, normal, centre = owner
        return np.append(normal, -normal @ centre)
    a, b = vertices[run[0]], vertices[run[-1]]
    normal = np.array([a[1] - b[1], b[0] - a[0], 0.0])
    length = np.linalg.norm(normal)
    if length <= 1e-12:
        return np.zeros(4)
    normal /= length
    return np.append(normal, -normal @ a)


def _foot(vertex: np.ndarray, sides: tuple[np.ndarray, np.ndarray] | None, ground: float, band: float
          ) -> np.ndarray:
    """Where the walls below ``vertex`` meet the ground: on both walls' planes (``sides``) where they
    cross there steeply within ``band`` of straight below, else straight below."""
    straight = np.array([vertex[0], vertex[1], ground])
    if sides is None:
        return straight
    system = np.array([sides[0][:3], sides[1][:3], [0.0, 0.0, 1.0]])
    if abs(np.linalg.det(system)) < CORNER_SINE:   # parallel walls (or a missing plane): no corner
        return straight
    foot = np.linalg.solve(system, [-sides[0][3], -sides[1][3], ground])
    return foot if np.linalg.norm(foot - straight) <= band else straight


def edge_faces(faces: list[np.ndarray]) -> dict[tuple[int, int], int]:
    """The face that uses each directed edge (a, b)."""
    return {(a, b): index for index, face in enumerate(faces)
            for a, b in zip(face.tolist(), np.roll(face, -1).tolist())}


def _only_on_walls(mesh: PolygonMesh) -> np.ndarray:
    """(V,) bool: the vertex is used by steep faces only (or by none)."""
    sloped = np.zeros(len(mesh.vertices), dtype=bool)
    for face in mesh.faces:
        if abs(newell_normal(mesh.vertices[face])[2]) > WALL_SINE:
            sloped[face] = True
    return ~sloped


def _runs(vertices: np.ndarray, loop: np.ndarray, grounded: np.ndarray, owners: dict) -> list[list[int]]:
    """The loop cut into runs, each as its vertices: the edges of one wall polygon (``owners``), or
    edges of other faces collinear seen from above.

    A vertex on the ground (``grounded``) ends a run: a wall's bottom edge must not pass it.
    """
    loop = [int(v) for v in loop]
    n = len(loop)
    xy = vertices[loop, :2]
    direction = np.roll(xy, -1, axis=0) - xy
    length = np.linalg.norm(direction, axis=1)

    def breaks_before(i: int) -> bool:
        """Does a run end at vertex i (between edge i-1 and edge i)?"""
        if grounded[loop[i]]:
            return True
        before = owners.get((loop[i - 1], loop[i]), (None,))[0]
        if before != owners.get((loop[i], loop[(i + 1) % n]), (None,))[0]:
            return True
        if before is not None:
            return False
        a, b = _previous_real(direction, length, i), _next_real(direction, length, i)
        if a is None or b is None:
            return False
        cross = abs(a[0] * b[1] - a[1] * b[0]) / (np.linalg.norm(a) * np.linalg.norm(b))
        return bool(cross > COLLINEAR_SINE or a @ b < 0)

    cuts = [i for i in range(n) if breaks_before(i)]
    if not cuts:
        cuts = [0]
    runs = []
    for k, start in enumerate(cuts):
        end = cuts[(k + 1) % len(cuts)]
        steps = (end - start) % n or n
        runs.append([loop[(start + s) % n] for s in range(steps + 1)])
    return runs


def _previous_real(direction, length, i):
    n = len(length)
    for k in range(1, n + 1):
        j = (i - k) % n
        if length[j] > 1e-12:
            return direction[j]
    return None


def _next_real(direction, length, i):
    n = len(length)
    for k in range(n):
        j = (i + k) % n
        if length[j] > 1e-12:
            return direction[j]
    return None


def ground_faces(positions: np.ndarray, outlines: list[list[int]]) -> list[np.ndarray]:
    """Ground faces (seen from below counter-clockwise) bounded by the outlines, nested ones as holes.

    The outlines run the way the walls above use them, i.e. counter-clockwise from above for an
    outer boundary; the ground face runs them backwards.
    """
    rings = [list(reversed(o)) for o in outlines]
    # seen from below: mirror y, so that the ground's rings are counter-clockwise (holes clockwise)
    flat = [positions[r][:, :2] * [1.0, -1.0] for r in rings]
    shapes = [shapely.Polygon(f) for f in flat]
    outer = [i for i, s in enumerate(shapes) if s.is_valid and signed_area(flat[i]) > 0]
    faces = []
    for i in outer:
        holes = [j for j in range(len(rings)) if j != i and signed_area(flat[j]) < 0
                 and shapes[i].contains(shapely.Point(flat[j][0]))]
        if not holes:
            faces.append(np.asarray(rings[i], dtype=np.int64))
            continue
        members = [rings[i]] + [rings[j] for j in holes]
        ids = np.concatenate([np.asarray(r) for r in members])
        coords = np.concatenate([flat[i]] + [flat[j] for j in holes])
        ends = np.cumsum([len(r) for r in members]).tolist()
        faces.extend(ids[piece] for piece in convex_pieces(coords, ends))
    return faces

"""Parametric buildings a surveyor meets, each with random but valid dimensions from a seed.

Every generator returns a closed, labelled polygon model (the ground truth of a
synthetic scan).  Dimensions are in metres; the front facade faces -y (the
street, where street-level scanners stand).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.mesh import PolygonMesh
from snapwright.synth.parts import ConvexPart, box, gabled, prism
from snapwright.synth.surface import Opening, Piece, cut_opening, surface_mesh, union_pieces

FLOOR = 3.0          # storey height
FRONT = np.array([0.0, -1.0, 0.0])


def _pitch_rise(rng: np.random.Generator, low: float = 30, high: float = 45) -> float:
    return float(np.tan(np.radians(rng.uniform(low, high))))


class _Builder:
    """Collects parts and openings, then makes the closed model."""

    def __init__(self, rng: np.random.Generator, details: bool = True):
        self.rng = rng
        self.details = details   # windows, doors and other openings; off: the bare volumes
        self.parts: list[ConvexPart] = []
        self.openings: list[Opening] = []
        self.rings: list[tuple[np.ndarray, str]] = []

    def build(self, floors: int, window_depth: float, door: bool = True) -> PolygonMesh:
        pieces = union_pieces(self.parts)
        if not self.details:
            return surface_mesh(pieces, self.rings)
        for opening in self.openings:
            self._cut(pieces, opening, margin=0.05)
        if door:
            self._door(pieces, window_depth)
        self._fenestrate(pieces, floors, window_depth)
        return surface_mesh(pieces, self.rings)

    def _cut(self, pieces: list[Piece], opening: Opening, margin: float) -> bool:
        rings = cut_opening(pieces, opening, margin)
        if rings is None:
            return False
        self.rings.append((rings[0], opening.label))
        self.rings.extend((ring, "wall") for ring in rings[1:])
        return True

    def _door(self, pieces: list[Piece], depth: float) -> None:
        front = [p for p in pieces if p.label == "wall" and p.normal @ FRONT > 1 - 1e-9]
        front.sort(key=lambda p: -p.region.area)
        if not front:
            return
        lo_u, _, hi_u, _ = front[0].region.bounds
        u = self.rng.uniform(lo_u + 1.5, hi_u - 1.5) if hi_u - lo_u > 4 else (lo_u + hi_u) / 2
        step = 0.12
        centre = front[0].to_3d(np.array([[u, 0.0]]))[0]
        centre[2] = step + 1.05
        self._cut(pieces, Opening(centre, FRONT, 1.1, 2.1, depth, "door"), margin=0.1)

    def _fenestrate(self, pieces: list[Piece], floors: int, depth: float) -> None:
        """Windows on every storey of every vertical wall, wherever one fits with room to spare."""
        width, height = self.rng.uniform(0.9, 1.4), self.rng.uniform(1.2, 1.6)
        spacing = width + self.rng.uniform(1.4, 2.4)
        for piece in list(pieces):
            if piece.label != "wall" or abs(piece.normal[2]) > 1e-9 or piece.region.is_empty:
                continue
            lo_u, _, hi_u, _ = piece.region.bounds
            count = int((hi_u - lo_u) // spacing)
            if count < 1:
                continue
            first = (lo_u + hi_u) / 2 - (count - 1) * spacing / 2
            for storey in range(floors):
                sill = storey * FLOOR + 0.9
                for k in range(count):
                    centre = piece.to_3d(np.array([[first + k * spacing, 0.0]]))[0]
                    centre[2] = sill + height / 2
                    self._cut(pieces, Opening(centre, piece.normal, width, height, depth, "window"), margin=0.35)


def gable(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A detached house with a symmetric gable roof."""
    length, depth, floors = rng.uniform(9, 16), rng.uniform(7, 10), int(rng.integers(1, 3))
    eave = floors * FLOOR
    b = _Builder(rng, details)
    b.parts.append(gabled(0, length, 0, depth, 0, eave, eave + depth / 2 * _pitch_rise(rng), "house"))
    return b.build(floors, 0.1)


def hip(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A house with a hipped roof (four roof faces)."""
    length, depth, floors = rng.uniform(10, 16), rng.uniform(7, 10), int(rng.integers(1, 3))
    eave = floors * FLOOR
    rise = _pitch_rise(rng, 25, 40)
    b = _Builder(rng, details)
    b.parts.append(gabled(0, length, 0, depth, 0, eave, eave + depth / 2 * rise, "house", hip_rise=rise))
    return b.build(floors, 0.1)


def setback(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A flat-roofed block with a smaller storey set back on top."""
    length, depth, floors = rng.uniform(14, 24), rng.uniform(10, 14), int(rng.integers(2, 4))
    height = floors * FLOOR
    inset = rng.uniform(2.0, 3.5)
    b = _Builder(rng, details)
    b.parts.append(box(0, length, 0, depth, 0, height, "block"))
    b.parts.append(box(inset, length - rng.uniform(1.5, 3.0), inset, depth - rng.uniform(1.0, 2.0),
                       height, height + FLOOR, "setback storey"))
    return b.build(floors, 0.12)


def l_shaped(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """Two gabled wings at right angles whose roofs intersect in valleys."""
    length, depth = rng.uniform(12, 18), rng.uniform(7, 9)
    wing_width, wing_out = rng.uniform(5.5, depth - 0.5), rng.uniform(4, 8)
    floors = int(rng.integers(1, 3))
    eave, rise = floors * FLOOR, _pitch_rise(rng)
    x0 = length - wing_width - rng.uniform(1.0, 3.0)
    b = _Builder(rng, details)
    b.parts.append(gabled(0, length, 0, depth, 0, eave, eave + depth / 2 * rise, "main wing"))
    b.parts.append(gabled(x0, x0 + wing_width, depth / 2, depth + wing_out, 0, eave,
                          eave + wing_width / 2 * rise, "side wing", ridge_along="y"))
    return b.build(floors, 0.1)


def mono_pitch(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A non-rectangular (chamfered, convex) footprint under a single sloped roof."""
    length, depth = rng.uniform(10, 16), rng.uniform(8, 12)
    c1, c2 = rng.uniform(2, 4), rng.uniform(1.5, 3)
    footprint = np.array([[0, 0], [length - c1, 0], [length, c1], [length, depth],
                          [c2, depth], [0, depth - c2]], dtype=np.float64)
    low = rng.uniform(3.5, 5.0)
    rise = np.tan(np.radians(rng.uniform(8, 18)))
    b = _Builder(rng, details)
    # the roof rises towards +y: z = low + rise * y
    b.parts.append(prism(footprint, 0, (0, 0, low), (0, -rise, 1), "hall"))
    return b.build(1, 0.1)


def tower(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A tall square tower with deeply recessed windows and a pyramid roof."""
    side, floors = rng.uniform(6, 9), int(rng.integers(5, 9))
    height = floors * FLOOR
    rise = _pitch_rise(rng, 35, 55)
    b = _Builder(rng, details)
    b.parts.append(gabled(0, side, 0, side, 0, height, height + side / 2 * rise, "tower", hip_rise=rise))
    return b.build(floors, rng.uniform(0.25, 0.4))


def balconies(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """An apartment block whose street facade has balconies, parapets on three sides, on the upper floors."""
    bays, floors = int(rng.integers(3, 6)), int(rng.integers(3, 6))
    bay = rng.uniform(4.0, 5.0)
    length, depth = bays * bay, rng.uniform(10, 13)
    slab_depth, slab_width = rng.uniform(1.2, 1.6), rng.uniform(2.4, 3.0)
    b = _Builder(rng, details)
    b.parts.append(box(0, length, 0, depth, 0, floors * FLOOR, "block"))
    for storey in range(1, floors):
        level = storey * FLOOR
        for k in range(0, bays, 2):
            centre_x = (k + 0.5) * bay
            x0, x1 = centre_x - slab_width / 2, centre_x + slab_width / 2
            b.parts.append(box(x0, x1, -slab_depth, 0, level - 0.2, level, f"balcony {storey}.{k}",
                               side="balcony", top="balcony", bottom="balcony"))
            rail = 0.12
            for name, (rx0, rx1, ry0, ry1) in {"front": (x0, x1, -slab_depth, -slab_depth + rail),
                                               "left": (x0, x0 + rail, -slab_depth, 0),
                                               "right": (x1 - rail, x1, -slab_depth, 0)}.items():
                b.parts.append(box(rx0, rx1, ry0, ry1, level, level + 1.0, f"parapet {name} {storey}.{k}",
                                   side="balcony", top="balcony", bottom="balcony"))
            b.openings.append(Opening(np.array([centre_x, 0.0, level + 0.1 + 1.05]), FRONT, 1.0, 2.1, 0.1, "door"))
    return b.build(floors, 0.1)


def dormer(rng: np.random.Generator, details: bool = True) -> PolygonMesh:
    """A gabled house with a dormer on the street-side roof and a chimney through the back slope."""
    length, depth = rng.uniform(10, 15), rng.uniform(8, 10)
    eave = FLOOR * int(rng.integers(1, 3))
    rise = _pitch_rise(rng, 38, 48)
    ridge = eave + depth / 2 * rise
    b = _Builder(rng, details)
    b.parts.append(gabled(0, length, 0, depth, 0, eave, ridge, "house"))
    # dormer: its front wall stands on the front slope, its body runs back into the roof
    width = rng.uniform(2.2, 3.2)
    x0 = rng.uniform(1.5, length - width - 1.5)
    front_y = rng.uniform(0.25, 0.4) * depth / 2
    roof_at_front = eave + front_y * rise
    wall = rng.uniform(1.3, 1.6)
    dormer_ridge = roof_at_front + wall + width / 2 * 0.8
    back_y = min(depth / 2 - 0.2, (dormer_ridge + 0.3 - eave) / rise)
    if back_y <= front_y + 0.5:
        raise SnapwrightError("internal: dormer does not fit its roof", "synth")
    b.parts.append(gabled(x0, x0 + width, front_y, back_y, roof_at_front - 0.5, roof_at_front + wall,
                          dormer_ridge, "dormer", ridge_along="y"))
    b.openings.append(Opening(np.array([x0 + width / 2, front_y, roof_at_front + 0.35 + 0.45]), FRONT,
                              min(1.2, width - 0.8), 0.9, 0.08, "window"))
    # chimney through the back slope, rising above the ridge
    cx = rng.uniform(1.0, length - 1.8)
    cy = rng.uniform(depth / 2 + 0.6, depth - 1.5)
    b.parts.append(box(cx, cx + 0.6, cy, cy + 0.6, eave - 0.5, ridge + rng.uniform(0.5, 1.0), "chimney",
                       top="roof", bottom="ground"))
    return b.build(int(round(eave / FLOOR)), 0.1)


BUILDING_TYPES: dict[str, Callable[[np.random.Generator], PolygonMesh]] = {
    "gable": gable, "hip": hip, "setback": setback, "l-shaped": l_shaped, "mono-pitch": mono_pitch,
    "tower": tower, "balconies": balconies, "dormer": dormer,
}


def make_building(kind: str, seed: int = 0, details: bool = True) -> PolygonMesh:
    """The ground-truth model of building type ``kind`` with dimensions drawn from ``seed``.

    ``details=False`` leaves out windows, doors and other openings (same volumes, same seed).
    """
    if kind not in BUILDING_TYPES:
        raise SnapwrightError(f"unknown building type; choose one of {', '.join(BUILDING_TYPES)}", kind)
    return BUILDING_TYPES[kind](np.random.default_rng(seed), details)

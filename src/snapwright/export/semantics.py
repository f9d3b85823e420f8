"""Semantic labels where none were set: ground, roof, wall, and windows or doors set into walls.

Rules (all relative to the building, so they hold at any scale):

- ground: faces facing down (within 10 degrees) whose highest corner is within 1% of the
  building's diagonal of its lowest point (the closing face; undersides of overhangs are higher);
- roof: faces whose outward normal rises more than 15 degrees above the horizontal;
- a part with a parent (connected into a wall) is a door when its lowest corner is within 15% of
  its own height of the ground, otherwise a window; its reveals take its parent's label;
- everything else is wall.

Labels a person gave are kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snapwright.export.scene import Building, outward_normal

GROUND_COSINE = np.cos(np.radians(10.0))
ROOF_SINE = np.sin(np.radians(15.0))
GROUND_BAND = 0.01        # x diagonal
DOOR_BAND = 0.15          # x the opening's own height


@dataclass(frozen=True)
class Face:
    """What the rules look at: the outward normal, the lowest and highest corner, the hierarchy."""

    normal: np.ndarray
    low: float
    high: float
    parent: int | None
    side_of: int | None
    label: str = ""           # a label a person gave, kept


def complete_labels(building: Building) -> None:
    """Give every unlabelled part of ``building`` a label by the rules above (in place)."""
    if not building.parts:
        return
    faces = {}
    for part in building.parts:
        heights = building.vertices[np.concatenate(part.rings), 2]
        faces[part.id] = Face(outward_normal(building, part), float(heights.min()), float(heights.max()),
                              part.parent, part.side_of, part.label)
    diagonal = float(np.linalg.norm(np.ptp(building.vertices, axis=0)))
    labels = derived_labels(faces, float(building.vertices[:, 2].min()), diagonal)
    for part in building.parts:
        part.label = labels[part.id]


def derived_labels(faces: dict[int, Face], bottom: float, diagonal: float) -> dict[int, str]:
    """Every face's label: its own where set, else the rules' (parents before reveals)."""
    labels: dict[int, str] = {}
    for key in sorted(faces, key=lambda k: faces[k].side_of is not None):
        face = faces[key]
        labels[key] = face.label or _label(faces, labels, face, bottom, diagonal)
    return labels


def _label(faces: dict[int, Face], labels: dict[int, str], face: Face, bottom: float, diagonal: float) -> str:
    if face.side_of is not None:
        parent = faces.get(face.parent) if face.parent is not None else None
        owner = parent.parent if parent is not None else None
        return (labels.get(owner) or "wall") if owner is not None else "wall"
    if face.parent is not None:
        height = face.high - face.low
        return "door" if face.low - bottom <= DOOR_BAND * max(height, 1e-12) else "window"
    if face.normal[2] < -GROUND_COSINE and face.high - bottom <= GROUND_BAND * diagonal:
        return "ground"
    if face.normal[2] > ROOF_SINE:
        return "roof"
    return "wall"

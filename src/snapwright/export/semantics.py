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

import numpy as np

from snapwright.export.scene import Building, Part, outward_normal

GROUND_COSINE = np.cos(np.radians(10.0))
ROOF_SINE = np.sin(np.radians(15.0))
GROUND_BAND = 0.01        # x diagonal
DOOR_BAND = 0.15          # x the opening's own height


def complete_labels(building: Building) -> None:
    """Give every unlabelled part of ``building`` a label by the rules above (in place)."""
    if not building.parts:
        return
    z = building.vertices[:, 2]
    bottom = float(z.min())
    diagonal = float(np.linalg.norm(np.ptp(building.vertices, axis=0)))
    # parents first: a reveal takes the label its parent ends with
    for part in sorted(building.parts, key=lambda p: p.side_of is not None):
        if part.label:
            continue
        part.label = _label(building, part, bottom, diagonal)


def _label(building: Building, part: Part, bottom: float, diagonal: float) -> str:
    normal = outward_normal(building, part)
    heights = building.vertices[np.concatenate(part.rings), 2]
    if part.side_of is not None:
        parent = building.part(part.parent) if part.parent is not None else None
        owner = building.part(parent.parent) if parent is not None and parent.parent is not None else None
        return owner.label if owner is not None and owner.label else "wall"
    if part.parent is not None:
        height = float(np.ptp(heights))
        return "door" if heights.min() - bottom <= DOOR_BAND * max(height, 1e-12) else "window"
    if normal[2] < -GROUND_COSINE and heights.max() - bottom <= GROUND_BAND * diagonal:
        return "ground"
    if normal[2] > ROOF_SINE:
        return "roof"
    return "wall"

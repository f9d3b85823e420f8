"""The guidance indicator of thesis 6.5.3: whether a sketched polygon is determined in 3D.

- red: no plane to put it on: no existing polygon's plane was picked, no segment passes the
  acceptance threshold, and the polygon is sketched in one shot only;
- yellow: a 3D polygon can be given but may be wrong or inaccurate: two or more accepted segments
  are of equal quality (h within ``equal_ratio`` of the best), or the polygon is defined in exactly
  two shots (a two-view triangulation);
- green: the polygon is defined in three or more shots, or there is one significant plane: an
  existing polygon's plane, or a single accepted segment that no other accepted one equals.

Where the rules overlap the stronger evidence wins, in this order: three or more shots, an existing
polygon's plane, the segment candidates (ambiguity is yellow, one significant plane green), two
shots; only then red.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.photo.single_shot import SegmentScores

RED, YELLOW, GREEN = "red", "yellow", "green"


@dataclass(frozen=True)
class Guidance:
    """``colour`` red / yellow / green and the ``reason`` in words."""

    colour: str
    reason: str


def guidance(*, shots: int = 1, scores: SegmentScores | Sequence[float] | None = None,
             threshold: float | None = None, existing_plane: bool = False,
             equal_ratio: float = 0.9) -> Guidance:
    """The indicator for a polygon sketched in ``shots`` shots, with the segment ``scores`` (a
    :class:`SegmentScores`, whose threshold is used unless ``threshold`` is given, or the h values
    of all segments with ``threshold``, default 0 meaning any h > 0 is accepted) and whether the
    plane of an existing polygon was picked (``existing_plane``)."""
    if shots < 1:
        raise SnapwrightError(f"a sketched polygon is in at least 1 shot, got {shots}", "shots")
    if not 0 < equal_ratio <= 1:
        raise SnapwrightError(f"must lie in (0, 1], got {equal_ratio}", "equal_ratio")
    if isinstance(scores, SegmentScores):
        limit = scores.threshold if threshold is None else float(threshold)
        values = scores.h
    else:
        limit = 0.0 if threshold is None else float(threshold)
        values = np.zeros(0) if scores is None else np.asarray(scores, dtype=np.float64).reshape(-1)
    accepted = np.sort(values[(values >= limit) & (values > 0)])[::-1]
    equal = int(np.sum(accepted >= equal_ratio * accepted[0])) if len(accepted) else 0

    if shots >= 3:
        return Guidance(GREEN, f"defined in {shots} shots: the triangulation is determined")
    if existing_plane:
        return Guidance(GREEN, "on the plane of an existing polygon")
    if equal >= 2:
        return Guidance(YELLOW, f"{equal} planar segments fit equally well (h = "
                                f"{', '.join(f'{h:.2f}' for h in accepted[:equal])}): the plane is ambiguous")
    if equal == 1:
        others = f"; the next has h = {accepted[1]:.2f}" if len(accepted) > 1 else ""
        return Guidance(GREEN, f"one significant planar segment (h = {accepted[0]:.2f}{others})")
    if shots == 2:
        return Guidance(YELLOW, "defined in two shots only: the triangulation may be inaccurate; "
                                "sketch it in a third")
    return Guidance(RED, f"no plane: no segment passes the threshold {limit:g} and no existing "
                         "polygon is picked; sketch it in further shots")

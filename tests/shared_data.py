"""Where the team's real data lives: $SNAPWRIGHT_SHARED_DATA, else ../shared/data beside the
checkout, else /work/shared/data. Tests on it fail (never skip) when a set is missing, naming
where it was looked for."""

from __future__ import annotations

import os
from pathlib import Path

CANDIDATES = [os.environ.get("SNAPWRIGHT_SHARED_DATA", ""), Path(__file__).resolve().parents[2] / "shared" / "data",
              "/work/shared/data"]


def shared_data(name: str = "") -> Path:
    """The shared data folder (or its set ``name``); an AssertionError saying where it was looked for."""
    roots = [Path(c) for c in CANDIDATES if c]
    for root in roots:
        if (root / name).is_dir():
            return root / name
    raise AssertionError(f"the shared real data {name or 'folder'} is missing: looked in "
                         f"{', '.join(str(r) for r in roots)} (set SNAPWRIGHT_SHARED_DATA)")

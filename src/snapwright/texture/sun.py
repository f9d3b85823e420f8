"""Sun directions of a network's photos, where the network gives them.

A network folder (the network's source or up to two folders above it) may hold ``synth.json`` (written by :mod:`snapwright.synth.photos`) whose
``lighting`` maps each photo's file name to its light, ``sun`` a unit vector towards the sun in
world coordinates. Photos without an entry have no known sun (their cast shadows stay), and
neither have those whose entry says ``"shadows": false`` (rendered without cast shadows: nothing
to compensate).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from snapwright.photo.network import Network

SUN_FILE = "synth.json"


def sun_directions(network: Network) -> dict[int, np.ndarray]:
    """Shot id -> (3,) unit vector towards the sun, for the shots whose sun is known."""
    if not network.source:
        return {}
    source = Path(network.source)
    folder = source if source.is_dir() else source.parent
    # a COLMAP model sits in NETWORK/sparse (or NETWORK/sparse/0): look there and above
    found = next((f / SUN_FILE for f in (folder, *list(folder.parents)[:2]) if (f / SUN_FILE).is_file()), None)
    if found is None:
        return {}
    try:
        lighting = json.loads(found.read_text()).get("lighting", {})
    except (OSError, ValueError, AttributeError):
        return {}
    out = {}
    for shot in network.shots.values():
        entry = lighting.get(shot.name)
        if not isinstance(entry, dict) or entry.get("shadows") is False:
            continue
        sun = entry.get("sun")
        try:
            vector = np.asarray(sun, dtype=np.float64).reshape(3)
        except (TypeError, ValueError):
            continue
        if np.all(np.isfinite(vector)) and np.linalg.norm(vector) > 0:
            out[shot.id] = vector / np.linalg.norm(vector)
    return out

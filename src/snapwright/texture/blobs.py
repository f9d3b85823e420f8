"""Texture blobs of a project: PNG image + .npy source mask + JSON meta, written once, never changed.

An edit stages the blobs it makes (:meth:`TextureBank.put` hands out their ids at once, so the
edit's records can point at them); the project writes them in the edit's own transaction, or
drops them when the edit fails, so a blob exists exactly when a stored record may refer to it.
"""

from __future__ import annotations

import io

import cv2
import numpy as np

from snapwright.errors import SnapwrightError

PNG_COMPRESSION = 1        # zlib level: textures are large; higher levels cost several times more time


def encode_png(rgb: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, PNG_COMPRESSION])
    if not ok:
        raise SnapwrightError("could not be encoded as PNG", "texture")
    return data.tobytes()


def decode_png(data: bytes) -> np.ndarray:
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise SnapwrightError("holds a texture that is not a readable PNG", "texture")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def encode_mask(mask: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(mask, dtype=np.int16), allow_pickle=False)
    return buffer.getvalue()


def decode_mask(data: bytes) -> np.ndarray:
    return np.load(io.BytesIO(data), allow_pickle=False)


class TextureBank:
    """The texture blobs of one project store, with those staged by the edit under way."""

    def __init__(self, store) -> None:
        self.store = store
        self.staged: dict[int, tuple[int, bytes, bytes, dict]] = {}

    def put(self, polygon: int, image: np.ndarray, mask: np.ndarray, meta: dict) -> int:
        """Stage a new blob; returns its id."""
        blob_id = max([self.store.next_texture_id(), *[k + 1 for k in self.staged]])
        self.staged[blob_id] = (int(polygon), encode_png(image), encode_mask(mask), meta)
        return blob_id

    def get(self, blob_id: int) -> tuple[int, np.ndarray, np.ndarray, dict]:
        """(polygon, (H, W, 3) uint8 RGB image, (H, W) int16 mask, meta) of a blob."""
        polygon, image, mask, meta = self.raw(blob_id)
        return polygon, decode_png(image), decode_mask(mask), meta

    def raw(self, blob_id: int) -> tuple[int, bytes, bytes, dict]:
        """(polygon, PNG bytes, .npy bytes, meta) of a blob."""
        found = self.staged.get(blob_id) or self.store.texture(blob_id)
        if found is None:
            raise SnapwrightError(f"has no texture blob {blob_id}", self.store.path)
        return found

    def write(self) -> None:
        """Into the store, inside the caller's transaction."""
        for blob_id, (polygon, image, mask, meta) in sorted(self.staged.items()):
            self.store.put_texture(blob_id, polygon, image, mask, meta)

    def discard(self) -> None:
        self.staged.clear()

"""The project file: one SQLite database (WAL mode) per project.

Tables:

- ``meta(key, value)``: JSON values: format and version, settings (snapping, polygonizing), the
  cloud's source path.
- ``arrays(name, dtype, shape, data)``: the cloud (``points`` float64, ``normals`` float32,
  ``colors`` uint8) unless only referenced, and ``labels`` (int32 segment per point).
  A project made from a photo network also holds meta ``network`` and ``network_*`` arrays (see
  :mod:`snapwright.photo.cache`).
- ``records(kind, key, data)``: the model's current records (see :mod:`snapwright.model.model`).
- ``ops(seq, name, args, diff, status, at, seconds)``: every edit with its before/after records;
  status ``done`` (on the undo stack), ``undone`` (on the redo stack) or ``discarded`` (undone,
  then replaced by a new edit; kept as history).
- ``textures(id, polygon, image, mask, meta)``: texture blobs, never changed once written: the
  texture as PNG (8-bit RGB), its source mask as .npy (int16 shot id per texel, -1: none) and a
  JSON meta (the shots that see the polygon, best first; blending figures). The model's
  ``texture`` records point at them by id, so undo needs no copy of a texture.
- ``log(id, at, action, detail, seconds)``: the interaction log: what was done, when (Unix
  seconds), how long it took.

Every edit, undo and redo is one transaction: a process killed at any moment leaves the file at
the last committed step, which is what reopening restores.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.model.model import KINDS, Model

FORMAT = "snapwright-project"
VERSION = 1
SCHEMA = """
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS arrays(name TEXT PRIMARY KEY, dtype TEXT NOT NULL, shape TEXT NOT NULL, data BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS records(kind TEXT NOT NULL, key TEXT NOT NULL, data TEXT NOT NULL, PRIMARY KEY(kind, key));
CREATE TABLE IF NOT EXISTS ops(seq INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL, args TEXT NOT NULL,
    diff TEXT NOT NULL, status TEXT NOT NULL CHECK(status IN ('done', 'undone', 'discarded')),
    at REAL NOT NULL, seconds REAL NOT NULL);
CREATE INDEX IF NOT EXISTS ops_status ON ops(status, seq);
CREATE TABLE IF NOT EXISTS textures(id INTEGER PRIMARY KEY, polygon INTEGER NOT NULL, image BLOB NOT NULL,
    mask BLOB NOT NULL, meta TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS log(id INTEGER PRIMARY KEY AUTOINCREMENT, at REAL NOT NULL, action TEXT NOT NULL,
    detail TEXT NOT NULL, seconds REAL NOT NULL);
"""

TEXTURES = SCHEMA[SCHEMA.index("CREATE TABLE IF NOT EXISTS textures"):SCHEMA.index("CREATE TABLE IF NOT EXISTS log")]


class Store:
    """One open project file."""

    def __init__(self, path: str | os.PathLike, *, create: bool = False) -> None:
        self.path = Path(path)
        if create:
            if self.path.exists():
                raise SnapwrightError("already exists; choose another name or remove it", self.path)
        elif not self.path.is_file():
            raise SnapwrightError("no such project file", self.path)
        try:
            self.db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=FULL")
            if create:
                self.db.executescript(SCHEMA)
                with self.transaction():
                    self.set_meta("format", FORMAT)
                    self.set_meta("version", VERSION)
            elif self.meta("format") != FORMAT:
                raise SnapwrightError("is not a Snapwright project", self.path)
            elif self.meta("version") != VERSION:
                raise SnapwrightError(f"is a version {self.meta('version')} project; this Snapwright reads {VERSION}",
                                      self.path)
            else:
                self.db.executescript(TEXTURES)   # projects made before textures existed gain the table
        except sqlite3.DatabaseError as exc:
            raise SnapwrightError(f"is not a readable project database ({exc})", self.path) from None

    def close(self) -> None:
        self.db.close()

    def transaction(self) -> "_Transaction":
        return _Transaction(self.db)

    # -- meta and arrays -----------------------------------------------------------------------
    def meta(self, key: str, default=None):
        try:
            row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        except sqlite3.OperationalError:
            return default
        return default if row is None else json.loads(row[0])

    def set_meta(self, key: str, value) -> None:
        self.db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)", (key, json.dumps(value)))

    def put_array(self, name: str, array: np.ndarray) -> None:
        array = np.ascontiguousarray(array)
        self.db.execute("INSERT OR REPLACE INTO arrays(name, dtype, shape, data) VALUES (?, ?, ?, ?)",
                        (name, array.dtype.str, json.dumps(array.shape), array.tobytes()))

    def array(self, name: str) -> np.ndarray | None:
        row = self.db.execute("SELECT dtype, shape, data FROM arrays WHERE name = ?", (name,)).fetchone()
        if row is None:
            return None
        return np.frombuffer(row[2], dtype=np.dtype(row[0])).reshape(json.loads(row[1])).copy()

    # -- the model -----------------------------------------------------------------------------
    def load_model(self) -> Model:
        model = Model()
        for kind, key, data in self.db.execute("SELECT kind, key, data FROM records"):
            if kind not in KINDS:
                raise SnapwrightError(f"holds a record of unknown kind {kind!r}", self.path)
            model.put(kind, key if kind == "state" else int(key), json.loads(data))
        return model

    def put_record(self, kind: str, key, record) -> None:
        if record is None and kind != "state":
            self.db.execute("DELETE FROM records WHERE kind = ? AND key = ?", (kind, str(key)))
        else:
            self.db.execute("INSERT OR REPLACE INTO records(kind, key, data) VALUES (?, ?, ?)",
                            (kind, str(key), json.dumps(record)))

    def put_model(self, model: Model) -> None:
        for kind in KINDS:
            for key, record in model.records[kind].items():
                self.put_record(kind, key, record)

    # -- texture blobs -------------------------------------------------------------------------
    def next_texture_id(self) -> int:
        row = self.db.execute("SELECT MAX(id) FROM textures").fetchone()
        return 1 if row[0] is None else int(row[0]) + 1

    def put_texture(self, blob_id: int, polygon: int, image: bytes, mask: bytes, meta: dict) -> None:
        self.db.execute("INSERT INTO textures(id, polygon, image, mask, meta) VALUES (?, ?, ?, ?, ?)",
                        (blob_id, polygon, image, mask, json.dumps(meta)))

    def texture(self, blob_id: int) -> tuple[int, bytes, bytes, dict] | None:
        """(polygon, PNG bytes, mask .npy bytes, meta) of texture blob ``blob_id``, or None."""
        row = self.db.execute("SELECT polygon, image, mask, meta FROM textures WHERE id = ?", (blob_id,)).fetchone()
        return None if row is None else (int(row[0]), bytes(row[1]), bytes(row[2]), json.loads(row[3]))

    # -- history and log -----------------------------------------------------------------------
    def add_op(self, name: str, args: dict, diff: dict, at: float, seconds: float) -> int:
        self.db.execute("UPDATE ops SET status = 'discarded' WHERE status = 'undone'")
        cursor = self.db.execute("INSERT INTO ops(name, args, diff, status, at, seconds) VALUES (?, ?, ?, 'done', ?, ?)",
                                 (name, json.dumps(args), json.dumps(diff), at, seconds))
        return int(cursor.lastrowid)

    def last_done(self) -> tuple[int, str, dict] | None:
        row = self.db.execute("SELECT seq, name, diff FROM ops WHERE status = 'done' ORDER BY seq DESC LIMIT 1").fetchone()
        return None if row is None else (row[0], row[1], json.loads(row[2]))

    def first_undone(self) -> tuple[int, str, dict] | None:
        row = self.db.execute("SELECT seq, name, diff FROM ops WHERE status = 'undone' ORDER BY seq LIMIT 1").fetchone()
        return None if row is None else (row[0], row[1], json.loads(row[2]))

    def set_status(self, seq: int, status: str) -> None:
        self.db.execute("UPDATE ops SET status = ? WHERE seq = ?", (status, seq))

    def ops(self, status: str) -> list[dict]:
        rows = self.db.execute("SELECT seq, name, args, at, seconds FROM ops WHERE status = ? ORDER BY seq", (status,))
        return [{"seq": r[0], "op": r[1], "args": json.loads(r[2]), "at": r[3], "seconds": r[4]} for r in rows]

    def add_log(self, at: float, action: str, detail: dict, seconds: float) -> None:
        self.db.execute("INSERT INTO log(at, action, detail, seconds) VALUES (?, ?, ?, ?)",
                        (at, action, json.dumps(detail), seconds))

    def log(self, limit: int, after: int = 0) -> list[dict]:
        rows = self.db.execute("SELECT id, at, action, detail, seconds FROM log WHERE id > ? ORDER BY id LIMIT ?",
                               (after, limit))
        return [{"id": r[0], "at": r[1], "action": r[2], "detail": json.loads(r[3]), "seconds": r[4]} for r in rows]


class _Transaction:
    """BEGIN IMMEDIATE ... COMMIT, rolled back when the block raises."""

    def __init__(self, db: sqlite3.Connection) -> None:
        self.db = db

    def __enter__(self) -> None:
        self.db.execute("BEGIN IMMEDIATE")

    def __exit__(self, kind, value, traceback) -> None:
        self.db.execute("COMMIT" if kind is None else "ROLLBACK")

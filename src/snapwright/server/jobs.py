"""Long work in the background: reconstructing a cloud into a new project, with progress.

A job runs in its own thread; its state (stage, fraction, result or error) is read by the HTTP
status endpoint and streamed over a WebSocket.
"""

from __future__ import annotations

import itertools
import threading
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from snapwright.errors import SnapwrightError


@dataclass
class Job:
    id: int
    kind: str
    state: str = "queued"          # queued, running, done, failed
    stage: str = ""
    fraction: float = 0.0
    started: float = field(default_factory=time.time)
    finished: float | None = None
    result: dict | None = None
    error: str | None = None
    # a snapshot at every change of stage, so that a watcher sampling the job sees every stage
    transitions: list[dict] = field(default_factory=list, repr=False, compare=False)

    def snapshot(self) -> dict:
        state = asdict(self)
        del state["transitions"]
        return state

    def enter(self, stage: str) -> None:
        if stage != self.stage:
            self.stage = stage
            self.transitions.append(self.snapshot())


class Jobs:
    def __init__(self) -> None:
        self._jobs: dict[int, Job] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    def get(self, job_id: int) -> Job | None:
        return self._jobs.get(job_id)

    def all(self) -> list[Job]:
        return list(self._jobs.values())

    def start(self, kind: str, work: Callable[[Callable[[str, float], None]], dict]) -> Job:
        """Run ``work(progress)`` in a thread; what it returns is the job's result."""
        with self._lock:
            job = Job(next(self._ids), kind)
            self._jobs[job.id] = job

        def progress(stage: str, fraction: float) -> None:
            job.fraction = max(job.fraction, min(max(fraction, 0.0), 1.0))
            job.enter(stage)

        def run() -> None:
            job.state = "running"
            try:
                job.result = work(progress)
                job.fraction, job.stage, job.state = 1.0, "done", "done"
            except SnapwrightError as exc:
                job.error, job.state = str(exc), "failed"
            except Exception as exc:   # a job must report, never take the server down
                job.error, job.state = f"internal error: {exc!r}", "failed"
                traceback.print_exc()
            finally:
                job.finished = time.time()

        threading.Thread(target=run, name=f"job-{job.id}", daemon=True).start()
        return job


def unique_path(folder: Path, stem: str, suffix: str) -> Path:
    """``folder/stem.suffix``, or with -2, -3 ... when taken."""
    candidate = folder / f"{stem}{suffix}"
    for n in itertools.count(2):
        if not candidate.exists():
            return candidate
        candidate = folder / f"{stem}-{n}{suffix}"
    raise AssertionError("unreachable")

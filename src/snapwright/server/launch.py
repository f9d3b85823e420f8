"""``snapwright serve`` in a child process on a free local port: for tests, benchmarks and scripts."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import httpx

from snapwright.errors import SnapwrightError


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@contextmanager
def running_server(project: str | os.PathLike, *options: str, timeout: float = 60.0) -> Iterator[tuple[str, int]]:
    """Serve ``project`` (with further ``snapwright serve`` options) until the block ends.

    Yields (base URL, port) once /api/health answers; raises SnapwrightError with the server's own
    messages if it exits or does not answer within ``timeout`` seconds.
    """
    port = free_port()
    with tempfile.TemporaryFile(mode="w+") as errors:
        process = subprocess.Popen([sys.executable, "-m", "snapwright.cli", "serve", os.fspath(project),
                                    "--port", str(port), *options], stdout=subprocess.DEVNULL, stderr=errors)
        try:
            base = f"http://127.0.0.1:{port}"
            deadline = time.monotonic() + timeout
            while True:
                try:
                    if httpx.get(base + "/api/health", timeout=2).status_code == 200:
                        break
                except httpx.TransportError:
                    pass
                if process.poll() is not None or time.monotonic() > deadline:
                    errors.seek(0)
                    raise SnapwrightError(f"the server did not start: {errors.read().strip()}", Path(project))
                time.sleep(0.2)
            yield base, port
        finally:
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()

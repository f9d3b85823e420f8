"""Running the real command line and the Khronos glTF validator from tests (both as child processes)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

GLTF_VALIDATOR = Path(__file__).resolve().parents[1] / ".tools" / "node_modules"


def snapwright(*args: str, cwd=None, timeout: float = 300) -> subprocess.CompletedProcess:
    """``snapwright ARGS`` in a fresh interpreter; it may fail, but never with a traceback."""
    result = subprocess.run([sys.executable, "-m", "snapwright.cli", *args], capture_output=True, text=True,
                            cwd=cwd, timeout=timeout)
    assert "Traceback" not in result.stderr, result.stderr
    return result


def gltf_validation(path: Path) -> dict:
    """The Khronos validator's report of a .gltf / .glb (installed into .tools by `make test`)."""
    assert (GLTF_VALIDATOR / "gltf-validator").is_dir(), "run `make test` (it installs the validator into .tools)"
    result = subprocess.run(["node", str(Path(__file__).with_name("validate_gltf.js")), str(path)],
                            capture_output=True, text=True, env={**os.environ, "NODE_PATH": str(GLTF_VALIDATOR)},
                            timeout=120)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)

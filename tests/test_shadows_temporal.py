"""Fast PCSS by temporal coherence (issue 8) in headless Chromium: the browser script
(web/tests/temporal.mjs) renders each scene with PCSS and with the temporal renderer in the same frames
and compares the read-back shadow values: the static city stays within 0.01 of PCSS along the camera path,
a moving shadow leaves no trail, the inner- and outer-penumbra cases of the thesis' Figs. 4.6-4.8 match
PCSS (and the broken variants they fix do not), and a moving light equals PCSS."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

WEB = Path(__file__).resolve().parents[1] / "web"
CHROMIUM = Path("/usr/bin/chromium")
TIMEOUT = 240  # s; about half a minute under SwiftShader


def require_tools() -> str:
    """Fail (never skip) with the command that provides whatever is missing."""
    missing = []
    if not (WEB / "dist" / "bench" / "temporal.html").is_file():
        missing.append("the shadow test bed is not built: cd web && npm ci && npm run build")
    if not (WEB / "node_modules" / "playwright-core").is_dir():
        missing.append("playwright-core is not installed: cd web && npm ci")
    if not CHROMIUM.is_file():
        missing.append("Chromium is missing: apt-get install -y chromium")
    node = shutil.which("node")
    if node is None:
        missing.append("node is not on PATH: install Node.js 20 or newer")
    if missing:
        pytest.fail("; ".join(missing), pytrace=False)
    return node


def test_temporal_pcss_matches_pcss_without_trails():
    node = require_tools()
    run = subprocess.run([node, str(WEB / "tests" / "temporal.mjs")], cwd=WEB, capture_output=True, text=True,
                         timeout=TIMEOUT, env={**os.environ, "WEB_DIST": str(WEB / "dist")})
    print(run.stdout)                                          # one line per check, shown with -s
    assert run.returncode == 0, f"temporal PCSS checks failed:\n{run.stdout}\n{run.stderr}"
    assert "temporal: all checks passed" in run.stdout

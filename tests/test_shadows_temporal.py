"""Fast PCSS by temporal coherence (issue 8) in headless Chromium: the browser script
(web/tests/temporal.mjs) renders each scene with PCSS and with the temporal renderer in the same frames
and compares the read-back shadow values: the static city stays within 0.01 of PCSS along the camera path,
a moving shadow leaves no trail, the inner- and outer-penumbra cases of the thesis' Figs. 4.6-4.8 match
PCSS (and the broken variants they fix do not), and a moving light equals PCSS."""

from __future__ import annotations

import os
import subprocess

from browser_tools import WEB, require_tools

TIMEOUT = 240  # s; about half a minute under SwiftShader


def test_temporal_pcss_matches_pcss_without_trails():
    node = require_tools("bench/temporal.html")
    run = subprocess.run([node, str(WEB / "tests" / "temporal.mjs")], cwd=WEB, capture_output=True, text=True,
                         timeout=TIMEOUT, env={"WEB_DIST": str(WEB / "dist"), **os.environ})   # WEB_DIST: another build
    print(run.stdout)                                          # one line per check, shown with -s
    assert run.returncode == 0, f"temporal PCSS checks failed:\n{run.stdout}\n{run.stderr}"
    assert "temporal: all checks passed" in run.stdout

"""What the browser tests need (web/dist built, playwright-core, Debian Chromium, node): each test
fails, never skips, with the command that provides whatever is missing."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

WEB = Path(__file__).resolve().parents[1] / "web"
CHROMIUM = Path(os.environ.get("CHROMIUM", "/usr/bin/chromium"))


def require_tools(page: str = "index.html") -> str:
    """The path of node, once ``page`` of the build and every tool are there; else pytest.fail."""
    missing = []
    if not (WEB / "dist" / page).is_file():
        missing.append(f"the editor build lacks {page}: cd web && npm ci && npm run build")
    for package in ("playwright-core", "pngjs"):
        if not (WEB / "node_modules" / package).is_dir():
            missing.append(f"{package} is not installed: cd web && npm ci")
    if not CHROMIUM.is_file():
        missing.append("Chromium is missing: apt-get install -y chromium")
    node = shutil.which("node")
    if node is None:
        missing.append("node is not on PATH: install Node.js 20 or newer")
    if missing:
        pytest.fail("; ".join(missing), pytrace=False)
    return node

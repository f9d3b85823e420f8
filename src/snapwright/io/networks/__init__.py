"""Photogrammetric networks (cameras, posed shots, sparse points with observations) from the
tools that make them, into :class:`snapwright.photo.network.Network`, and back.

=================  ==========================================  ==============================
format             read                                        write
=================  ==========================================  ==============================
COLMAP text        read_colmap / read_colmap_text              write_colmap_text
COLMAP binary      read_colmap / read_colmap_binary            write_colmap_binary
Bundler v0.3       read_bundler (bundle.out + list.txt)        write_bundler
Metashape XML      read_metashape (+ the cloud beside it)      write_metashape
Strecha GT         read_strecha_cameras (``*.camera``)         --
=================  ==========================================  ==============================

:func:`read_network` picks the reader from what a folder or file holds. Images are located, never
read: a shot's ``image`` is a path (or None when the file is not there).
"""

from __future__ import annotations

import os
from pathlib import Path

from snapwright.errors import SnapwrightError
from snapwright.io.networks.bundler import read_bundler, write_bundler
from snapwright.io.networks.colmap import (colmap_folder, read_colmap, read_colmap_binary, read_colmap_text,
                                           write_colmap_binary, write_colmap_text)
from snapwright.io.networks.metashape import is_metashape_xml, read_metashape, write_metashape
from snapwright.io.networks.strecha import read_strecha_camera, read_strecha_cameras
from snapwright.photo.network import Network

__all__ = ["read_network", "network_kind", "read_colmap", "read_colmap_text", "read_colmap_binary",
           "write_colmap_text", "write_colmap_binary", "read_bundler", "write_bundler", "read_metashape",
           "write_metashape", "read_strecha_camera", "read_strecha_cameras"]


def network_kind(path: str | os.PathLike) -> tuple[str, Path] | None:
    """("colmap" | "bundler" | "metashape" | "strecha", the path to read) for what ``path`` holds,
    or None when it holds no network."""
    path = Path(path)
    if path.is_file():
        name = path.name.lower()
        if name in ("cameras.txt", "images.txt", "points3d.txt", "cameras.bin", "images.bin", "points3d.bin"):
            return ("colmap", path.parent) if colmap_folder(path.parent) else None
        if path.suffix.lower() == ".out":
            return "bundler", path
        if path.suffix.lower() == ".xml" and is_metashape_xml(path):
            return "metashape", path
        if name.endswith(".camera"):
            return "strecha", path.parent
        return None
    if not path.is_dir():
        return None
    if colmap_folder(path):
        return "colmap", path
    for bundle in (path / "bundle.out", path / "bundle" / "bundle.out"):
        if bundle.is_file():
            return "bundler", bundle
    xmls = [p for p in sorted(path.glob("*.xml")) if is_metashape_xml(p)]
    if len(xmls) == 1:
        return "metashape", xmls[0]
    if xmls:
        raise SnapwrightError(f"holds {len(xmls)} Agisoft camera XML files; name the one to read", path)
    if any(path.glob("*.camera")):
        return "strecha", path
    return None


def read_network(path: str | os.PathLike, *, images: str | os.PathLike | None = None) -> Network:
    """The network at ``path``: a COLMAP model folder (text or binary, also ``sparse/`` or
    ``sparse/0`` under it), a Bundler bundle.out (or its folder), a Metashape camera XML (or a
    folder with one), or a folder of Strecha ``.camera`` files."""
    path = Path(path)
    if not path.exists():
        raise SnapwrightError("no such file or folder", path)
    found = network_kind(path)
    if found is None:
        raise SnapwrightError("holds no photogrammetric network: expected a COLMAP model (cameras, images, "
                              "points3D .txt or .bin), a Bundler bundle.out with list.txt, an Agisoft Metashape "
                              "camera XML or Strecha .camera files", path)
    kind, target = found
    if kind == "colmap":
        return read_colmap(target, images=images)
    if kind == "bundler":
        return read_bundler(target)
    if kind == "metashape":
        return read_metashape(target, images=images)
    return read_strecha_cameras(target, images=images)

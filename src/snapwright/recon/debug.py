"""Pictures of each reconstruction stage, so a user can see where the pipeline went wrong.

``segments.png``: the points coloured by segment (unclaimed grey), seen from
above and from the front.  ``polygons/segment_NNN.png``: per segment, in its
plane, the inlier points, the alpha-shape boundary and the straightened polygon.
``model.png``: the snapped model from two corners, open (boundary or non-manifold) edges in red.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from snapwright.io.pointcloud import PointCloud  # noqa: E402

MAX_POINTS = 200_000


def _palette(count: int) -> np.ndarray:
    return plt.get_cmap("tab20")(np.arange(max(count, 1)) % 20)


def draw_segments(cloud: PointCloud, segments: np.ndarray, path: Path, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    index = np.arange(len(cloud)) if len(cloud) <= MAX_POINTS else rng.choice(len(cloud), MAX_POINTS, replace=False)
    points, labels = cloud.points[index], segments[index]
    colors = np.where(labels[:, None] >= 0, _palette(segments.max() + 1)[labels.clip(min=0)], [0.75, 0.75, 0.75, 1])
    figure, axes = plt.subplots(1, 2, figsize=(14, 7))
    for ax, (a, b, title) in zip(axes, ((0, 1, "top (x, y)"), (0, 2, "front (x, z)"))):
        order = np.argsort(points[:, 2 if b == 1 else 1] * (1 if b == 1 else -1))
        ax.scatter(points[order, a], points[order, b], s=0.5, c=colors[order], linewidths=0)
        ax.set_aspect("equal")
        ax.set_title(f"segments, {title}: {segments.max() + 1} segments, {np.sum(segments < 0):,} unclaimed")
    figure.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(figure)


def draw_polygons(segment: int, flat: np.ndarray, boundaries: list, polygons: list, path: Path) -> None:
    """flat: (n, 2) inliers in the plane; boundaries: shapely polygons; polygons: (k, 2) rings (outlines, holes)."""
    figure, ax = plt.subplots(figsize=(8, 8))
    ax.scatter(flat[:, 0], flat[:, 1], s=0.6, c="#9aa4b1", linewidths=0, label="inliers")
    rings = [ring for shape in boundaries for ring in (shape.exterior, *shape.interiors)]
    for i, ring in enumerate(rings):
        xy = np.asarray(ring.coords)
        ax.plot(xy[:, 0], xy[:, 1], color="#e07b39", lw=0.8, label="alpha-shape boundary" if i == 0 else None)
    for i, ring in enumerate(polygons):
        xy = np.vstack([ring, ring[:1]])
        ax.plot(xy[:, 0], xy[:, 1], color="#1f4e9c", lw=2, marker="o", ms=4,
                label="straightened polygon" if i == 0 else None)
    ax.set_aspect("equal")
    ax.set_title(f"segment {segment}: {len(flat):,} inlier samples, {len(polygons)} polygon ring(s)")
    ax.legend(loc="upper right", fontsize=8)
    figure.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(figure)


def draw_model(mesh, path: Path) -> None:
    """The snapped model from two corners, faces shaded by their group, open edges in red."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    from snapwright.geometry import edge_use_counts

    counts = edge_use_counts(mesh)
    open_edges = [mesh.vertices[list(edge)] for edge, used in counts.items() if used != 2]
    names = sorted(set(mesh.groups))
    colors = plt.get_cmap("Set3")(np.arange(max(len(names), 1)) % 12)   # pale: red is for open edges
    face_colors = [colors[names.index(g)] for g in mesh.groups]
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    figure = plt.figure(figsize=(14, 7))
    for k, azimuth in enumerate((-60, 120)):
        ax = figure.add_subplot(1, 2, k + 1, projection="3d")
        ax.add_collection3d(Poly3DCollection([mesh.vertices[f] for f in mesh.faces], facecolors=face_colors,
                                             edgecolors=(0.2, 0.2, 0.2, 1), linewidths=0.4, alpha=0.85))
        if open_edges:
            ax.add_collection3d(Line3DCollection(open_edges, colors="red", linewidths=2.5))
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(np.maximum(hi - lo, 1e-9))
        ax.view_init(elev=25, azim=azimuth)
        ax.set_title(f"model: {len(set(mesh.objects))} polygons, {len(open_edges)} open edges (red)")
    figure.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(figure)

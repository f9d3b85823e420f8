"""What is in a file: counts, extent, spacing and attributes of a cloud or a model."""

from __future__ import annotations

from collections import Counter

import numpy as np
from scipy.spatial import cKDTree

from snapwright.evaluate.watertight import watertightness
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud

SPACING_SAMPLE = 100_000


def mean_spacing(points: np.ndarray, sample: int = SPACING_SAMPLE, seed: int = 0,
                 tree: cKDTree | None = None) -> float:
    """Mean distance from a point to its nearest neighbour (estimated on up to ``sample`` points).

    ``tree`` is a KD-tree of ``points`` when the caller has one.
    """
    if len(points) < 2:
        return 0.0
    tree = tree if tree is not None else cKDTree(points)
    rng = np.random.default_rng(seed)
    probe = points if len(points) <= sample else points[rng.choice(len(points), sample, replace=False)]
    distances, _ = tree.query(probe, k=2, workers=-1)   # each query on its own: results as serial
    return float(distances[:, 1].mean())


def describe(item: PointCloud | PolygonMesh) -> dict:
    """A JSON-ready summary of a cloud or a mesh."""
    lo, hi = item.bounds
    summary = {"bounds": {"min": lo.tolist(), "max": hi.tolist()}, "diagonal": float(np.linalg.norm(hi - lo))}
    if isinstance(item, PointCloud):
        summary.update(kind="point cloud", points=len(item), mean_spacing=mean_spacing(item.points),
                       normals=item.normals is not None, colors=item.colors is not None,
                       attributes={name: str(values.dtype) for name, values in item.attributes.items()})
    else:
        closed = watertightness(item)
        summary.update(kind="polygon mesh", vertices=len(item.vertices), points=len(item.vertices),
                       polygons=len(item.faces), groups=dict(Counter(item.groups)),
                       mean_spacing=mean_spacing(item.vertices),
                       boundary_edges=closed.boundary_edges, nonmanifold_edges=closed.nonmanifold_edges)
    return summary


def format_summary(path: str, summary: dict) -> str:
    """The summary as the lines ``snapwright info`` prints."""
    lo, hi = summary["bounds"]["min"], summary["bounds"]["max"]
    lines = [f"{path}: {summary['kind']}"]
    if summary["kind"] == "point cloud":
        lines.append(f"  points        {summary['points']:,}")
    else:
        lines.append(f"  vertices      {summary['vertices']:,}")
        lines.append(f"  polygons      {summary['polygons']:,}  "
                     + ", ".join(f"{g or '(no group)'}: {n}" for g, n in sorted(summary["groups"].items())))
        closed = summary["boundary_edges"] == 0 and summary["nonmanifold_edges"] == 0
        lines.append(f"  watertight    {'yes' if closed else 'no'} ({summary['boundary_edges']} boundary, "
                     f"{summary['nonmanifold_edges']} non-manifold edges)")
    lines.append("  bounds min    " + "  ".join(f"{v:.4f}" for v in lo))
    lines.append("  bounds max    " + "  ".join(f"{v:.4f}" for v in hi))
    lines.append("  size          " + "  ".join(f"{b - a:.4f}" for a, b in zip(lo, hi))
                 + f"   (diagonal {summary['diagonal']:.4f})")
    lines.append(f"  mean spacing  {summary['mean_spacing']:.6g}")
    if summary["kind"] == "point cloud":
        lines.append(f"  normals       {'yes' if summary['normals'] else 'no'}")
        lines.append(f"  colours       {'yes' if summary['colors'] else 'no'}")
        others = ", ".join(f"{k} ({v})" for k, v in summary["attributes"].items()) or "none"
        lines.append(f"  attributes    {others}")
    return "\n".join(lines)

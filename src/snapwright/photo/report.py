"""What ``snapwright network info`` prints: counts, reprojection errors, a check of conventions.

The mean reprojection error is COLMAP's figure: the mean over points of each point's mean error
over its track (what COLMAP's ``ComputeMeanReprojectionError`` and the SOURCE.md files of
../shared/data give); the mean over all observations is reported beside it. The convention checks:

- ``in_front``: the share of observations whose point lies in front of the observing camera (a
  camera looking the wrong way, as Bundler's -z camera read as COLMAP's, gives about 0);
- ``pixel_origin``: the mean error with the observations moved by half a pixel either way (the
  top-left pixel centre at (0, 0) or (1, 1) instead of (0.5, 0.5)); a markedly better fit under a
  shifted origin means the intrinsics and the observations disagree on the convention.
"""

from __future__ import annotations

import numpy as np

from snapwright.photo.network import Network

#: a shifted pixel origin is reported when it lowers the mean observation error this much
SHIFT_GAIN = 0.9
SHIFT_MINIMUM_PX = 0.05


def network_report(network: Network) -> dict:
    """A JSON-ready summary of ``network`` (see the module notes)."""
    cameras = network.cameras
    report: dict = {
        "source": network.source,
        "shots": len(network.shots),
        "points": int(len(network.points)),
        "observations": int(sum(len(seen) for seen in network.observations)),
        "cameras": [{"id": c.id, "model": c.model, "width": c.width, "height": c.height,
                     "params": [float(p) for p in c.params]} for c in sorted(cameras.values(), key=lambda c: c.id)],
        "images_found": sum(shot.image is not None for shot in network.shots.values()),
        "reprojection_px": {"mean": None, "max": None, "median": None, "mean_per_observation": None},
        "conventions": {},
        "warnings": [],
    }
    if report["observations"] == 0:
        report["warnings"].append("the network has no observations: reprojection errors cannot be computed")
        return report
    errors = network.reprojection_errors()
    per_point = network.point_errors()
    per_point = per_point[np.isfinite(per_point)]
    report["reprojection_px"] = {"mean": float(per_point.mean()), "max": float(errors.max()),
                                 "median": float(np.median(per_point)),
                                 "mean_per_observation": float(errors.mean())}
    in_front = float((network.depths() > 0).mean())
    shifted = {f"{offset:+.1f}": float(network.reprojection_errors(offset=offset).mean()) for offset in (-0.5, 0.5)}
    best = min(shifted, key=shifted.get)
    report["conventions"] = {"in_front": in_front,
                             "pixel_origin": {"as_read": float(errors.mean()), **shifted}}
    if in_front < 0.99:
        report["warnings"].append(f"only {100 * in_front:.1f}% of the observed points lie in front of the "
                                  f"cameras that see them: a camera convention (looking along +z, y down) "
                                  f"is probably wrong")
    if shifted[best] < SHIFT_GAIN * errors.mean() and errors.mean() - shifted[best] > SHIFT_MINIMUM_PX:
        report["warnings"].append(f"the observations fit better with the pixel origin moved by {best} px "
                                  f"({shifted[best]:.3f} px against {errors.mean():.3f} px): the intrinsics "
                                  f"and the observations disagree on where pixel centres lie")
    return report


def format_network_report(report: dict) -> str:
    """The report as aligned text lines."""
    def number(value) -> str:
        return "-" if value is None else f"{value:.3f}"

    error = report["reprojection_px"]
    lines = [f"{'network':14s} {report['source']}",
             f"{'shots':14s} {report['shots']} ({report['images_found']} with their image at hand)",
             f"{'points':14s} {report['points']:,}",
             f"{'observations':14s} {report['observations']:,}"]
    for camera in report["cameras"][:5]:
        lines.append(f"{'camera ' + str(camera['id']):14s} {camera['model']} {camera['width']} x {camera['height']}  "
                     + " ".join(f"{p:.6g}" for p in camera["params"]))
    if len(report["cameras"]) > 5:
        lines.append(f"{'':14s} ... {len(report['cameras']) - 5} more cameras")
    lines.append(f"{'reprojection':14s} mean {number(error['mean'])} px (per point), "
                 f"max {number(error['max'])} px, median {number(error['median'])} px, "
                 f"mean per observation {number(error['mean_per_observation'])} px")
    conventions = report["conventions"]
    if conventions:
        origin = conventions["pixel_origin"]
        lines.append(f"{'conventions':14s} {100 * conventions['in_front']:.1f}% of observations in front of their "
                     f"camera; mean error with the pixel origin as read {origin['as_read']:.3f} px, shifted "
                     f"-0.5 px {origin['-0.5']:.3f}, +0.5 px {origin['+0.5']:.3f}")
    lines += [f"{'warning':14s} {warning}" for warning in report["warnings"]]
    return "\n".join(lines)

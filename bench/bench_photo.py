"""Photo sketching speed on 12-megapixel shots (issue 10; thesis 6.4.2, 6.5.2).

1. LSD (``detect_segments``) on a 4000 x 3000 photo, full size and at scale 0.5.
2. Edge snapping of a four-corner sketch (corners off by up to 10 px) against all segments of the
   photo (``snap_sketch`` with prepared segments, as the editor keeps them per shot), on the
   segments alone and with the photo (lines refined onto its intensity steps, as the editor does).
3. Scoring 200 planar segments (``score_segments``, h = m r / n with splats) for a sketch on a
   12-megapixel shot: a 40 m x 12 m facade in 20 x 10 patches, each its own segment of 500 points
   (100,000 points), seen whole from 30 m; sketches covering a window, half the facade and all of it.
   ``prepare_segment_cloud`` (grouping, nearest-neighbour spacing) runs once per cloud and is timed
   apart.
4. Suggestions (``suggest_polygons``): the window snapped in the front shot, its provisional depth
   10% off, repositioned in a 12-megapixel neighbour shot 3 m to the side, without and with the
   placements refined on the photo; and, as a load test, the same source polygon against the
   upscaled Sceaux photo and its ~16,000 segments.

Photos: the synthetic wall of ``tests/photo_scene.py`` rendered at 4000 x 3000, and, when
../shared/data/sceaux_castle/images exists, its first photo (2832 x 2128) upscaled to 4000 x 3000.

    .venv/bin/python bench/bench_photo.py [--repeat 50]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from photo_scene import front_shot, look_at, perturbed, pinhole, render, window_corners  # noqa: E402
from snapwright.photo.lines import detect_segments  # noqa: E402
from snapwright.photo.single_shot import prepare_segment_cloud, score_segments  # noqa: E402
from snapwright.photo.sketch import prepare_segments, snap_sketch  # noqa: E402
from snapwright.photo.suggest import provisional_corners, suggest_polygons  # noqa: E402

SCEAUX = ROOT.parent / "shared" / "data" / "sceaux_castle" / "images"
SIZE = (4000, 3000)


def timed(function, repeat: int) -> tuple[float, float, float]:
    """Median and 95th percentile of the wall-clock time and median CPU time of this process, in
    milliseconds (on a shared machine the CPU time is the steadier figure)."""
    function()
    times, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        function()
        times.append(1000.0 * (time.perf_counter() - start))
        cpu.append(1000.0 * (time.process_time() - start_cpu))
    return float(np.median(times)), float(np.percentile(times, 95)), float(np.median(cpu))


def lsd_rows(name: str, image: np.ndarray) -> np.ndarray:
    start = time.perf_counter()
    segments = detect_segments(image)
    full = time.perf_counter() - start
    start = time.perf_counter()
    half = detect_segments(image, 0.5)
    halved = time.perf_counter() - start
    print(f"| LSD, {name} | {len(segments)} segments (scale 0.5: {len(half)}) | {full * 1000:.0f} ms | "
          f"scale 0.5: {halved * 1000:.0f} ms | |")
    return segments


def snap_row(name: str, sketch: np.ndarray, segments: np.ndarray, truth: np.ndarray | None, repeat: int,
             photo: np.ndarray) -> None:
    """Snapping on the segments alone (the code path as before the photo refinement) and with the
    photo (the editor's case), one after the other."""
    prepared = prepare_segments(segments)
    for label, image in (("", None), (", with the photo", photo)):
        median, p95, cpu = timed(lambda: snap_sketch(sketch, prepared, SIZE, image=image), repeat)
        result = snap_sketch(sketch, prepared, SIZE, image=image)
        error = "" if truth is None else f", worst corner {np.hypot(*(result.corners - truth).T).max():.2f} px"
        print(f"| snapping{label}, {name} ({len(segments)} segments) | {int(result.snapped.sum())}/4 edges snapped"
              f"{error} | {median:.2f} ms | {p95:.2f} ms | {cpu:.2f} ms |")


def facade_cloud(seed: int = 0):
    """200 patch segments of a 40 m x 12 m facade (y = 0), 500 points each, slightly staggered."""
    rng = np.random.default_rng(seed)
    points, labels, planes = [], [], []
    for i in range(20):
        for j in range(10):
            depth = rng.uniform(-0.05, 0.05)
            patch = np.column_stack([2.0 * i + rng.uniform(0, 2.0, 500), np.full(500, depth),
                                     1.2 * j + rng.uniform(0, 1.2, 500)])
            points.append(patch + rng.normal(0, 0.003, (500, 1)) * [0, 1, 0])
            labels.append(np.full(500, len(planes)))
            planes.append([0.0, -1.0, 0.0, -depth])
    return np.concatenate(points), np.concatenate(labels), np.array(planes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=50)
    args = parser.parse_args()
    camera = pinhole(*SIZE, focal=3400.0)

    print("| case | outcome | wall median | wall p95 | CPU median |")
    print("|---|---|---:|---:|---:|")
    shot = front_shot(camera=camera)
    synthetic = render(shot)
    segments = lsd_rows("synthetic wall 4000 x 3000", synthetic)
    truth, _ = shot.project(window_corners(0))
    snap_row("synthetic wall", perturbed(truth, 10.0, 1), segments, truth, args.repeat, synthetic)
    if SCEAUX.is_dir():
        photo = cv2.imread(str(sorted(SCEAUX.glob("*.JPG"))[0]))
        big = cv2.resize(photo, SIZE, interpolation=cv2.INTER_CUBIC)
        real = lsd_rows("Sceaux 100_7100 upscaled to 4000 x 3000", big)
        # a rectangle whose top edge is the longest horizontal segment near the middle
        d = real[:, 2:] - real[:, :2]
        length = np.hypot(d[:, 0], d[:, 1])
        middle = 0.5 * (real[:, :2] + real[:, 2:])
        level = (np.abs(d[:, 1]) < 0.05 * length) & (np.abs(middle[:, 0] - SIZE[0] / 2) < SIZE[0] / 4)
        top = real[np.flatnonzero(level)[np.argmax(length[level])]]
        x0, x1 = sorted((top[0], top[2]))
        y = 0.5 * (top[1] + top[3])
        sketch = np.array([[x0, y + 300.0], [x1, y + 300.0], [x1, y], [x0, y]])
        snap_row("Sceaux upscaled", perturbed(sketch, 10.0, 2), real, None, args.repeat, big)

    # suggestions in a 12-megapixel neighbour
    sketch = snap_sketch(perturbed(truth, 10.0, 1), prepare_segments(segments), SIZE).corners
    _, depth = shot.project(window_corners(0))
    guess = provisional_corners(shot, sketch, 1.1 * float(depth.mean()))
    neighbour = front_shot(3.0, camera=camera, shot_id=2)
    neighbour_image = render(neighbour, seed=3)
    neighbour_segments = prepare_segments(detect_segments(neighbour_image))
    expected, _ = neighbour.project(window_corners(0))
    for refine in (False, True):            # the placements refined on the photo (suggest.py, step 7) or not
        run = lambda: suggest_polygons(shot, synthetic, sketch, guess, neighbour, neighbour_image, neighbour_segments,
                                       refine=refine)
        median, p95, cpu = timed(run, max(5, args.repeat // 5))
        found = run()
        error = np.hypot(*(found[0].corners - expected).T).max() if found else float("nan")
        print(f"| suggestions, synthetic neighbour ({len(neighbour_segments.lines)} segments)"
              f"{', refined on the photo' if refine else ''} | {len(found)} candidates, top one {error:.2f} px from "
              f"the truth | {median:.1f} ms | {p95:.1f} ms | {cpu:.1f} ms |")
    if SCEAUX.is_dir():
        real_segments = prepare_segments(real)
        run = lambda: suggest_polygons(shot, synthetic, sketch, guess, neighbour, big, real_segments)
        median, p95, cpu = timed(run, max(5, args.repeat // 5))
        print(f"| suggestions, load test: Sceaux upscaled as the target ({len(real)} segments) | "
              f"{len(run())} candidates | {median:.1f} ms | {p95:.1f} ms | {cpu:.1f} ms |")

    points, labels, planes = facade_cloud()
    start = time.perf_counter()
    cloud = prepare_segment_cloud(points, labels, planes)
    print(f"| prepare_segment_cloud (once per cloud) | 200 segments, {len(points)} points | "
          f"{(time.perf_counter() - start) * 1000:.0f} ms | | |")
    facade_shot = look_at([20.0, -30.0, 6.0], [20.0, 0.0, 6.0], camera)
    cases = {"a window (2 m x 1.5 m)": [[9.0, 0, 4.0], [11.0, 0, 4.0], [11.0, 0, 5.5], [9.0, 0, 5.5]],
             "half the facade": [[0.0, 0, 0.0], [20.0, 0, 0.0], [20.0, 0, 12.0], [0.0, 0, 12.0]],
             "the whole facade": [[0.0, 0, 0.0], [40.0, 0, 0.0], [40.0, 0, 12.0], [0.0, 0, 12.0]]}
    for name, corners in cases.items():
        sketch, _ = facade_shot.project(np.array(corners))
        for occlusion in (True, False):
            median, p95, cpu = timed(lambda: score_segments(facade_shot, sketch, cloud, occlusion=occlusion),
                                     max(5, args.repeat // 5))
            scores = score_segments(facade_shot, sketch, cloud, occlusion=occlusion)
            print(f"| scoring 200 segments, sketch of {name}{'' if occlusion else ', occlusion off'} | "
                  f"{int(np.sum(scores.m > 0))} segments seen, best h {scores.h.max():.3f} | "
                  f"{median:.1f} ms | {p95:.1f} ms | {cpu:.1f} ms |")


if __name__ == "__main__":
    main()

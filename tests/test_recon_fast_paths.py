"""Phase 1's fast paths give exactly what their plain definitions give (issue 4: a house in <= 2 s)."""

from __future__ import annotations

import threading

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import spsolve
from scipy.spatial import Delaunay, cKDTree
from threadpoolctl import threadpool_info

from snapwright.io.pointcloud import PointCloud
from snapwright.io.voxel import voxel_thin
from snapwright.recon.boundary import _mean_spacing
from snapwright.recon.normals import _nearest_support
from snapwright.recon.pipeline import one_blas_thread
from snapwright.recon.planes import median_last
from snapwright.recon.ransac import SCORE_BLOCK, Alive, RansacSettings, _score
from snapwright.recon.straighten import StraightenSettings, forward_search, neighbour_pairs, smooth_normals
from snapwright.summary import mean_spacing


def test_median_by_one_partition_is_numpy_median():
    rng = np.random.default_rng(0)
    for length in (1, 2, 7, 2000, 2001):
        values = rng.normal(size=(5, length))
        assert np.array_equal(median_last(values), np.median(values, axis=-1))
        assert median_last(values[0]) == np.median(values[0])


def test_spacing_read_off_the_triangulation_is_the_kd_tree_spacing():
    rng = np.random.default_rng(1)
    flat = rng.uniform(-30, 30, (3000, 2)) + [5e5, 4e6]   # georeferenced coordinates
    for points in (flat, np.vstack([flat, flat[:10]])):   # coincident points: the tree decides
        simplices = Delaunay(points).simplices
        a, b, c = (points[simplices[:, k]] for k in range(3))
        sides = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1))
        assert _mean_spacing(points, simplices, sides) == mean_spacing(points)


def test_bounded_nearest_support_search_finds_the_nearest():
    rng = np.random.default_rng(2)
    points = rng.uniform(0, 10, (20000, 3))
    support = voxel_thin(PointCloud(points), 0.5).points
    _, expected = cKDTree(support).query(points, k=1)
    assert np.array_equal(_nearest_support(support, points, 0.5), expected)
    # a bound too small for every point: all are searched again without it
    assert np.array_equal(_nearest_support(support, points, 1e-6), expected)


def test_blockwise_scores_and_inlier_tests_count_what_the_definition_counts():
    rng = np.random.default_rng(3)
    points = rng.uniform(-5, 5, (2 * SCORE_BLOCK + 77, 3)) * [1, 1, 0.05]
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1)) + rng.normal(0, 0.3, (len(points), 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    directions = rng.normal(size=(40, 3)) + [0, 0, 4]
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    planes = np.column_stack([directions, rng.uniform(-0.1, 0.1, 40)])
    settings = RansacSettings(epsilon=0.05, cluster_epsilon=0.5, min_points=10)
    near = np.abs(points @ planes[:, :3].T - planes[:, 3]) < settings.epsilon
    agree = np.abs(normals @ planes[:, :3].T) >= settings.normal_threshold
    assert np.array_equal(_score(planes, points, normals, settings), (near & agree).sum(axis=0))
    index = np.flatnonzero(rng.random(len(points)) < 0.7)
    alive = Alive(index, points, normals)
    for k in range(len(planes)):
        assert np.array_equal(alive.inliers(planes[k], settings), index[(near & agree)[index, k]])


def test_vectorised_neighbour_pairs_and_laplacian_match_their_definitions():
    rng = np.random.default_rng(4)
    angle = np.sort(rng.uniform(0, 2 * np.pi, 300))
    ring = np.column_stack([4 * np.cos(angle), 2 * np.sin(angle)]) + rng.normal(0, 0.02, (300, 2))
    member, window = forward_search(ring, 0.6)
    rows, cols = np.nonzero(member)
    directed = {(p, q) for p, q in zip(rows.tolist(), window[rows, cols].tolist()) if p != q}
    pairs = neighbour_pairs(member, window)
    mutual = sorted((p, q) for p, q in directed if p < q and (q, p) in directed)
    assert [tuple(pair) for pair in pairs.tolist()] == mutual
    # one re-weighted solve of E1 by the plain sparse algebra (D - W + lambda I)
    settings = StraightenSettings(d_max=0.6, iterations=1)
    normals0 = np.column_stack([np.cos(angle), np.sin(angle)])
    normals, _ = smooth_normals(normals0, pairs, settings)
    cosine = np.clip(np.einsum("ij,ij->i", normals0[pairs[:, 0]], normals0[pairs[:, 1]]), -1, 1)
    weights = np.exp(-(np.arccos(cosine) / np.radians(settings.sigma_degrees)) ** 2)
    count = len(ring)
    ends = (np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]])
    w = sparse.coo_matrix((np.r_[weights, weights], ends), shape=(count, count))
    laplacian = sparse.diags(np.asarray(w.sum(axis=1)).ravel()) - w
    system = (laplacian + settings.lam * sparse.identity(count)).tocsc()
    solved = np.column_stack([spsolve(system, settings.lam * normals0[:, k]) for k in range(2)])
    assert np.array_equal(normals, solved / np.linalg.norm(solved, axis=1, keepdims=True))


def _blas_threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


def test_blas_runs_on_one_thread_while_a_reconstruction_runs_and_is_given_back():
    before = _blas_threads()
    seen = {}

    def job(name):
        with one_blas_thread():
            seen[name] = _blas_threads()
        seen[name + " after"] = _blas_threads()

    job("main")
    worker = threading.Thread(target=job, args=("worker",))   # a server job's thread
    worker.start()
    worker.join()
    assert seen["main"] == seen["worker"] == [1] * len(before)
    assert seen["main after"] == seen["worker after"] == before

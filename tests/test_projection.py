"""Distances to the input surface: exact even where a greedy walk stops on the wrong side."""

from __future__ import annotations

import numpy as np

from meshlab_smooth.surface.projection import InputSurface, closest_point_triangle


def _brute_force(P, V, F):
    return np.array([min(np.sqrt(closest_point_triangle(*p, V, *f)[3]) for f in F) for p in P])


def _plate():
    """A finely triangulated bottom sheet (z = 0) under a top sheet of two large triangles
    (z = 0.1), as in a CAD plate: points over the top are nearest to bottom vertices, whose
    faces a greedy walk never leaves."""
    g = np.linspace(-5.0, 5.0, 11)
    X, Y = np.meshgrid(g, g)
    bottom = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    F = []
    for i in range(10):
        for j in range(10):
            a = 11 * i + j
            F += [[a, a + 11, a + 1], [a + 1, a + 11, a + 12]]
    top = np.array([[-5, -5, 0.1], [5, -5, 0.1], [5, 5, 0.1], [-5, 5, 0.1]])
    n = len(bottom)
    F += [[n, n + 1, n + 2], [n, n + 2, n + 3]]
    return np.r_[bottom, top], np.array(F, np.int64)


def test_distances_on_a_thin_plate_match_brute_force():
    V, F = _plate()
    rng = np.random.default_rng(0)
    P = np.c_[rng.uniform(-6, 6, (300, 2)), rng.uniform(-0.3, 0.4, 300)]
    d = InputSurface(V, F).distances(P)
    ref = _brute_force(P, V, F)
    np.testing.assert_allclose(d, ref, rtol=1e-12, atol=1e-12)
    above = (P[:, 2] > 0.1) & (np.abs(P[:, :2]) < 4.0).all(axis=1)
    assert above.sum() > 20 and np.allclose(d[above], P[above, 2] - 0.1)  # the top, not the bottom


def _bumpy_patch(seed, n=13):
    """A height field over [-1, 1]^2 with random bumps and a sharp ridge (x = 0.1 |y|), as a mesh."""
    rng = np.random.default_rng(seed)
    g = np.linspace(-1.0, 1.0, n)
    X, Y = np.meshgrid(g, g)
    X = X + rng.uniform(-0.3, 0.3, X.shape) * (g[1] - g[0]) * (np.abs(X) < 1) * (np.abs(Y) < 1)
    Z = 0.15 * np.maximum(0.0, 1.0 - np.abs(X - 0.1 * np.abs(Y)) / 0.3) + 0.02 * rng.standard_normal(X.shape)
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    F = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = n * i + j
            F += [[a, a + 1, a + n], [a + 1, a + n + 1, a + n]]
    return V, np.array(F, np.int64)


def test_face_check_bounds_both_ways_over_creases():
    """face_distance_nb of a large triangle with its corners on a bumpy, creased input bounds the
    distance to the input of its fixed sample points and that of every input point over it, measured
    densely (under a steep triangle the input under it need not have a vertex near it: it is reached
    through the input edges passing under the triangle's edges); its bounded check passes only what
    is within the limit."""
    from meshlab_smooth.surface.distance import barycentric_grid
    from meshlab_smooth.surface.projection import SAMPLE_WEIGHTS, face_distance_nb

    grid = barycentric_grid(8)
    checked = passed = 0
    for seed in range(6):
        V, F = _bumpy_patch(seed)
        I = InputSurface(V, F)
        rng = np.random.default_rng(100 + seed)
        normals = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        for _ in range(15):
            X = np.c_[rng.uniform(-0.7, 0.7, (3, 2)), np.ones(3)]
            P, feet, _ = I.project(X, np.full(3, I.initial_feet()[0]))
            if np.cross(P[1] - P[0], P[2] - P[0])[2] < 0:  # oriented as the input, as results are
                P, feet = P[[0, 2, 1]], feet[[0, 2, 1]]
            u, w = P[1] - P[0], P[2] - P[0]
            n = np.cross(u, w)
            if np.linalg.norm(n) < 1e-3:
                continue
            n /= np.linalg.norm(n)
            forward = I.distances(SAMPLE_WEIGHTS @ P).max()
            # input points over the triangle (their foot along its normal inside it) on input faces
            # facing its way (the far side of a thin part is not under it): |height|
            dense = np.einsum("sw,fwc->fsc", grid, V[F[normals @ n > 0]]).reshape(-1, 3)
            M = np.linalg.inv(np.c_[u, w, n])
            c = (dense - P[0]) @ M.T
            over = (c[:, 0] > 0) & (c[:, 1] > 0) & (c[:, 0] + c[:, 1] < 1) & (np.abs(c[:, 2]) < 0.5)
            backward = np.abs(c[over, 2]).max() if over.any() else 0.0
            args = (P, np.int64(0), np.int64(1), np.int64(2), feet[0], feet[1], feet[2], I.V0, I.F0, I.vptr,
                    I.vidx)
            d = face_distance_nb(*args, -1.0, I.max_steps, True)
            assert d >= max(forward, backward) - 1e-9
            limit = 0.5 * (forward + d) if d > forward else 1.01 * d
            if face_distance_nb(*args, limit, I.max_steps, True) <= limit:
                passed += 1
                assert max(forward, backward) <= limit
            checked += 1
    assert checked > 60 and passed > 0


def _segment_distance(p, a, b):
    u = b - a
    t = 0.0 if not u.any() else float(np.clip((p - a) @ u / (u @ u), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * u)))


def test_distance_to_a_degenerate_triangle_is_to_its_edges():
    """A triangle with two coincident corners (in each position) or three collinear ones is a
    segment: the closest point is on it. Before, a coincident first pair divided 0 by 0 in the
    kernel (SystemError from numba) and a collinear triangle answered with its first corner."""
    A, B, C = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 0.0]), np.array([1.0, 0.5, 0.0])
    rng = np.random.default_rng(3)
    P = np.vstack([rng.uniform(-1.0, 3.0, (200, 3)), [[1.0, 0.5, 0.2], [1.9, 1.0, 0.0]]])
    for corners in ([A, A, B], [A, B, A], [B, A, A], [A, B, C], [C, A, B]):
        V = np.array(corners)
        d = InputSurface(V, np.array([[0, 1, 2]])).distances(P)
        ref = [min(_segment_distance(p, V[i], V[(i + 1) % 3]) for i in range(3)) for p in P]
        np.testing.assert_allclose(d, ref, rtol=1e-12, atol=1e-12)

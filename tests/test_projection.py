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

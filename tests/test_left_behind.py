"""The reverse distance check: input near the triangles a change removes stays near the result."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.surface.distance import barycentric_grid
from meshlab_smooth.surface.left_behind import (faces_leave_input_behind, input_left_behind_nb,
                                                pair_hull_depth_nb)
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.topology import vertex_stars_csr


def _flip_check(P, limit, input_faces=None):
    """The flip kernel's question on quad ``P`` = (a, b, c, d): old pair (a, b, c), (b, a, d), new pair
    (c, a, d), (d, b, c), no ring; the input is the old pair unless ``input_faces`` (over ``P``)."""
    a, b, c, d = 0, 1, 2, 3
    old = np.ascontiguousarray(P[[[a, b, c], [b, a, d]]])
    new = np.ascontiguousarray(P[[[c, a, d], [d, b, c]]])
    F0 = np.array([[a, b, c], [b, a, d]] if input_faces is None else input_faces, dtype=np.int64)
    vptr, vidx = vertex_stars_csr(F0, P.shape[0])
    shift = pair_hull_depth_nb(new[0], new[1], np.int64(1), np.int64(1))
    starts = np.arange(F0.shape[0], dtype=np.int64)
    return input_left_behind_nb(old, 2, np.ascontiguousarray(P[:4]), new, 2, shift, starts, P, F0, vptr, vidx,
                                float(limit)), old, new


def _grid_excess(P, F0, old, new, limit, level=16):
    """Largest distance to the new triangles of the input points within ``limit`` of the old ones, on a
    ``level`` grid (the nodes of the kernel's subdivision are among them)."""
    W = barycentric_grid(level)
    S = np.einsum("sw,fwc->fsc", W, P[F0]).reshape(-1, 3)
    d_old = InputSurface(old.reshape(-1, 3), np.arange(6).reshape(2, 3)).distances(S)
    d_new = InputSurface(new.reshape(-1, 3), np.arange(6).reshape(2, 3)).distances(S)
    near = d_old <= limit
    return float(d_new[near].max()) if near.any() else 0.0


def test_a_bent_quad_flipped_leaves_its_ridge_behind():
    # the old diagonal ab is a ridge 1.0 above the new diagonal cd: flipping leaves it 1.0 from the new pair
    P = np.array([[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    behind, old, new = _flip_check(P, limit=0.5)
    assert behind
    assert _grid_excess(P, np.array([[0, 1, 2], [1, 0, 3]]), old, new, 0.5) > 0.5
    behind, _, _ = _flip_check(P, limit=1.2)
    assert not behind


def test_a_flat_convex_quad_leaves_nothing_behind():
    P = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    behind, old, new = _flip_check(P, limit=1e-6)
    assert not behind
    # the hull's depth of a flat convex pair is 0: every point of the old pair is on the new one
    assert pair_hull_depth_nb(new[0], new[1], np.int64(1), np.int64(1)) == pytest.approx(0.0, abs=1e-15)


def test_the_check_agrees_with_dense_sampling_on_random_quads():
    """On random bent quads, with input the old pair moved off it by up to the limit, the check says
    "left behind" exactly when a point of the input near the old pair is farther than the limit from the
    new pair on the 16 x 16 grid (its certificates are exact; at its deepest level it counts the
    grid's nodes)."""
    rng = np.random.default_rng(7)
    agree = disagree = 0
    found = 0
    for _ in range(150):
        P = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
        P += rng.normal(scale=0.15, size=P.shape)
        limit = float(rng.uniform(0.02, 0.3))
        offset = rng.normal(size=3)
        offset *= rng.uniform(0.0, 0.9) * limit / np.linalg.norm(offset)
        # the input: the old pair, moved (its own vertices 4..7)
        Q = np.vstack([P, P + offset])
        behind, old, new = _flip_check(Q, limit, input_faces=[[4, 5, 6], [5, 4, 7]])
        excess = _grid_excess(Q, np.array([[4, 5, 6], [5, 4, 7]]), old, new, limit)
        if abs(excess - limit) < 1e-9 * limit:
            continue  # a tie: either answer is right
        found += excess > limit
        if behind == (excess > limit):
            agree += 1
        else:
            disagree += 1
    assert found >= 10  # both answers occur
    assert disagree == 0, (agree, disagree)


def _fin_mesh():
    """A flat square of 2 x 2 quads and, hinged on its middle row of vertices, a fin: two faces that
    rise 0.5 over the square (a folded part of the input, as a scan's)."""
    V = np.array([[x, y, 0.0] for y in (0.0, 1.0, 2.0) for x in (0.0, 1.0, 2.0)], dtype=float)
    V = np.vstack([V, [[1.0, 1.2, 0.5]]])  # 9: the fin's tip, over the square
    F = []
    for y in range(2):
        for x in range(2):
            q = 3 * y + x
            F += [[q, q + 1, q + 4], [q, q + 4, q + 3]]
    F += [[3, 4, 9], [4, 5, 9]]
    return V, np.array(F, dtype=np.int64)


def test_a_move_away_from_a_fin_leaves_it_behind():
    V, F = _fin_mesh()
    result_F = F[:8]  # the result: the flat square; the fin is input only
    inp = InputSurface(V, F)
    feet = np.zeros(V.shape[0], dtype=np.int64)
    feet[:9] = [np.flatnonzero((F == v).any(axis=1))[0] for v in range(9)]
    limit = 0.6
    # the square is within the limit of the fin's tip (0.5 over it) before any move
    V_new = V.copy()
    faces = np.flatnonzero((result_F == 4).any(axis=1))
    assert not faces_leave_input_behind(inp, V, V_new, result_F, faces, feet, limit).any()
    # the middle vertex pulled down: the fin's tip is now 0.5 + 0.4 off the star it was near
    V_new[4, 2] = -0.4
    assert faces_leave_input_behind(inp, V, V_new, result_F, faces, feet, limit).any()
    # a small move keeps it within the limit
    V_new[4, 2] = -0.05
    assert not faces_leave_input_behind(inp, V, V_new, result_F, faces, feet, limit).any()

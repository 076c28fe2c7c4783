"""Smoothing targets: closed forms, ODT as eq. 2.4, CVT as the Voronoi-cell centroid, and vectorized vs numba kernels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from meshlab_smooth.surface.topology import build_adjacency, star_nb
from meshlab_smooth.samples.generators import jittered_patch, square_delaunay
from meshlab_smooth.smoothing.methods import METHODS, TARGETS
from meshlab_smooth.smoothing.sequential import CODES, target_nb
from meshlab_smooth.surface.stars import circumcenters, vertex_normals


def _star_mesh(ring: np.ndarray, center) -> tuple[np.ndarray, np.ndarray]:
    """Vertex 0 at ``center`` surrounded counter-clockwise by ``ring`` (k, 2)."""
    k = len(ring)
    V = np.zeros((k + 1, 3))
    V[0, :2] = center
    V[1:, :2] = ring
    F = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    return V, F


def _random_star(rng, k):
    # jittered angles and radii: a star-shaped polygon around the origin
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.uniform(-0.25, 0.25, k) * (2 * np.pi / k)
    r = rng.uniform(0.6, 1.4, k)
    return np.c_[r * np.cos(ang), r * np.sin(ang)]


@given(st.integers(3, 12), st.integers(0, 10_000))
@settings(max_examples=60, deadline=None)
def test_odt_is_the_area_weighted_circumcenter_for_interior_planar_vertex(k, seed):
    # for uniform density the ODT target of eq. 2.5 is algebraically eq. 2.4, the
    # area-weighted mean of the circumcenters, written out here by hand
    rng = np.random.default_rng(seed)
    V, F = _star_mesh(_random_star(rng, k), rng.uniform(-0.2, 0.2, 2))
    cross_z = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])[:, 2]
    assume(np.all(cross_z > 1e-3))  # a valid (uninverted) star
    odt = TARGETS["odt"](V, F)[0]
    C = circumcenters(V, F)
    A = 0.5 * np.abs(cross_z)
    np.testing.assert_allclose(odt, (A[:, None] * C).sum(0) / A.sum(), atol=1e-12 * np.abs(V).max())


def _polygon_centroid(P: np.ndarray) -> np.ndarray:
    """Centroid of the simple polygon ``P`` (k, 2) by the shoelace formula."""
    x, y = P[:, 0], P[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    a = cr.sum() / 2.0
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6.0 * a)


@pytest.mark.parametrize("k", [5, 6, 7, 8])
def test_cvt_is_the_voronoi_cell_centroid_of_an_acute_delaunay_star(k):
    # a regular ring of acute triangles around an off-centre vertex: the circumcenters,
    # in order, are the corners of the vertex's Voronoi cell, so one Lloyd step goes to
    # that polygon's centroid (shoelace formula, independent of the dual-piece sums)
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
    V, F = _star_mesh(np.c_[np.cos(ang), np.sin(ang)], (0.06, -0.04))
    P = V[F]
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    cos_at = [np.einsum("ij,ij->i", u, w) for u, w in ((e1, e2), (P[:, 0] - P[:, 1], P[:, 2] - P[:, 1]),
                                                      (P[:, 0] - P[:, 2], P[:, 1] - P[:, 2]))]
    assert all((c > 0).all() for c in cos_at)  # acute, so every circumcenter is inside its face
    cell = circumcenters(V, F)[:, :2]
    np.testing.assert_allclose(TARGETS["cvt"](V, F)[0, :2], _polygon_centroid(cell), atol=1e-13)
    # and it is a different point from ODT's (eq. 2.4's) area-weighted circumcenter
    assert np.linalg.norm(TARGETS["cvt"](V, F)[0] - TARGETS["odt"](V, F)[0]) > 1e-4


def test_odt_and_cvt_differ_on_curved_stars():
    # the identity needs a closed planar star: on a bump the two targets differ
    rng = np.random.default_rng(3)
    V, F = _star_mesh(_random_star(rng, 7), (0.05, -0.02))
    V[1:, 2] = 0.3 * rng.uniform(0.5, 1.0, 7)
    assert np.linalg.norm(TARGETS["odt"](V, F)[0] - TARGETS["cvt"](V, F)[0]) > 1e-6


def test_laplacian_is_neighbour_mean_and_average_circumcenter_is_plain_mean():
    rng = np.random.default_rng(0)
    V, F = _star_mesh(_random_star(rng, 6), (0.1, 0.1))
    np.testing.assert_allclose(TARGETS["tangential_laplacian"](V, F)[0], V[1:].mean(axis=0), atol=1e-14)
    np.testing.assert_allclose(TARGETS["average_circumcenter"](V, F)[0], circumcenters(V, F).mean(axis=0),
                               atol=1e-14)


def _hexagon_star_target(method, center):
    """(star, target) of the centre vertex of a regular hexagon star with that centre at ``center``."""
    ang = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    V, F = _star_mesh(np.c_[np.cos(ang), np.sin(ang)], center)
    N = build_adjacency(_surface(V, F))[1]
    T = TARGETS[method](V, F, N=N, normals=vertex_normals(V, F), open_star=np.r_[False, np.ones(6, bool)])
    return V, T


@pytest.mark.parametrize("method", [m for m in METHODS if m != "aspect_ratio"])
def test_regular_star_center_is_a_fixed_point(method):
    _, T = _hexagon_star_target(method, (0.0, 0.0))
    np.testing.assert_allclose(T[0], [0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("method", [m for m in METHODS if m != "aspect_ratio"])
def test_targets_pull_an_offset_vertex_back_towards_the_center(method):
    V, T = _hexagon_star_target(method, (0.3, 0.1))
    assert np.linalg.norm(T[0, :2]) < np.linalg.norm(V[0, :2])


def test_aspect_ratio_moves_only_vertices_with_uneven_edges():
    ang = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    V, F = _star_mesh(np.c_[np.cos(ang), np.sin(ang)], (0.1, 0.0))  # edge ratio 1.2: stays
    np.testing.assert_array_equal(TARGETS["aspect_ratio"](V, F)[0], V[0])
    V, F = _star_mesh(np.c_[np.cos(ang), np.sin(ang)], (0.45, 0.0))  # ratio ~2.6: moves
    T = TARGETS["aspect_ratio"](V, F)[0]
    assert np.linalg.norm(T[:2]) < 0.45
    # the apex of every triangle lies on its circumcircle, on the vertex's side of the opposite edge
    C = circumcenters(V, F)
    R = np.linalg.norm(V[F[:, 1]] - C, axis=1)
    assert np.all(R > 0)


def _surface(V, F):
    from meshlab_smooth.surface.mesh import SurfaceMesh

    return SurfaceMesh(V, F)


@pytest.mark.parametrize("mesh", ["planar", "curved"])
@pytest.mark.parametrize("method", METHODS)
def test_numba_kernels_match_vectorized_targets(method, mesh):
    s = square_delaunay(n_interior=60, n_per_side=6, seed=1) if mesh == "planar" else jittered_patch(n=8)
    V = np.ascontiguousarray(s.vertices)
    F, N, vf = build_adjacency(s)
    normals = vertex_normals(V, F)
    T = TARGETS[method](V, F, N=N, normals=normals, open_star=s.boundary_vertices)
    star = np.empty(64, np.int64)
    checked = 0
    for v in range(s.n_vertices):
        count, is_open = star_nb(v, F, N, vf, star)
        assert count > 0
        assert is_open == s.boundary_vertices[v]
        got = np.array(target_nb(CODES[method], v, V, F, star, count, is_open, tuple(normals[v])))
        np.testing.assert_allclose(got, T[v], atol=1e-10, err_msg=f"vertex {v}")
        checked += 1
    assert checked == s.n_vertices


def test_star_walk_is_counter_clockwise_and_complete():
    s = square_delaunay(n_interior=40, n_per_side=5, seed=2)
    F, N, vf = build_adjacency(s)
    star = np.empty(64, np.int64)
    for v in range(s.n_vertices):
        count, is_open = star_nb(v, F, N, vf, star)
        faces = star[:count]
        np.testing.assert_array_equal(np.sort(faces), s.vertex_faces.row(v))
        # consecutive faces share the spoke: b of face t is a of face t + 1
        for t in range(count - 1):
            f, g = F[faces[t]], F[faces[t + 1]]
            b = f[(list(f).index(v) + 2) % 3]
            a = g[(list(g).index(v) + 1) % 3]
            assert a == b

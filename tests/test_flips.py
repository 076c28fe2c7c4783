"""Delaunay edge flips: exact planar Delaunay, surface safety rules, topology invariants."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.spatial import Delaunay

from meshlab_smooth.flips.surface_flip import FlipState, flip_to_delaunay, is_delaunay, locally_delaunay_planar
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.predicates.kernels import incircle_nb
from meshlab_smooth.quality.triangle import min_angle
from meshlab_smooth.samples.generators import bumpy_torus_isosurface, square_delaunay


def _ccw(P, T):
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    cr = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    T = T.copy()
    T[cr < 0] = T[cr < 0][:, [0, 2, 1]]
    return T


def _triangle_set(T):
    return {tuple(sorted(map(int, t))) for t in T}


def _scrambled_triangulation(points: np.ndarray, rng, n_flips: int) -> SurfaceMesh:
    """A valid but non-Delaunay triangulation: Delaunay, then random convex-quad flips."""
    T = _ccw(points, Delaunay(points).simplices.astype(np.int64))
    s = SurfaceMesh(np.c_[points, np.zeros(len(points))], T)
    state = FlipState(s, planar=True)
    from meshlab_smooth.flips.surface_flip import flip_edge_nb
    from meshlab_smooth.predicates.kernels import orient2d_nb

    P = points
    for _ in range(n_flips):
        f = int(rng.integers(len(T)))
        i = int(rng.integers(3))
        g = state.N[f, i]
        if g < 0:
            continue
        F = state.F
        a, b, c = F[f, i], F[f, (i + 1) % 3], F[f, (i + 2) % 3]
        j = [k for k in range(3) if F[g, k] == b and F[g, (k + 1) % 3] == a]
        if not j:
            continue
        j = j[0]
        d = F[g, (j + 2) % 3]
        if orient2d_nb(*P[c], *P[a], *P[d]) <= 0 or orient2d_nb(*P[d], *P[b], *P[c]) <= 0:
            continue
        flip_edge_nb(f, i, j, state.mesh)
    return SurfaceMesh(s.vertices, state.F)


def _assert_topology_kept(before: SurfaceMesh, after: SurfaceMesh):
    assert after.n_vertices == before.n_vertices
    assert after.n_faces == before.n_faces
    assert after.is_manifold
    assert after.is_consistently_oriented
    assert after.euler_characteristic == before.euler_characteristic
    assert len(after.boundary_loops) == len(before.boundary_loops)
    assert len(np.unique(np.sort(after.faces, axis=1), axis=0)) == after.n_faces


def _assert_exact_delaunay(s: SurfaceMesh):
    P = s.vertices[:, :2]
    F, N = s.faces, s.face_neighbors
    for f in range(s.n_faces):
        for i in range(3):
            g = N[f, i]
            if g < 0:
                continue
            a, b, c = F[f, i], F[f, (i + 1) % 3], F[f, (i + 2) % 3]
            d = int(F[g].sum() - a - b)
            assert incircle_nb(*P[a], *P[b], *P[c], *P[d]) <= 0, f"edge {a}-{b} is not Delaunay"


@given(st.integers(8, 120), st.integers(0, 10_000))
@settings(max_examples=40, deadline=None)
def test_planar_lawson_reaches_the_exact_delaunay_triangulation(n, seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 1, size=(n, 2))
    s = _scrambled_triangulation(pts, rng, 5 * n)
    out, nflips = flip_to_delaunay(s)
    _assert_topology_kept(s, out)
    _assert_exact_delaunay(out)
    assert is_delaunay(out)
    assert len(locally_delaunay_planar(out)) == 0
    np.testing.assert_array_equal(out.vertices, s.vertices)
    # random points are in general position: the Delaunay triangulation is unique, so the
    # flips must reach Qhull's, computed by other code
    assert _triangle_set(out.faces) == _triangle_set(Delaunay(pts).simplices)


def test_scrambled_mesh_is_not_delaunay_and_flips_raise_min_angle():
    rng = np.random.default_rng(5)
    pts = rng.uniform(0, 1, size=(200, 2))
    s = _scrambled_triangulation(pts, rng, 2000)
    assert len(locally_delaunay_planar(s)) > 0
    out, nflips = flip_to_delaunay(s)
    assert nflips > 0
    assert min_angle(out.vertices, out.faces).min() > min_angle(s.vertices, s.faces).min()


def test_grid_with_cocircular_points_terminates():
    # every quad of a regular grid is cocircular: no flip is needed, none may loop
    g = np.linspace(0, 1, 6)
    x, y = np.meshgrid(g, g)
    pts = np.c_[x.ravel(), y.ravel()]
    idx = np.arange(36).reshape(6, 6)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = _ccw(pts, np.r_[np.c_[a, b, c], np.c_[a, c, d]])
    s = SurfaceMesh(np.c_[pts, np.zeros(36)], F)
    out, nflips = flip_to_delaunay(s)
    assert nflips == 0
    np.testing.assert_array_equal(out.faces, s.faces)


def test_selected_restricts_flips():
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 1, size=(150, 2))
    s = _scrambled_triangulation(pts, rng, 1500)
    sel = pts[:, 0] < 0.5
    out, _ = flip_to_delaunay(s, selected=sel)
    before = {tuple(sorted(e)) for e in s.edges.tolist()}
    after = {tuple(sorted(e)) for e in out.edges.tolist()}
    for a, b in before - after:  # every removed edge touches the selection
        assert sel[a] or sel[b]


def test_feature_edges_are_never_flipped():
    # two triangles folded 90 degrees along a-b: the edge is a feature and a crease
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.3, 0], [0.5, 0, -0.3]], float)
    F = np.array([[0, 1, 2], [1, 0, 3]])
    s = SurfaceMesh(V, F)
    out, n = flip_to_delaunay(s, planar=False)
    assert n == 0
    out, n = flip_to_delaunay(s, planar=False, dihedral_angle=179.0, feature_angle=45.0)
    assert n == 0


def test_nearly_flat_surface_pair_flips_by_opposite_angles():
    # a thin rhombus, slightly bent: alpha + beta > pi, so a-b flips to c-d
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.1, 0.01], [0.5, -0.1, 0.01]], float)
    F = np.array([[0, 1, 2], [1, 0, 3]])
    s = SurfaceMesh(V, F)
    out, n = flip_to_delaunay(s, planar=False)
    assert n == 1
    assert {tuple(sorted(f)) for f in out.faces.tolist()} == {(0, 2, 3), (1, 2, 3)}
    assert np.all(np.einsum("ij,ij->i", out.face_normals, [[0, 0, 1]] * 2) > 0)


def test_flip_never_duplicates_an_edge():
    # a tetrahedron: flipping any edge would create an existing edge
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    s = SurfaceMesh(V, F)
    out, n = flip_to_delaunay(s, planar=False, dihedral_angle=179.0)
    assert n == 0


def test_surface_flips_keep_topology_and_orientation_on_a_marching_cubes_torus():
    s = bumpy_torus_isosurface(voxel_size=0.1)
    out, n = flip_to_delaunay(s)
    assert n > 0
    _assert_topology_kept(s, out)
    from meshlab_smooth.flips.surface_flip import robust_face_normals

    ref = robust_face_normals(s.vertices, s.faces)
    # every new face's normal agrees with the input's normal there (nearest input face)
    from scipy.spatial import cKDTree

    tree = cKDTree(s.vertices[s.faces].mean(axis=1))
    _, near = tree.query(out.vertices[out.faces].mean(axis=1))
    assert np.all(np.einsum("ij,ij->i", out.face_normals, ref[near]) > 0)
    assert min_angle(out.vertices, out.faces).min() >= min_angle(s.vertices, s.faces).min()


def test_max_distance_bounds_the_change_of_the_surface():
    import pymeshlab
    from meshlab_smooth.surface.convert import to_pymeshlab

    s = bumpy_torus_isosurface(voxel_size=0.1)
    lim = 2e-4 * s.bounding_box_diagonal
    out, n = flip_to_delaunay(s, max_distance=lim)
    free, n_free = flip_to_delaunay(s)
    assert 0 < n < n_free
    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(s))
    ms.add_mesh(to_pymeshlab(out))
    h = ms.get_hausdorff_distance(sampledmesh=1, targetmesh=0, samplevert=True, sampleedge=True,
                                  sampleface=True, samplenum=20 * out.n_faces)
    assert h["max"] <= 1.2 * lim


def test_non_manifold_and_inconsistent_spots_are_held_and_the_rest_is_flipped():
    # a flat strip: quad 0-1-3-2 and quad 4-5-7-6 both have the non-Delaunay diagonal
    V = np.array([[0, 0, 0], [1, 0, 0], [0.1, 0.3, 0], [1.1, 0.3, 0],
                  [5, 0, 0], [6, 0, 0], [5.1, 0.3, 0], [6.1, 0.3, 0],
                  [0.5, 0, 1], [3, 0.15, 0], [0.5, -0.5, -1]], float)
    quads = [[0, 1, 3], [0, 3, 2], [4, 5, 7], [4, 7, 6]]
    strip = quads + [[1, 9, 3], [9, 4, 6], [3, 9, 6]]
    plain, n_plain = flip_to_delaunay(SurfaceMesh(V, strip), planar=False, dihedral_angle=179.0)
    assert n_plain == 2
    # two fins on edge 0-1 make it a "book" edge (three faces): that quad is held, the other flips
    book = SurfaceMesh(V, strip + [[1, 0, 8], [0, 1, 10]])
    assert book.nonmanifold_edges.size == 1
    out, n = flip_to_delaunay(book, planar=False, dihedral_angle=179.0)
    assert n == 1
    assert np.array_equal(out.faces[[0, 1, 7, 8]], book.faces[[0, 1, 7, 8]])
    assert np.array_equal(out.faces[[2, 3]], plain.faces[[2, 3]])
    # a face listed the other way round makes edge 4-7 inconsistent: that quad is held
    turned = SurfaceMesh(V, quads[:2] + [[4, 5, 7], [4, 6, 7]] + strip[4:])
    assert not turned.is_consistently_oriented
    out, n = flip_to_delaunay(turned, planar=False, dihedral_angle=179.0)
    assert n == 1
    assert np.array_equal(out.faces[[2, 3]], turned.faces[[2, 3]])
    assert np.array_equal(out.faces[[0, 1]], plain.faces[[0, 1]])


def test_planar_square_sample_is_already_delaunay():
    s = square_delaunay()
    assert is_delaunay(s)
    out, n = flip_to_delaunay(s)
    assert n == 0

"""TetMesh: orientation, validation, adjacency (checked against brute force)."""

import itertools
from fractions import Fraction

import numpy as np
import pytest
import trimesh

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet.mesh import LOCAL_EDGES, LOCAL_FACES, TetMesh, face_groups, orient3d, signed_volumes

# unit cube split into 6 tets around the diagonal 0-7 (Kuhn triangulation)
CUBE_P = np.array(list(itertools.product([0.0, 1.0], repeat=3)))  # id = 4x + 2y + z
CUBE_T = np.array([[0, 3, 1, 7], [0, 2, 3, 7], [0, 6, 2, 7], [0, 4, 6, 7], [0, 5, 4, 7], [0, 1, 5, 7]])
TET_P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])


def cube():
    return TetMesh(CUBE_P, CUBE_T)


@pytest.fixture(scope="module")
def ball():
    s = trimesh.creation.icosphere(2)
    return generate_tet_mesh(s.vertices, s.faces, max_volume=0.01), s


def exact_det(a, b, c, d):
    f = lambda x: [Fraction(float(t)) for t in x]  # noqa: E731
    a, b, c, d = f(a), f(b), f(c), f(d)
    u = [x - y for x, y in zip(b, a)]
    v = [x - y for x, y in zip(c, a)]
    w = [x - y for x, y in zip(d, a)]
    det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
    return (det > 0) - (det < 0)


# ----------------------------------------------------------------- orient3d
def test_orient3d_sign_convention():
    one = lambda *pts: orient3d(*(np.atleast_2d(p) for p in pts))  # noqa: E731
    assert one(*TET_P[:4]).tolist() == [1]
    assert one(TET_P[0], TET_P[2], TET_P[1], TET_P[3]).tolist() == [-1]
    assert one(TET_P[0], TET_P[1], TET_P[2], [0.3, 0.3, 0.0]).tolist() == [0]


def test_orient3d_exact_on_near_coplanar_points():
    # integer points, d an integer combination of a, b, c: exactly coplanar, but the
    # products in the float determinant exceed 2^53 and round; half get a +-1 nudge
    rng = np.random.default_rng(1)
    n = 300
    a, b, c = (rng.integers(-(2**20), 2**20, (n, 3)) for _ in range(3))
    s, t = rng.integers(-3, 4, (n, 1)), rng.integers(-3, 4, (n, 1))
    d = a + s * (b - a) + t * (c - a) + rng.integers(-1, 2, (n, 3)) * (rng.random((n, 1)) < 0.5)
    a, b, c, d = (x.astype(np.float64) * 2.0**-20 for x in (a, b, c, d))  # exact scaling
    want = np.array([exact_det(*x) for x in zip(a, b, c, d)])
    assert np.count_nonzero(want == 0) > 50
    got = orient3d(a, b, c, d)
    assert got.dtype == np.int8
    assert np.array_equal(got, want)
    naive = np.sign(np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)))
    assert np.any(naive != want)  # the float determinant alone gets some wrong


# -------------------------------------------------------------- validation
def test_orientation_fixed_and_reported():
    bad = CUBE_T.copy()
    bad[[1, 4]] = bad[[1, 4]][:, [1, 0, 2, 3]]
    m = TetMesh(CUBE_P, bad)
    assert list(m.flipped_tets) == [1, 4]
    assert np.all(m.orientation() == 1)
    assert np.all(m.signed_volumes() > 0)
    assert np.isclose(m.signed_volumes().sum(), 1.0)
    with pytest.raises(MeshInputError, match=r"2 tets are inverted.*1, 4"):
        TetMesh(CUBE_P, bad, orient="reject")


def test_zero_volume_rejected_unless_allowed():
    p = np.vstack([TET_P, [[0.25, 0.25, 0.0]]])
    t = np.array([[0, 1, 2, 3], [0, 1, 2, 4]])
    with pytest.raises(MeshInputError, match=r"1 tets have zero volume \(tet ids 1\)"):
        TetMesh(p, t)
    m = TetMesh(p, t, allow_degenerate=True, manifold_boundary="allow")
    assert list(m.degenerate_tets) == [1]
    c = m.copy()
    assert c.points is not m.points and np.array_equal(c.points, m.points)
    assert list(c.check_orientation()["degenerate"]) == [1]


def test_unreferenced_points_dropped_with_map_or_reported():
    p = np.vstack([[[9.0, 9, 9]], TET_P, [[5.0, 5, 5]]])
    m = TetMesh(p, [[1, 2, 3, 4]])
    assert m.n_points == 4
    assert list(m.point_map) == [-1, 0, 1, 2, 3, -1]
    assert list(m.unreferenced_points) == [0, 5]
    assert np.array_equal(m.points, TET_P)
    r = TetMesh(p, [[1, 2, 3, 4]], unreferenced="report")
    assert r.n_points == 6 and list(r.unreferenced_points) == [0, 5]
    assert list(r.vertex_class) == [-1, 1, 1, 1, 1, -1]


@pytest.mark.parametrize(
    "points, tets, message",
    [
        (TET_P, [[0, 1, 2, 9]], r"1 tets reference point ids outside \[0, 4\)"),
        (TET_P, [[0, 1, 1, 2]], r"1 tets repeat a vertex"),
        (np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]), [[0, 1, 2, 3]], "non-finite"),
        (TET_P, np.zeros((0, 4), int), "no tetrahedra"),
        (TET_P[:, :2], [[0, 1, 2, 3]], r"shape \(n, 3\)"),
        (TET_P, [[0, 1, 2]], r"shape \(m, 4\)"),
        (TET_P, [[0, 1, 2, 3], [0, 1, 3, 2]], "2 tets are duplicates"),
    ],
)
def test_bad_arrays(points, tets, message):
    with pytest.raises(MeshInputError, match=message):
        TetMesh(points, tets, name="probe")


def test_non_conforming_face_named():
    p = np.vstack([TET_P, [[0, 0, -1.0], [0.2, 0.2, 2.0]]])
    t = [[0, 1, 2, 3], [0, 2, 1, 4], [0, 1, 2, 5]]
    with pytest.raises(MeshInputError, match=r"1 non-conforming faces .*face \(0, 1, 2\) in tets 0, 1, 2"):
        TetMesh(p, t)


def test_overlapping_tets_on_same_side_rejected():
    p = np.vstack([TET_P, [[0.2, 0.2, 2.0]]])
    with pytest.raises(MeshInputError, match=r"same side.*\(0, 1\)"):
        TetMesh(p, [[0, 1, 2, 3], [0, 1, 2, 4]])


def test_non_manifold_boundary_edge_and_vertex():
    # two tets sharing only edge 0-1
    p = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0.2], [0.5, 0.5, 1], [0.5, -1, 0.2], [0.5, -0.5, -1.0]])
    with pytest.raises(MeshInputError, match=r"1 non-manifold boundary edges .*\(0, 1\)"):
        TetMesh(p, [[0, 1, 2, 3], [0, 1, 4, 5]])
    m = TetMesh(p, [[0, 1, 2, 3], [0, 1, 4, 5]], manifold_boundary="allow")
    assert [0, 1] in m.feature_edges(angle_deg=179.0).tolist()
    # two tets sharing only vertex 0
    q = np.vstack([TET_P, -TET_P[1:]])
    with pytest.raises(MeshInputError, match=r"1 non-manifold boundary vertices .*point ids 0\)"):
        TetMesh(q, [[0, 1, 2, 3], [0, 4, 5, 6]])
    assert list(TetMesh(q, [[0, 1, 2, 3], [0, 4, 5, 6]], manifold_boundary="allow").nonmanifold_boundary_vertices) == [0]


def test_with_points_checks_inversion():
    m = cube()
    moved = m.points.copy()
    moved[7] = [-1.0, -1.0, -1.0]
    with pytest.raises(MeshInputError, match="inverted"):
        m.with_points(moved)
    n = m.with_points(moved, check=False)
    assert len(n.check_orientation()["inverted"]) == 6
    assert n.tets is m.tets and len(n.faces) == len(m.faces)
    assert np.array_equal(m.points, CUBE_P)  # original untouched


# ---------------------------------------------------------------- adjacency
def test_local_faces_point_outward():
    p = TET_P
    for i, f in enumerate(LOCAL_FACES):
        n = np.cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]])
        assert i not in f
        assert np.dot(n, p[i] - p[f[0]]) < 0


def test_faces_and_neighbours_match_brute_force(ball):
    m, _ = ball
    owners = {}
    for t, tet in enumerate(m.tets):
        for i in range(4):
            owners.setdefault(frozenset(tet[LOCAL_FACES[i]]), []).append((t, i))
    assert len(m.faces) == len(owners)
    for t in range(m.n_tets):
        for i in range(4):
            key = frozenset(m.tets[t, LOCAL_FACES[i]])
            assert set(m.faces[m.tet_faces[t, i]]) == key
            others = [o for o, _ in owners[key] if o != t]
            assert m.tet_neighbors[t, i] == (others[0] if others else -1)
    n_boundary = sum(len(v) == 1 for v in owners.values())
    assert len(m.boundary_faces) == n_boundary
    # boundary faces point outward: divergence theorem gives the volume
    p = m.points[m.boundary_faces]
    enclosed = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6
    assert np.isclose(enclosed, m.signed_volumes().sum())
    bt, bl = m.boundary_face_tets, m.boundary_face_local
    opp = m.points[m.tets[bt, bl]]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", normal, opp - p[:, 0]) < 0)


def test_face_groups_same_with_ids_too_large_to_pack(ball):
    """Point ids past 2**20.6 cannot be packed in one int64 key: the row sort gives the same groups."""
    m, _ = ball
    small = face_groups(m.tets, with_faces=True)
    big = face_groups(m.tets + 3_000_000, with_faces=True)
    assert np.array_equal(small.order, big.order) and np.array_equal(small.ptr, big.ptr)
    assert np.array_equal(small.parity, big.parity)
    assert np.array_equal(small.faces + 3_000_000, big.faces)
    assert set(np.unique(small.counts)) == {1, 2}


def test_edges_rings_and_stars_match_brute_force(ball):
    m, _ = ball
    brute = {}
    for t, tet in enumerate(m.tets):
        for a, b in LOCAL_EDGES:
            brute.setdefault(tuple(sorted((tet[a], tet[b]))), set()).add(t)
    assert sorted(brute) == [tuple(e) for e in m.edges]
    for e, key in enumerate(map(tuple, m.edges)):
        assert set(m.edge_tets(e)) == brute[key]
    for t in range(m.n_tets):
        for k, (a, b) in enumerate(LOCAL_EDGES):
            assert tuple(m.edges[m.tet_edges[t, k]]) == tuple(sorted((m.tets[t, a], m.tets[t, b])))
    for v in range(0, m.n_points, 7):
        assert set(m.vertex_star(v)) == set(np.flatnonzero((m.tets == v).any(axis=1)))
        nb = {b if a == v else a for a, b in brute if v in (a, b)}
        assert set(m.vertex_neighbors(v)) == nb


def test_edge_ring_is_cyclic(ball):
    m, _ = ball
    interior = np.flatnonzero(~m.boundary_vertex_mask[m.edges].all(axis=1))
    boundary = np.flatnonzero(m.boundary_vertex_mask[m.edges].all(axis=1))
    for e, want_closed in [(interior[0], True), (interior[len(interior) // 2], True)]:
        ring, closed = m.edge_ring(e)
        assert closed is want_closed
        assert sorted(ring) == sorted(m.edge_tets(e))
        for t0, t1 in zip(ring, np.roll(ring, -1)):
            assert len(set(m.tets[t0]) & set(m.tets[t1])) == 3
    bedge = {tuple(x) for x in m.boundary_edges}
    e = next(i for i in boundary if tuple(m.edges[i]) in bedge)
    ring, closed = m.edge_ring(e)
    assert closed is False and sorted(ring) == sorted(m.edge_tets(e))
    for t0, t1 in zip(ring[:-1], ring[1:]):
        assert len(set(m.tets[t0]) & set(m.tets[t1])) == 3


def test_vertex_classes_and_boundary_surface(ball):
    m, s = ball
    # TetGen with Y keeps the surface: its vertices come first, in order
    assert np.array_equal(m.points[: len(s.vertices)], s.vertices)
    assert np.array_equal(m.boundary_vertices, np.arange(len(s.vertices)))
    assert len(m.interior_vertices) == m.n_points - len(s.vertices) > 0
    v, f, ids = m.boundary_surface()
    assert np.array_equal(v, m.points[ids])
    assert np.array_equal(ids[f], m.boundary_faces)
    got = {frozenset(x) for x in ids[f]}
    assert got == {frozenset(x) for x in s.faces}
    assert trimesh.Trimesh(v, f, process=False).is_watertight
    assert len(m.nonmanifold_boundary_edges) == 0 and len(m.nonmanifold_boundary_vertices) == 0


def test_feature_edges_of_cube():
    m = cube()
    assert len(m.boundary_faces) == 12
    fe = {tuple(e) for e in m.feature_edges()}
    cube_edges = {
        (i, j) for i, j in itertools.combinations(range(8), 2) if np.abs(CUBE_P[i] - CUBE_P[j]).sum() == 1
    }
    assert fe == cube_edges
    assert len(m.feature_edges(angle_deg=95.0)) == 0
    assert len(m.feature_edges(angle_deg=0.0)) == 12  # diagonals are flat: not features
    assert m.vertex_class.tolist() == [1] * 8
    assert len(m.boundary_edges) == 18


def test_feature_edges_of_smooth_ball(ball):
    m, _ = ball
    assert len(m.feature_edges()) == 0
    assert len(m.feature_edges(angle_deg=1.0)) == len(m.boundary_edges)


def test_signed_volumes_function():
    assert np.isclose(signed_volumes(TET_P, np.array([[0, 1, 2, 3]]))[0], 1 / 6)
    assert np.isclose(signed_volumes(TET_P, np.array([[0, 2, 1, 3]]))[0], -1 / 6)

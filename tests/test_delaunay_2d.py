"""2D Delaunay triangulation: against scipy/Qhull in general position, and
validity checks with the exact predicates on degenerate input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from meshlab_smooth.delaunay import delaunay_2d
from meshlab_smooth.delaunay.flips2d import flip22_2d, is_flippable_2d, is_locally_delaunay_2d
from meshlab_smooth.errors import GeometryError
from meshlab_smooth.predicates import incircle, orient2d

from _checks import assert_empty_circumballs

METHODS = ["bowyer_watson", "lawson"]


def simplex_set(t):
    return set(map(tuple, np.sort(np.asarray(t), axis=1).tolist()))


def edges_of(tris):
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    return e


def check_triangulation(points, res, constrained=False):
    """Exact validity checks; returns the triangles."""
    p = np.asarray(points, float)
    t = res.triangles
    kept = np.setdiff1d(np.arange(len(p)), res.skipped)
    assert t.dtype == np.int64 and t.ndim == 2 and t.shape[1] == 3
    # every kept point is a vertex, no skipped one is
    assert np.array_equal(np.unique(t), kept)
    # counterclockwise, exactly
    assert np.all(orient2d(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]) == 1)
    # edge manifold: each directed edge once; boundary edges on the convex hull
    e = edges_of(t)
    directed = set(map(tuple, e.tolist()))
    assert len(directed) == len(e), "a directed edge appears twice (overlap)"
    boundary = [(a, b) for a, b in directed if (b, a) not in directed]
    for a, b in boundary:
        # all points on the left of (a, b) or on its line: a hull edge
        assert np.all(orient2d(p[a], p[b], p[kept]) >= 0), f"boundary edge {(a, b)} is not on the hull"
    # Euler for a triangulation of the hull using every point: T = 2n - h - 2
    h = len({a for a, _ in boundary})
    assert len(t) == 2 * len(kept) - h - 2
    u, v = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    assert area == pytest.approx(ConvexHull(p[kept]).volume, rel=1e-9)
    if not constrained:
        assert_empty_circles(p, t, kept)
    return t


def assert_empty_circles(p, t, kept):
    """No kept point strictly inside any circumcircle (exact incircle)."""
    assert_empty_circumballs(p, t, kept, incircle, "triangle")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [3, 4, 7, 50, 3000])
def test_random_matches_scipy(method, n):
    rng = np.random.default_rng(n)
    p = rng.random((n, 2))
    res = delaunay_2d(p, method=method)
    assert simplex_set(res.triangles) == simplex_set(Delaunay(p).simplices)
    check_triangulation(p, res)
    assert res.skipped.size == 0 and res.duplicate_of.size == 0
    assert res.method == method


@pytest.mark.parametrize("order", ["brio", "hilbert", "input"])
def test_insertion_orders_agree_in_general_position(order):
    rng = np.random.default_rng(5)
    p = rng.standard_normal((800, 2)) * [1e3, 1e-3]  # anisotropic
    ref = simplex_set(Delaunay(p).simplices)
    for method in METHODS:
        assert simplex_set(delaunay_2d(p, method=method, order=order, seed=3).triangles) == ref


def _grid(nx, ny):
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    return np.stack([x.ravel(), y.ravel()], axis=1)


def _pythagorean(r=65):
    return np.array([(x, y) for x in range(-r, r + 1) for y in range(-r, r + 1) if x * x + y * y == r * r], float)


DEGENERATE = {
    "grid": lambda: _grid(17, 13),
    "grid_scaled": lambda: _grid(9, 9) * 0.1 + 1e5,
    "circle_float": lambda: np.vstack(
        [np.stack([np.cos(a), np.sin(a)], 1) for a in [np.linspace(0, 2 * np.pi, 64, endpoint=False)]] + [[[0.0, 0.0]]]
    ),
    "circle_exact": _pythagorean,
    "circle_exact_and_center": lambda: np.vstack([_pythagorean(), [[0.0, 0.0], [3.0, 4.0 - 1e-3]]]),
    "collinear_plus_one": lambda: np.vstack([np.stack([np.arange(12.0), np.zeros(12)], 1), [[5.5, 1.0]]]),
    "collinear_hull_sides": lambda: np.vstack([_grid(8, 2), [[3.5, 0.5], [8.0, 0.5]]]),
}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_sets_are_valid_delaunay(method, case):
    p = DEGENERATE[case]()
    res = delaunay_2d(p, method=method)
    check_triangulation(p, res)


@pytest.mark.parametrize("case", ["grid", "circle_exact", "circle_exact_and_center"])
def test_degenerate_result_independent_of_order_and_method(case):
    """Symbolic perturbation by lexicographic rank makes the triangulation of a
    degenerate set unique."""
    p = DEGENERATE[case]()
    ref = simplex_set(delaunay_2d(p).triangles)
    for method in METHODS:
        for order, seed in [("brio", 1), ("hilbert", 0), ("input", 0)]:
            got = delaunay_2d(p, method=method, order=order, seed=seed).triangles
            assert simplex_set(got) == ref, (method, order)
    # and independent of a permutation of the input
    perm = np.random.default_rng(0).permutation(len(p))
    got = delaunay_2d(p[perm]).triangles
    assert simplex_set(perm[got]) == ref


@pytest.mark.parametrize("method", METHODS)
def test_duplicates_are_skipped_and_reported(method):
    rng = np.random.default_rng(2)
    p = rng.random((300, 2))
    diag = np.linalg.norm(p.max(0) - p.min(0))
    extra = np.vstack([
        p[:10],                        # exact duplicates of 0..9
        p[10:20] + 1e-10 * diag,       # within 1e-8 * diag of 10..19
        p[20:25] + 1e-6 * diag,        # farther: kept
    ])
    q = np.vstack([p, extra])
    res = delaunay_2d(q, method=method)
    assert np.array_equal(res.skipped, np.arange(300, 320))
    assert np.array_equal(res.duplicate_of, np.arange(20))
    check_triangulation(q, res)
    # tolerance 0: only the exact duplicates go
    res0 = delaunay_2d(q, method=method, tolerance=0.0)
    assert np.array_equal(res0.skipped, np.arange(300, 310))
    assert np.array_equal(res0.duplicate_of, np.arange(10))
    check_triangulation(q, res0)


def test_duplicate_chain_keeps_tolerance_separation():
    # 0 and 2 are 1.5 tol apart, 1 is in between: 1 is skipped as duplicate of 0, 2 kept
    tol = 1e-8
    d = np.sqrt(2.0)  # diagonal of the unit square
    q = np.array([[0.0, 0.0], [0.75 * tol * d, 0.0], [1.5 * tol * d, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    res = delaunay_2d(q, tolerance=tol)
    assert res.skipped.tolist() == [1] and res.duplicate_of.tolist() == [0]
    check_triangulation(q, res)


# ---------------------------------------------------------------------------
# constrained segments
# ---------------------------------------------------------------------------


def _star_polygon(m, rng):
    ang = np.sort(rng.uniform(0, 2 * np.pi, m))
    rad = rng.uniform(0.4, 1.0, m)
    return np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)


def check_cdt(p, res, segments):
    t = check_triangulation(p, res, constrained=True)
    e = edges_of(t)
    und = set(map(tuple, np.sort(e, axis=1).tolist()))
    for s in res.segments.tolist():
        assert tuple(s) in und, f"segment {s} missing"
    # constrained Delaunay: every unconstrained interior edge is locally Delaunay
    cons = set(map(tuple, res.segments.tolist()))
    apex = {}
    for tri in t.tolist():
        for k in range(3):
            apex[(tri[k], tri[(k + 1) % 3])] = tri[(k + 2) % 3]
    quads = [
        (a, b, c, apex[(b, a)])
        for (a, b), c in apex.items()
        if (b, a) in apex and tuple(sorted((a, b))) not in cons
    ]
    q = np.array(quads, dtype=np.int64)
    s = incircle(p[q[:, 0]], p[q[:, 1]], p[q[:, 2]], p[q[:, 3]])
    assert np.all(s <= 0), f"edge {q[np.argmax(s), :2]} not locally Delaunay"
    return und


@pytest.mark.parametrize("method", METHODS)
def test_constrained_polygon_edges_are_recovered(method):
    rng = np.random.default_rng(8)
    poly = _star_polygon(40, rng)
    inner = rng.uniform(-0.35, 0.35, (400, 2))
    p = np.vstack([poly, inner])
    segs = np.stack([np.arange(40), (np.arange(40) + 1) % 40], 1)
    # plain Delaunay misses some polygon edges (so recovery is exercised)
    plain = set(map(tuple, np.sort(edges_of(delaunay_2d(p).triangles), axis=1).tolist()))
    assert any(tuple(sorted(s)) not in plain for s in segs.tolist())
    res = delaunay_2d(p, segments=segs, method=method)
    check_cdt(p, res, segs)
    assert simplex_set(res.segments) == simplex_set(segs)
    assert res.stats["constraint_flips"] > 0


def test_constrained_long_segments_across_random_points():
    rng = np.random.default_rng(9)
    p = np.vstack([rng.random((2000, 2)), [[0.0, 0.02], [1.0, 0.98], [0.02, 1.0], [0.98, 0.0]]])
    segs = np.array([[2000, 2001], [2002, 2003]])  # two long diagonals crossing? no: check below
    # these two cross, which must be refused
    with pytest.raises(GeometryError, match="crosses another segment"):
        delaunay_2d(p, segments=segs)
    res = delaunay_2d(p, segments=segs[:1])
    check_cdt(p, res, segs[:1])
    res = delaunay_2d(p, segments=segs[1:], method="lawson")
    check_cdt(p, res, segs[1:])


def test_segment_through_vertices_is_split():
    p = _grid(5, 5)
    res = delaunay_2d(p, segments=[[0, 24], [4, 20]])  # two diagonals meeting at vertex 12
    assert simplex_set(res.segments) == {(0, 6), (6, 12), (12, 18), (18, 24), (4, 8), (8, 12), (12, 16), (16, 20)}
    check_cdt(p, res, res.segments)


def test_segments_already_delaunay_leave_triangulation_unchanged():
    rng = np.random.default_rng(1)
    p = rng.random((500, 2))
    t = delaunay_2d(p).triangles
    segs = np.sort(edges_of(t), axis=1)[::7]
    res = delaunay_2d(p, segments=segs)
    assert simplex_set(res.triangles) == simplex_set(t)
    assert res.stats["constraint_flips"] == 0


def test_segment_endpoints_through_duplicates():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0]])
    res = delaunay_2d(p, segments=[[0, 5]])  # 5 duplicates 2
    assert res.skipped.tolist() == [5] and res.duplicate_of.tolist() == [2]
    assert simplex_set(res.segments) == {(0, 4), (2, 4)}


@pytest.mark.parametrize(
    "segs, msg",
    [
        ([[0, 9]], "outside"),
        ([[0, -1]], "outside"),
        ([[0, 0]], "coincident"),
        ([[0, 1, 2]], "shape"),
        ([[0.5, 1]], "integer"),
    ],
)
def test_bad_segments(segs, msg):
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(GeometryError, match=msg):
        delaunay_2d(p, segments=segs)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "pts, msg",
    [
        ([[0.0, 0.0], [1.0, 0.0]], "at least 3"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], "at least 3 distinct"),
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]], "collinear"),
        ([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]], "NaN or infinite"),
        ([[0.0, 0.0], [1.0, np.inf], [0.0, 1.0]], "NaN or infinite"),
        ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "shape"),
        ("abc", "numeric|shape"),
    ],
)
def test_bad_points(pts, msg):
    with pytest.raises(GeometryError, match=msg):
        delaunay_2d(pts)


def test_bad_method_and_tolerance():
    p = np.random.default_rng(0).random((10, 2))
    with pytest.raises(GeometryError, match="unknown method"):
        delaunay_2d(p, method="qhull")
    with pytest.raises(GeometryError, match="tolerance"):
        delaunay_2d(p, tolerance=-1.0)
    with pytest.raises(GeometryError, match="order"):
        delaunay_2d(p, order="random")


# ---------------------------------------------------------------------------
# the reusable edge flip
# ---------------------------------------------------------------------------


def test_flip22_on_a_quad():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.2, 1.0], [0.0, 0.8]])
    tri = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
    nbr = np.array([[-1, 1, -1], [-1, -1, 0]], dtype=np.int32)
    # edge (0, 2) is opposite slot 1 in triangle 0
    assert is_flippable_2d(pts, tri, nbr, 0, 1)
    # 3 = (0, 0.8) is inside the circle through (0,0), (1,0), (1.2,1)
    assert not is_locally_delaunay_2d(pts, tri, nbr, 0, 1)
    u = flip22_2d(tri, nbr, 0, 1)
    assert u == 1
    assert simplex_set(tri) == {(0, 1, 3), (1, 2, 3)}
    assert np.all(orient2d(pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]) == 1)
    # neighbours consistent: the shared edge (1, 3) links the two
    for t in range(2):
        for i in range(3):
            o = nbr[t, i]
            if o >= 0:
                edge = {tri[t, (i + 1) % 3], tri[t, (i + 2) % 3]}
                assert edge <= set(tri[o].tolist())
    shared = int(np.nonzero(nbr[0] == 1)[0][0])
    assert is_locally_delaunay_2d(pts, tri, nbr, 0, shared)
    assert not is_flippable_2d(pts, tri, nbr, 0, int(np.nonzero(nbr[0] == -1)[0][0]))
    flip22_2d(tri, nbr, 0, shared)  # flipping back restores the first pair
    assert simplex_set(tri) == {(0, 1, 2), (0, 2, 3)}


# ---------------------------------------------------------------------------
# the MeshSet filter
# ---------------------------------------------------------------------------


def _meshset_with(vertices, faces):
    import pymeshlab

    from meshlab_smooth.filters import MeshSet

    ms = MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(vertices, float), face_matrix=np.asarray(faces, np.int32)))
    return ms


def _fan(n):
    """A valid but far from Delaunay triangulation: a fan from vertex 0 of a convex
    polygon (random points of an ellipse: no four cocircular)."""
    ang = np.sort(np.random.default_rng(n).uniform(0, 2 * np.pi, n))
    v = np.c_[np.cos(ang), 0.6 * np.sin(ang), np.zeros(n)]
    f = np.array([[0, k, k + 1] for k in range(1, n - 1)])
    return v, f


def test_filter_planar_retriangulation_xy():
    rng = np.random.default_rng(0)
    v = np.c_[rng.random((150, 2)), np.full(150, 2.5)]
    f = Delaunay(v[:, :2]).simplices[:, [0, 2, 1]]  # clockwise: normals along -z
    ms = _meshset_with(v, f)
    out = ms.generate_delaunay_triangulation_2d()
    faces = np.asarray(ms.current_mesh().face_matrix())
    assert simplex_set(faces) == simplex_set(f)
    assert out["normal"] == [0.0, 0.0, -1.0] and out["n_triangles"] == len(f)
    # orientation of the input kept: all clockwise in xy
    assert np.all(orient2d(v[faces[:, 0], :2], v[faces[:, 1], :2], v[faces[:, 2], :2]) == -1)
    assert np.array_equal(np.asarray(ms.current_mesh().vertex_matrix()), v)


def test_filter_planar_retriangulation_tilted_and_fan():
    v, f = _fan(24)
    rot = np.linalg.qr(np.random.default_rng(1).standard_normal((3, 3)))[0]
    w = v @ rot.T + [3.0, -1.0, 2.0]
    ms = _meshset_with(w, f)
    out = ms.generate_delaunay_triangulation_2d(method="lawson")
    faces = np.asarray(ms.current_mesh().face_matrix())
    assert simplex_set(faces) == simplex_set(delaunay_2d(v[:, :2]).triangles)
    assert simplex_set(faces) != simplex_set(f)
    assert out["max_plane_distance"] < 1e-12
    # normals agree with the input fan's
    n_old = np.cross(w[f[:, 1]] - w[f[:, 0]], w[f[:, 2]] - w[f[:, 0]]).sum(0)
    n_new = np.cross(w[faces[:, 1]] - w[faces[:, 0]], w[faces[:, 2]] - w[faces[:, 0]])
    assert np.all(n_new @ n_old > 0)


def test_filter_planar_constrained_boundary_and_errors():
    from meshlab_smooth.errors import FilterError

    rng = np.random.default_rng(2)
    poly = _star_polygon(30, rng)
    inner = rng.uniform(-0.3, 0.3, (100, 2))
    v2 = np.vstack([poly, inner])
    # faces: a CDT of the polygon so its boundary is the polygon
    segs = np.stack([np.arange(30), (np.arange(30) + 1) % 30], 1)
    t = delaunay_2d(v2, segments=segs).triangles
    # keep only triangles inside the polygon (centroid test on the star polygon)
    cen = v2[t].mean(1)
    ang = np.arctan2(poly[:, 1], poly[:, 0])
    inside = []
    for c in cen:
        a = np.arctan2(c[1], c[0])
        k = np.searchsorted(np.sort(ang), a) % 30
        j = (k - 1) % 30
        o = orient2d(poly[np.argsort(ang)][j], poly[np.argsort(ang)][k], c)
        inside.append(o > 0)
    f = t[np.array(inside)]
    ms = _meshset_with(np.c_[v2, np.zeros(len(v2))], f)
    out = ms.generate_delaunay_triangulation_2d(plane="xy", constrain_boundary=True)
    faces = np.asarray(ms.current_mesh().face_matrix())
    und = set(map(tuple, np.sort(edges_of(faces), axis=1).tolist()))
    assert all(tuple(sorted(s)) in und for s in segs.tolist())
    assert out["n_constrained_edges"] >= 30
    # not planar
    w = np.c_[v2, np.zeros(len(v2))]
    w[5, 2] = 0.05
    ms = _meshset_with(w, f)
    with pytest.raises(FilterError, match="not planar"):
        ms.generate_delaunay_triangulation_2d()
    with pytest.raises(FilterError, match="not planar in the xy plane"):
        ms.generate_delaunay_triangulation_2d(plane="xy")
    # collinear vertices
    ms = _meshset_with(np.c_[np.arange(5.0), np.zeros(5), np.zeros(5)], np.zeros((0, 3)))
    with pytest.raises(FilterError, match="collinear"):
        ms.generate_delaunay_triangulation_2d()


@pytest.mark.parametrize("exp2", [-1000, -400, 400, 1020])
def test_power_of_two_scaling_gives_same_triangulation(exp2):
    """Scaling by 2**k is exact, so every predicate, the lexicographic ranks and
    hence the triangulation are unchanged, even near the float range limits."""
    rng = np.random.default_rng(4)
    p = np.round(rng.uniform(-1, 1, (400, 2)) * 2**20) / 2**20
    p = np.vstack([p, _grid(6, 6) / 8])  # some cocircular points too
    ref = delaunay_2d(p)
    got = delaunay_2d(p * 2.0**exp2)
    assert simplex_set(got.triangles) == simplex_set(ref.triangles)
    assert np.array_equal(got.skipped, ref.skipped)

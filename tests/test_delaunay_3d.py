"""3D Delaunay tetrahedralization and the reusable flip routines."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from meshlab_smooth.delaunay import delaunay_3d
from meshlab_smooth.delaunay.flips3d import (
    FLIP_22,
    FLIP_23,
    FLIP_32,
    FLIP_44,
    FLIP_NONE,
    FLIP_STUCK,
    classify_face,
    edge_ring,
    flip22,
    flip23,
    flip32,
    flip44,
)
from meshlab_smooth.errors import GeometryError
from meshlab_smooth.predicates import insphere, orient3d

from _checks import assert_empty_circumballs

METHODS = ["bowyer_watson", "flips"]


def simplex_set(t):
    return set(map(tuple, np.sort(np.asarray(t), axis=1).tolist()))


def tet_volumes(p, t):
    a, b, c, d = (p[t[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


FACES = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))  # outward for positive tets


def check_tetrahedralization(p, res, empty_spheres=True):
    p = np.asarray(p, float)
    t = res.tets
    kept = np.setdiff1d(np.arange(len(p)), res.skipped)
    assert t.dtype == np.int64 and t.ndim == 2 and t.shape[1] == 4
    assert np.array_equal(np.unique(t), kept)
    assert np.all(orient3d(p[t[:, 0]], p[t[:, 1]], p[t[:, 2]], p[t[:, 3]]) == 1)
    # each oriented face at most once; faces used once lie on the convex hull
    faces = {}
    for row in t.tolist():
        for f in FACES:
            tri = (row[f[0]], row[f[1]], row[f[2]])
            k = min(range(3), key=lambda i: tri[i])
            key = tri[k:] + tri[:k]  # rotation keeps the orientation
            assert key not in faces, "an oriented face appears twice (overlap)"
            faces[key] = True
    for a, b, c in faces:
        if (a, c, b) in faces:
            continue
        # outward boundary face: every point on its inner (negative) side or on it
        assert np.all(orient3d(p[a], p[b], p[c], p[kept]) <= 0), f"boundary face {(a, b, c)} is not on the hull"
    assert tet_volumes(p, t).sum() == pytest.approx(ConvexHull(p[kept]).volume, rel=1e-9)
    if empty_spheres:
        assert_empty_spheres(p, t, kept)


def assert_empty_spheres(p, t, kept):
    """No kept point strictly inside any circumsphere (exact insphere)."""
    assert_empty_circumballs(p, t, kept, insphere, "tet")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [4, 5, 9, 60, 1500])
def test_random_matches_scipy(method, n):
    rng = np.random.default_rng(n)
    p = rng.random((n, 3))
    res = delaunay_3d(p, method=method)
    assert simplex_set(res.tets) == simplex_set(Delaunay(p).simplices)
    check_tetrahedralization(p, res)
    if method == "flips":
        assert res.stats["flips23"] + res.stats["flips32"] > 0 or n < 6


@pytest.mark.parametrize("order", ["hilbert", "input"])
def test_other_orders_match_scipy(order):
    rng = np.random.default_rng(11)
    p = rng.standard_normal((700, 3)) * [1.0, 1e3, 1e-3]
    ref = simplex_set(Delaunay(p).simplices)
    for method in METHODS:
        res = delaunay_3d(p, method=method, order=order, seed=2)
        assert simplex_set(res.tets) == ref


def _grid(nx, ny, nz):
    g = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float), np.arange(nz, dtype=float))
    return np.stack([x.ravel() for x in g], 1)


def _int_sphere(r2=50):
    r = math.isqrt(r2)
    return np.array(
        [(x, y, z) for x in range(-r, r + 1) for y in range(-r, r + 1) for z in range(-r, r + 1)
         if x * x + y * y + z * z == r2],
        float,
    )


def _unit_sphere(n, seed=0):
    v = np.random.default_rng(seed).standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


DEGENERATE = {
    "grid": lambda: _grid(6, 5, 4),
    "grid_shifted": lambda: _grid(5, 5, 5) * 0.25 + [1e3, -2e3, 7.0],
    "cube_and_center": lambda: np.vstack([_grid(2, 2, 2), [[0.5, 0.5, 0.5]]]),
    "int_sphere": _int_sphere,
    "int_sphere_center": lambda: np.vstack([_int_sphere(), [[0.0, 0.0, 0.0]]]),
    "unit_sphere": lambda: _unit_sphere(120),
    "coplanar_layers": lambda: np.vstack([
        np.c_[np.random.default_rng(1).random((60, 2)), np.zeros(60)],
        np.c_[np.random.default_rng(2).random((60, 2)), np.ones(60)],
    ]),
    "octahedron": lambda: np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]),
}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_sets_are_valid_delaunay(method, case):
    p = DEGENERATE[case]()
    res = delaunay_3d(p, method=method)
    check_tetrahedralization(p, res)


def test_grid_uses_degenerate_flips_and_matches_cavity_method():
    """The flip method needs 4-4 flips on a grid, and the symbolic perturbation
    makes both methods and every insertion order give the same result."""
    p = _grid(7, 6, 5)
    ref = delaunay_3d(p)
    res = delaunay_3d(p, method="flips")
    assert res.stats["flips44"] > 0
    assert simplex_set(res.tets) == simplex_set(ref.tets)
    for order, seed in [("brio", 5), ("hilbert", 0), ("input", 0)]:
        assert simplex_set(delaunay_3d(p, order=order, seed=seed).tets) == simplex_set(ref.tets)
        assert simplex_set(delaunay_3d(p, method="flips", order=order, seed=seed).tets) == simplex_set(ref.tets)
    perm = np.random.default_rng(0).permutation(len(p))
    assert simplex_set(perm[delaunay_3d(p[perm]).tets]) == simplex_set(ref.tets)


@pytest.mark.parametrize("method", METHODS)
def test_duplicates_are_skipped_and_reported(method):
    rng = np.random.default_rng(3)
    p = rng.random((200, 3))
    diag = np.linalg.norm(p.max(0) - p.min(0))
    q = np.vstack([p, p[:8], p[8:16] + 3e-9 * diag, p[16:20] + 1e-6 * diag])
    res = delaunay_3d(q, method=method)
    assert np.array_equal(res.skipped, np.arange(200, 216))
    assert np.array_equal(res.duplicate_of, np.arange(16))
    check_tetrahedralization(q, res)
    res0 = delaunay_3d(q, method=method, tolerance=0)
    assert np.array_equal(res0.skipped, np.arange(200, 208))
    check_tetrahedralization(q, res0)


@pytest.mark.parametrize(
    "pts, msg",
    [
        (np.zeros((3, 3)), "at least 4"),
        ([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]], "at least 4 distinct"),
        (np.c_[np.random.default_rng(0).random((20, 2)), np.full(20, 2.0)], "coplanar"),
        (np.outer(np.arange(10.0), [1.0, 2.0, 3.0]), "collinear"),
        ([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan]], "NaN or infinite"),
        ([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -np.inf, 1]], "NaN or infinite"),
        (np.zeros((5, 2)), "shape"),
    ],
)
def test_bad_points(pts, msg):
    with pytest.raises(GeometryError, match=msg):
        delaunay_3d(pts)


def test_bad_method():
    with pytest.raises(GeometryError, match="unknown method"):
        delaunay_3d(np.random.default_rng(0).random((10, 3)), method="lawson")


# ---------------------------------------------------------------------------
# reusable flips
# ---------------------------------------------------------------------------


def check_mesh(p, tets, nbr):
    """Live rows positive and neighbour links consistent."""
    live = [t for t in range(len(tets)) if tets[t, 0] != -2]
    for t in live:
        assert orient3d(*(p[tets[t, k]] for k in range(4))) == 1, (t, tets[t])
        for i in range(4):
            u = nbr[t, i]
            if u < 0:
                continue
            face = set(tets[t].tolist()) - {int(tets[t, i])}
            assert tets[u, 0] != -2 and face <= set(tets[u].tolist())
            j = [s for s in range(4) if tets[u, s] not in face][0]
            assert nbr[u, j] == t
    return live


def build(p, cells, spare=2):
    tets = np.full((len(cells) + spare, 4), -2, dtype=np.int32)
    nbr = np.full((len(cells) + spare, 4), -1, dtype=np.int32)
    for k, c in enumerate(cells):
        c = list(c)
        if orient3d(*(p[v] for v in c)) < 0:
            c[2], c[3] = c[3], c[2]
        tets[k] = c
    for a in range(len(cells)):
        for i in range(4):
            face = set(tets[a].tolist()) - {int(tets[a, i])}
            for b in range(len(cells)):
                if b != a and face <= set(tets[b].tolist()):
                    nbr[a, i] = b
    return tets, nbr


def slot(tets, t, v):
    return int(np.nonzero(tets[t] == v)[0][0])


def test_flip23_and_flip32_are_inverse():
    p = np.array([[1, 0, 0], [-0.5, 0.8, 0], [-0.5, -0.8, 0], [0.1, 0.05, 1], [-0.1, 0, -1]], float)
    tets, nbr = build(p, [(0, 1, 2, 3), (0, 1, 2, 4)])
    assert classify_face(p, tets, nbr, 0, slot(tets, 0, 3))[0] in (FLIP_23, FLIP_NONE)
    flip23(tets, nbr, 0, slot(tets, 0, 3), 2)
    assert len(check_mesh(p, tets, nbr)) == 3
    assert simplex_set(tets[:3]) == {(0, 1, 3, 4), (1, 2, 3, 4), (0, 2, 3, 4)}
    ring = np.empty(8, dtype=np.int64)
    assert edge_ring(tets, nbr, 0, slot(tets, 0, 3), slot(tets, 0, 4), ring) == 3
    freed = flip32(tets, nbr, 0, slot(tets, 0, 3), slot(tets, 0, 4))
    assert freed >= 0 and tets[freed, 0] == -2
    live = check_mesh(p, tets, nbr)
    assert simplex_set(tets[live]) == {(0, 1, 2, 3), (0, 1, 2, 4)}


def test_flip23_with_outer_neighbours():
    """Flip inside a Delaunay mesh and check every back-pointer."""
    rng = np.random.default_rng(4)
    p = rng.random((40, 3))
    cells = Delaunay(p).simplices
    tets, nbr = build(p, cells, spare=4)
    check_mesh(p, tets, nbr)
    done = 0
    spare = len(cells)
    for t in range(len(cells)):
        for i in range(4):
            if nbr[t, i] < 0:
                continue
            # a 2-3 flip is valid whenever the apex segment crosses the face
            kind, _, _ = classify_face(p, tets, nbr, t, i)
            u = nbr[t, i]
            b = [v for v in tets[u] if v not in tets[t]][0]
            f = [tets[t, k] for k in range(4) if k != i]
            crosses = all(
                orient3d(*(p[v] for v in [x if x != f[k] else b for x in tets[t]])) == 1 for k in range(3)
            )
            if crosses and done < 3:
                assert kind == FLIP_NONE  # Delaunay already
                flip23(tets, nbr, t, i, spare)
                spare += 1
                done += 1
                check_mesh(p, tets, nbr)
                break
        if done == 3:
            break
    assert done == 3


def test_flip44_octahedron():
    p = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    tets, nbr = build(p, [(0, 1, 2, 3), (0, 1, 3, 4), (0, 1, 4, 5), (0, 1, 5, 2)], spare=1)
    ring = np.empty(8, dtype=np.int64)
    assert edge_ring(tets, nbr, 0, slot(tets, 0, 0), slot(tets, 0, 1), ring) == 4
    freed = flip44(tets, nbr, 0, slot(tets, 0, 0), slot(tets, 0, 1), slot(tets, 0, 2), 4)
    assert 0 <= freed < len(tets) and tets[freed, 0] == -2  # four tets in, four out: spare row unused
    live = check_mesh(p, tets, nbr)
    assert simplex_set(tets[live]) == {(0, 2, 3, 4), (1, 2, 3, 4), (0, 2, 4, 5), (1, 2, 4, 5)}


def test_flip22_boundary():
    p = np.array([[0, -1, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1], [-1, 0, 0]], float)
    tets, nbr = build(p, [(0, 1, 2, 3), (0, 1, 3, 4)], spare=1)
    freed = flip22(tets, nbr, 0, slot(tets, 0, 0), slot(tets, 0, 1), slot(tets, 0, 2), 2)
    assert 0 <= freed < len(tets) and tets[freed, 0] == -2
    live = check_mesh(p, tets, nbr)
    assert simplex_set(tets[live]) == {(1, 2, 3, 4), (0, 2, 3, 4)}
    # refuses an interior edge
    tets, nbr = build(p, [(0, 1, 2, 3), (0, 1, 3, 4)], spare=1)
    assert flip22(tets, nbr, 0, slot(tets, 0, 2), slot(tets, 0, 3), slot(tets, 0, 0), 2) == -1


def test_classify_and_flip_restores_delaunay_after_moving_points():
    """Move the points of a Delaunay mesh, then flip with classify_face until no
    flippable face is left: the mesh stays valid and covers the same region."""
    rng = np.random.default_rng(6)
    p = rng.random((90, 3))
    cells = Delaunay(p).simplices.copy()
    neg = tet_volumes(p, cells) < 0
    cells[neg] = cells[neg][:, [0, 1, 3, 2]]
    noise = rng.normal(0, 1.0, p.shape)
    sigma = 0.02
    while True:
        q = p + sigma * noise
        if np.all(tet_volumes(q, cells) > 0):
            break
        sigma /= 2
    tets, nbr = build(q, cells, spare=len(cells))
    assert np.all(orient3d(*(q[tets[: len(cells), k]] for k in range(4))) == 1)
    vol_before = tet_volumes(q, tets[: len(cells)].astype(np.int64)).sum()
    free = list(range(len(cells), len(tets)))
    counts = {FLIP_23: 0, FLIP_32: 0, FLIP_44: 0, FLIP_22: 0}
    changed = True
    while changed:
        changed = False
        for t in range(len(tets)):
            if tets[t, 0] == -2:
                continue
            for i in range(4):
                kind, s0, s1 = classify_face(q, tets, nbr, t, i)
                if kind == FLIP_23:
                    flip23(tets, nbr, t, i, free.pop())
                elif kind == FLIP_32:
                    free.append(flip32(tets, nbr, t, s0, s1))
                elif kind == FLIP_44:
                    free.append(flip44(tets, nbr, t, s0, s1, i, free.pop()))
                elif kind == FLIP_22:
                    free.append(flip22(tets, nbr, t, s0, s1, i, free.pop()))
                else:
                    continue
                counts[kind] += 1
                changed = True
                break
    live = check_mesh(q, tets, nbr)
    assert sum(counts.values()) > 0
    # flips preserve the region covered
    assert tet_volumes(q, tets[live].astype(np.int64)).sum() == pytest.approx(vol_before, rel=1e-12)
    kinds = [classify_face(q, tets, nbr, t, i)[0] for t in live for i in range(4)]
    assert all(k in (FLIP_NONE, FLIP_STUCK) for k in kinds)


# ---------------------------------------------------------------------------
# the MeshSet filter
# ---------------------------------------------------------------------------


def test_filter_tetrahedralization_attaches_tet_mesh():
    import pymeshlab

    from meshlab_smooth.errors import FilterError
    from meshlab_smooth.filters import MeshSet

    rng = np.random.default_rng(7)
    v = np.vstack([rng.random((250, 3)), _grid(3, 3, 3) * 0.5])
    ms = MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v), "cloud")
    source = ms.current_mesh_id()
    out = ms.generate_delaunay_tetrahedralization(method="flips")
    tet = ms.current_tet_mesh()
    assert ms.current_mesh_id() != source and ms.tet_meshes[source] is tet
    ref = delaunay_3d(v)
    assert out["n_tets"] == len(ref.tets) == tet.n_tets
    got = {tuple(sorted(map(tuple, tet.points[t].tolist()))) for t in tet.tets}
    want = {tuple(sorted(map(tuple, v[t].tolist()))) for t in ref.tets}
    assert got == want
    # the new current layer is the hull, triangulated with every boundary point: F = 2V - 4
    hull = ms.current_mesh()
    assert hull.face_number() == out["n_boundary_faces"] == 2 * hull.vertex_number() - 4
    assert hull.vertex_number() > len(ConvexHull(v).vertices)  # grid points on the cube faces
    ms2 = MeshSet()
    ms2.add_mesh(pymeshlab.Mesh(vertex_matrix=np.c_[rng.random((30, 2)), np.ones(30)]))
    with pytest.raises(FilterError, match="coplanar"):
        ms2.generate_delaunay_tetrahedralization()


@pytest.mark.parametrize("exp2", [-1000, 1020])
def test_power_of_two_scaling_gives_same_tetrahedralization(exp2):
    rng = np.random.default_rng(5)
    p = np.round(rng.uniform(-1, 1, (300, 3)) * 2**20) / 2**20
    p = np.vstack([p, _grid(3, 3, 3) / 4])
    ref = delaunay_3d(p)
    for method in METHODS:
        got = delaunay_3d(p * 2.0**exp2, method=method)
        assert simplex_set(got.tets) == simplex_set(ref.tets)

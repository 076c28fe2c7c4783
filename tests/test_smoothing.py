"""smooth_surface: the invariants of the framework on planar and curved meshes, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.spatial import Delaunay, cKDTree

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.flips.surface_flip import locally_delaunay_planar, robust_face_normals
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.quality.triangle import min_angle
from meshlab_smooth.samples.generators import jittered_patch, square_delaunay
from meshlab_smooth.smoothing import METHODS, smooth_surface
from meshlab_smooth.surface.distance import barycentric_grid
from meshlab_smooth.surface.projection import InputSurface


def _sphere(subdiv: int = 2, jitter: float = 0.25, seed: int = 0) -> SurfaceMesh:
    """pymeshlab's icosphere with every vertex moved tangentially by up to ``jitter`` edge
    lengths (then put back on the unit sphere); jitter is halved until no face is folded."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    m = ms.current_mesh()
    V = np.array(m.vertex_matrix())
    F = np.array(m.face_matrix(), dtype=np.int64)
    h = SurfaceMesh(V, F).mean_edge_length
    rng = np.random.default_rng(seed)
    n = V / np.linalg.norm(V, axis=1, keepdims=True)
    d = rng.uniform(-1, 1, size=V.shape) * h
    d -= np.einsum("ij,ij->i", d, n)[:, None] * n
    while True:
        W = V + jitter * d
        W /= np.linalg.norm(W, axis=1, keepdims=True)
        s = SurfaceMesh(W, F)
        C = W[F].mean(axis=1)
        if np.all(np.einsum("ij,ij->i", s.face_normals, C) > 0):
            return s
        jitter *= 0.5


def _distance_to_input(inp: SurfaceMesh, out: SurfaceMesh, k: int = 6) -> np.ndarray:
    """Dense one-sided distance of every output face to the input surface (barycentric grid)."""
    P = np.einsum("bk,mkd->mbd", barycentric_grid(k), out.vertices[out.faces]).reshape(-1, 3)
    return InputSurface(inp.vertices, inp.faces).distances(P).reshape(out.n_faces, -1).max(axis=1)


def _check_invariants(inp: SurfaceMesh, out: SurfaceMesh):
    assert out.n_vertices == inp.n_vertices
    assert out.n_faces == inp.n_faces
    assert out.is_manifold and out.is_consistently_oriented
    assert out.euler_characteristic == inp.euler_characteristic
    assert len(out.boundary_loops) == len(inp.boundary_loops)
    assert np.all(np.isfinite(out.vertices))
    # no face turns its normal against the input surface there
    ref = robust_face_normals(inp.vertices, inp.faces)
    proj = InputSurface(inp.vertices, inp.faces)
    _, near = cKDTree(inp.vertices).query(out.vertices[out.faces].mean(axis=1))
    _, feet, _ = proj.project(out.vertices[out.faces].mean(axis=1), proj.initial_feet()[near])
    assert np.all(np.einsum("ij,ij->i", out.face_normals, ref[feet]) > 0)


# ------------------------------------------------------------------ planar
@pytest.mark.parametrize("schedule", ["vectorized", "sequential"])
@pytest.mark.parametrize("method", METHODS)
def test_planar_square_min_angle_improves_and_result_is_delaunay(method, schedule):
    s = square_delaunay(n_interior=120, n_per_side=8, seed=4)
    out, stats = smooth_surface(s, method=method, schedule=schedule, iterations=30)
    _check_invariants(s, out)
    assert min_angle(out.vertices, out.faces).min() > min_angle(s.vertices, s.faces).min()
    assert len(locally_delaunay_planar(out)) == 0
    assert np.all(out.vertices[:, 2] == 0)
    bv = s.boundary_vertices
    np.testing.assert_array_equal(out.vertices[bv], s.vertices[bv])  # fixed boundary by default
    assert stats["iterations"] >= 1 and stats["method"] == method


def test_planar_square_reaches_thirty_degrees_with_odt_and_flips():
    s = square_delaunay()
    out, stats = smooth_surface(s, method="odt")
    assert min_angle(out.vertices, out.faces).min() >= 30.0
    assert len(locally_delaunay_planar(out)) == 0


def test_without_flips_the_worst_star_never_gets_worse():
    s = square_delaunay(n_interior=150, n_per_side=8, seed=9)
    for method in ("laplacian", "odt", "average_circumcenter"):
        out, stats = smooth_surface(s, method=method, delaunay_flips=False, polish=False, iterations=20)
        np.testing.assert_array_equal(out.faces, s.faces)
        assert min_angle(out.vertices, out.faces).min() >= min_angle(s.vertices, s.faces).min() - 1e-9
        assert sum(stats["flips"]) == 0


def test_boundary_slides_along_the_square_sides():
    rng = np.random.default_rng(2)
    t = np.sort(rng.uniform(0.02, 0.98, 10))  # unevenly spaced boundary points
    side = np.r_[0.0, t]
    bnd = np.concatenate([np.c_[side, 0 * side], np.c_[1 + 0 * side, side], np.c_[1 - side, 1 + 0 * side],
                          np.c_[0 * side, 1 - side]])
    pts = np.concatenate([bnd, rng.uniform(0.05, 0.95, (120, 2))])
    T = Delaunay(pts).simplices
    a, b, c = pts[T[:, 0]], pts[T[:, 1]], pts[T[:, 2]]
    cr = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    T[cr < 0] = T[cr < 0][:, [0, 2, 1]]
    s = SurfaceMesh(np.c_[pts, np.zeros(len(pts))], T)
    out, stats = smooth_surface(s, method="odt", boundary="slide")
    _check_invariants(s, out)
    bv = np.flatnonzero(s.boundary_vertices)
    P = out.vertices[bv, :2]
    on_side = np.isclose(P, 0, atol=1e-12) | np.isclose(P, 1, atol=1e-12)
    assert np.all(on_side.any(axis=1))  # still on the square's boundary
    assert out.boundary_vertices[bv].all()
    corners = np.all(np.isclose(s.vertices[:, :2], 0) | np.isclose(s.vertices[:, :2], 1), axis=1)
    np.testing.assert_array_equal(out.vertices[corners], s.vertices[corners])
    assert np.abs(out.vertices[bv] - s.vertices[bv]).max() > 1e-3  # they did slide
    assert stats["sliding"] > 0


@given(st.integers(20, 150), st.integers(0, 10_000))
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_property_random_planar_delaunay_point_sets(n, seed):
    rng = np.random.default_rng(seed)
    pts = np.concatenate([[[0, 0], [1, 0], [1, 1], [0, 1]], rng.uniform(0.01, 0.99, (n, 2))])
    T = Delaunay(pts).simplices
    a, b, c = pts[T[:, 0]], pts[T[:, 1]], pts[T[:, 2]]
    cr = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    T[cr < 0] = T[cr < 0][:, [0, 2, 1]]
    s = SurfaceMesh(np.c_[pts, np.zeros(len(pts))], T)
    if min_angle(s.vertices, s.faces).min() < 1e-6:
        return  # (nearly) collinear points: not a valid input
    method = METHODS[seed % len(METHODS)]
    out, _ = smooth_surface(s, method=method, iterations=10)
    _check_invariants(s, out)
    assert len(locally_delaunay_planar(out)) == 0
    assert min_angle(out.vertices, out.faces).min() >= min_angle(s.vertices, s.faces).min() - 1e-9
    bv = s.boundary_vertices
    np.testing.assert_array_equal(out.vertices[bv], s.vertices[bv])


# ------------------------------------------------------------------ curved
@given(st.integers(0, 10_000), st.sampled_from(METHODS))
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_property_jittered_spheres(seed, method):
    s = _sphere(subdiv=2, jitter=0.4, seed=seed)
    out, _ = smooth_surface(s, method=method, iterations=8)
    _check_invariants(s, out)
    # vertices stay on the input surface
    proj = InputSurface(s.vertices, s.faces)
    _, near = cKDTree(s.vertices).query(out.vertices)
    _, _, d = proj.project(out.vertices, proj.initial_feet()[near])
    assert d.max() <= 1e-9 * s.bounding_box_diagonal


def test_curved_patch_improves_and_stays_within_max_distance():
    s = jittered_patch(n=16)
    lim = 5e-4 * s.bounding_box_diagonal
    out, stats = smooth_surface(s, method="odt", max_distance=lim, boundary="slide")
    _check_invariants(s, out)
    assert min_angle(out.vertices, out.faces).min() > 3 * min_angle(s.vertices, s.faces).min()
    # sampled guard: the dense distance may exceed it a little between samples
    assert _distance_to_input(s, out).max() <= 1.35 * lim
    free, _ = smooth_surface(s, method="odt", boundary="slide")
    assert _distance_to_input(s, free).max() > _distance_to_input(s, out).max()


def _cube(n: int = 6) -> SurfaceMesh:
    """Closed cube [-1, 1]^3, every side an n x n grid of squares split in two triangles."""
    g = np.linspace(-1.0, 1.0, n + 1)
    u, v = np.meshgrid(g, g, indexing="ij")
    uv = np.c_[u.ravel(), v.ravel()]
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    quads = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    Vs, Fs = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            P = np.zeros((len(uv), 3))
            others = [k for k in range(3) if k != axis]
            P[:, axis] = sign
            P[:, others[0]] = uv[:, 0]
            P[:, others[1]] = uv[:, 1]
            F = quads.copy()
            normal = np.zeros(3)
            normal[axis] = sign
            e = np.cross(P[F[0, 1]] - P[F[0, 0]], P[F[0, 2]] - P[F[0, 0]])
            if e @ normal < 0:
                F = F[:, [0, 2, 1]]
            Fs.append(F + sum(len(x) for x in Vs))
            Vs.append(P)
    V = np.concatenate(Vs)
    F = np.concatenate(Fs)
    key, first, inv = np.unique(np.round(V, 9), axis=0, return_index=True, return_inverse=True)
    return SurfaceMesh(V[first], inv.reshape(-1)[F])


def test_features_slide_and_corners_stay():
    s = _cube()
    assert s.is_manifold and s.euler_characteristic == 2
    rng = np.random.default_rng(1)
    V = s.vertices.copy()
    # jitter every vertex inside its own cube side (edge and corner vertices untouched)
    on = np.isclose(np.abs(V), 1.0)
    inside = on.sum(axis=1) == 1
    d = rng.uniform(-0.3, 0.3, V.shape) * s.mean_edge_length
    d[on] = 0.0
    V[inside] += d[inside]
    # and slide the cube-edge vertices along their edge
    edge = on.sum(axis=1) == 2
    d = rng.uniform(-0.3, 0.3, V.shape) * s.mean_edge_length
    d[on] = 0.0
    V[edge] += d[edge]
    s = SurfaceMesh(V, s.faces)
    out, stats = smooth_surface(s, method="odt", feature_angle=60.0)
    _check_invariants(s, out)
    corner = on.sum(axis=1) == 3
    np.testing.assert_array_equal(out.vertices[corner], s.vertices[corner])
    # feature vertices stay on their cube edge (two coordinates at +-1)
    assert np.all(np.isclose(np.abs(out.vertices[edge]), 1.0, atol=1e-12).sum(axis=1) >= 2)
    # every vertex stays on the cube
    assert np.all(np.isclose(np.abs(out.vertices), 1.0, atol=1e-12).any(axis=1))
    assert stats["feature_edges"] > 0 and stats["sliding"] > 0 and stats["fixed"] >= 8
    assert min_angle(out.vertices, out.faces).min() > min_angle(s.vertices, s.faces).min()


def test_cone_points_are_a_cone_tip_and_not_a_coarse_sphere():
    from meshlab_smooth.surface.features import CONE_DEFICIT, cone_points
    from meshlab_smooth.surface.topology import Topology

    c = trimesh.creation.cone(radius=1.0, height=2.0, sections=40).subdivide()
    cone = SurfaceMesh(np.asarray(c.vertices, float), np.asarray(c.faces, np.int64))
    tip = int(np.argmax(cone.vertices[:, 2]))
    found = cone_points(cone.vertices, cone.faces, Topology(cone.faces, cone.n_vertices).boundary_vertices())
    assert np.flatnonzero(found).tolist() == [tip]  # the base's centre is flat, its rim a feature
    # an icosahedron's vertices fall 60 deg short of a plane: a coarse sphere, not cone points
    ico = trimesh.creation.icosphere(0)
    assert 60.0 < CONE_DEFICIT
    assert not cone_points(np.asarray(ico.vertices), np.asarray(ico.faces), np.zeros(12, bool)).any()


def test_curved_feature_curves_are_kept_exactly():
    """A cylinder's rims are circles of 24 segments (15 deg turns), split in four by
    subdivision: the polygon corners stay, the subdivision points slide on the straight
    chords between them, so the rims of the result are exactly the input's."""
    import trimesh

    cyl = trimesh.creation.cylinder(radius=1.0, height=1.0, sections=24)
    V, F = trimesh.remesh.subdivide(cyl.vertices, cyl.faces)
    s = SurfaceMesh(*trimesh.remesh.subdivide(V, F))
    on_cap = np.isclose(np.abs(s.vertices[:, 2]), 0.5)
    side = s.faces[(~on_cap[s.faces]).any(axis=1)]  # faces with a vertex off the caps
    rim = on_cap & np.isin(np.arange(s.n_vertices), side)
    # without the stall rule: the rims slide once the free vertices have settled; without a distance
    # bound (the default one keeps the coarse side's faces, and so the rims, nearly where they are)
    out, stats = smooth_surface(s, method="odt", feature_angle=60.0, stall=False, max_distance=math.inf)
    _check_invariants(s, out)
    assert stats["feature_edges"] == rim.sum()  # two closed rims
    corners = rim & np.isclose(np.hypot(s.vertices[:, 0], s.vertices[:, 1]), 1.0)
    assert corners.sum() == 48 and stats["fixed"] >= 48
    np.testing.assert_array_equal(out.vertices[corners], s.vertices[corners])
    # every rim vertex stays on the input's rim polygon: same z, on the chord of its sector
    np.testing.assert_array_equal(out.vertices[rim, 2], s.vertices[rim, 2])
    a = np.arctan2(out.vertices[rim, 1], out.vertices[rim, 0])
    mid = (np.floor(a / (2 * np.pi / 24)) + 0.5) * (2 * np.pi / 24)
    d = out.vertices[rim, 0] * np.cos(mid) + out.vertices[rim, 1] * np.sin(mid)
    np.testing.assert_allclose(d, np.cos(np.pi / 24), atol=1e-9)
    assert np.abs(out.vertices[rim] - s.vertices[rim]).max() > 1e-3  # and they did slide


def test_selected_vertices_only():
    s = square_delaunay(n_interior=120, n_per_side=8, seed=3)
    sel = s.vertices[:, 0] < 0.5
    out, _ = smooth_surface(s, method="laplacian", selected=sel)
    np.testing.assert_array_equal(out.vertices[~sel], s.vertices[~sel])
    assert np.abs(out.vertices[sel] - s.vertices[sel]).max() > 0


def test_vertex_attributes_are_carried():
    s = square_delaunay(n_interior=80, n_per_side=6, seed=5)
    n = s.n_vertices
    s.set_vertex_attribute("scalar", np.arange(n, dtype=float))
    s.set_vertex_attribute("color", np.tile([0.2, 0.4, 0.6, 1.0], (n, 1)))
    out, _ = smooth_surface(s, method="odt")
    np.testing.assert_array_equal(out.vertex_attributes["scalar"], np.arange(n))
    np.testing.assert_array_equal(out.vertex_attributes["color"], s.vertex_attributes["color"])


def test_input_is_not_modified():
    s = jittered_patch(n=10)
    V, F = s.vertices.copy(), s.faces.copy()
    smooth_surface(s, method="angle_based")
    np.testing.assert_array_equal(s.vertices, V)
    np.testing.assert_array_equal(s.faces, F)


def test_tolerance_stops_early():
    s = square_delaunay(n_interior=100, n_per_side=6, seed=1)
    _, stats = smooth_surface(s, method="angle_based", tolerance=0.05, iterations=200, polish=False)
    assert stats["converged"] and stats["iterations"] < 200
    assert stats["max_move"][-1] < 0.05


# ------------------------------------------------------------------ bad input
def test_bad_input_errors_name_the_problem():
    s = square_delaunay(n_interior=20, n_per_side=4)
    V = s.vertices.copy()
    V[7, 1] = np.nan
    with pytest.raises(MeshInputError, match="NaN"):
        smooth_surface(SurfaceMesh(V, s.faces))
    V = s.vertices.copy()
    F = s.faces.copy()
    a, b, c = F[0]
    V[c] = 0.5 * (V[a] + V[b])  # zero-area face 0 (and neighbours folded)
    with pytest.raises(MeshInputError, match="zero-area faces.*meshing_remove_null_faces"):
        smooth_surface(SurfaceMesh(V, F), name="wall.obj")
    Vb = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0]], float)
    # non-manifold input is not an error: it is held (tests/test_sessions.py has the real cases)
    out, stats = smooth_surface(SurfaceMesh(Vb, [[0, 1, 2], [1, 0, 3], [0, 1, 4]]))
    assert stats["held_vertices"] == 5 and np.array_equal(out.vertices, Vb)
    with pytest.raises(FilterError, match="unknown smoothing method"):
        smooth_surface(s, method="lloyd")
    with pytest.raises(FilterError, match="boundary mode"):
        smooth_surface(s, boundary="free")
    with pytest.raises(FilterError, match="schedule"):
        smooth_surface(s, schedule="parallel")


@pytest.mark.parametrize("schedule", ["vectorized", "sequential"])
@pytest.mark.parametrize("case", ["icosphere", "jittered", "duplicate_faces"])
def test_the_smallest_angle_never_ends_lower_than_the_input(case, schedule):
    # with flips the ODT moves of free vertices are not under the no-worse rule: on an icosphere the
    # smallest angle went 54.3970 -> 54.3952 deg, with 5 duplicated faces (their vertices held) to 52.99
    ico = trimesh.creation.icosphere(2)
    V, F = np.array(ico.vertices), np.array(ico.faces)
    if case == "jittered":
        V = V * (1 + 0.05 * np.random.default_rng(0).normal(size=(len(V), 1)))
    if case == "duplicate_faces":
        F = np.vstack([F, F[:5]])
    surface = SurfaceMesh(V, F)
    before = min_angle(V, F).min()
    out, stats = smooth_surface(surface, schedule=schedule)
    assert min_angle(out.vertices, out.faces).min() >= before - 1e-6  # degrees; the guard's slack is rounding
    assert stats["min_angle_guard"] in (None, "no-worse rerun", "input kept")
    if stats["min_angle_guard"] == "input kept":
        np.testing.assert_array_equal(out.vertices, V)
    if case == "jittered":
        assert np.abs(out.vertices - V).max() > 0  # an improvable mesh is improved, not kept


def test_the_filter_says_when_the_input_was_kept():
    import meshlab_smooth as mls

    ms = mls.MeshSet()
    ms.create_sphere(subdiv=2)  # an icosphere: nothing to gain
    r = ms.apply_coord_odt_smoothing()
    assert r["min_angle_guard"] in ("no-worse rerun", "input kept")
    assert r["after_min_angle"] >= r["before_min_angle"] - 1e-6

"""Verdict triangle metrics, the quality summary and the histograms."""

import json
import math
import warnings

import numpy as np
import pytest
import trimesh

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.surface import SurfaceMesh
from meshlab_smooth.io.surface import load_surface
from meshlab_smooth.quality import (
    METRICS,
    all_triangle_metrics,
    compare_summaries,
    format_summary,
    save_histograms_from_values,
    save_quality_histograms,
    to_json_safe,
    triangle_quality,
    triangle_quality_summary,
)
from meshlab_smooth.quality import triangle as tq

from _checks import verdict_values

S3 = math.sqrt(3.0)
S2 = math.sqrt(2.0)


def one(V):
    return np.asarray(V, dtype=float), np.array([[0, 1, 2]])


def metrics_of(V):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no floating point warnings, ever
        return {k: float(v[0]) for k, v in all_triangle_metrics(*one(V)).items()}


# ------------------------------------------------------------- analytic values
def test_equilateral_is_ideal():
    q = metrics_of([[0, 0, 0], [1, 0, 0], [0.5, S3 / 2, 0]])
    for name in ("aspect_ratio", "radius_ratio", "edge_ratio", "scaled_jacobian"):
        assert q[name] == pytest.approx(1.0, abs=1e-12), name
    assert q["min_angle"] == pytest.approx(60.0) and q["max_angle"] == pytest.approx(60.0)
    assert q["area"] == pytest.approx(S3 / 4)
    # invariant under rotation, translation, scaling and 2D input
    rng = np.random.default_rng(3)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V = (np.array([[0, 0, 0], [1, 0, 0], [0.5, S3 / 2, 0]]) * 7.5) @ R.T + 3
    q2 = metrics_of(V)
    for name in METRICS:
        if name != "area":
            assert q2[name] == pytest.approx(q[name], rel=1e-12), name
    q3 = metrics_of([[0, 0], [1, 0], [0.5, S3 / 2]])
    assert q3 == pytest.approx(q)


def test_right_isosceles():
    q = metrics_of([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    R = S2 / 2  # half the hypotenuse
    r = (2 - S2) / 2  # (a + b - c) / 2 for a right triangle
    assert q["min_angle"] == pytest.approx(45.0)
    assert q["max_angle"] == pytest.approx(90.0)
    assert q["radius_ratio"] == pytest.approx(R / (2 * r))
    assert q["radius_ratio"] == pytest.approx(S2 / (2 * (2 - S2)))
    assert q["aspect_ratio"] == pytest.approx(S2 / (2 * S3 * r))
    assert q["edge_ratio"] == pytest.approx(S2)
    assert q["scaled_jacobian"] == pytest.approx(math.sin(math.radians(45)) * 2 / S3)
    assert q["area"] == pytest.approx(0.5)


def test_general_triangle_3_4_5():
    q = metrics_of([[0, 0, 0], [4, 0, 0], [0, 3, 0]])
    area, perim = 6.0, 12.0
    r, R = 2 * area / perim, 3 * 4 * 5 / (4 * area)
    assert q["radius_ratio"] == pytest.approx(R / (2 * r))
    assert q["aspect_ratio"] == pytest.approx(5 / (2 * S3 * r))
    assert q["edge_ratio"] == pytest.approx(5 / 3)
    assert q["min_angle"] == pytest.approx(math.degrees(math.atan2(3, 4)))
    assert q["scaled_jacobian"] == pytest.approx((3 / 5) * 2 / S3)


@pytest.mark.parametrize("eps", [1e-2, 1e-5, 1e-9])
def test_needle(eps):
    # isosceles needle: apex angle at the origin, two long edges of length 1
    t = eps
    q = metrics_of([[0, 0, 0], [1, 0, 0], [math.cos(t), math.sin(t), 0]])
    assert q["min_angle"] == pytest.approx(math.degrees(t), rel=1e-6)
    assert q["max_angle"] == pytest.approx((180 - math.degrees(t)) / 2, rel=1e-9)
    a = 2 * math.sin(t / 2)  # short edge
    area = 0.5 * math.sin(t)
    r = 2 * area / (2 + a)
    R = a / (4 * area)
    assert q["radius_ratio"] == pytest.approx(R / (2 * r), rel=1e-6)
    assert q["edge_ratio"] == pytest.approx(1 / a, rel=1e-6)
    assert q["scaled_jacobian"] == pytest.approx(math.sin(t) * 2 / S3, rel=1e-6)


@pytest.mark.parametrize("h", [1e-1, 1e-4, 1e-8])
def test_cap(h):
    # flat cap: apex angle near 180 degrees
    q = metrics_of([[0, 0, 0], [2, 0, 0], [1, h, 0]])
    base = math.degrees(math.atan(h))
    assert q["min_angle"] == pytest.approx(base, rel=1e-6)
    assert q["max_angle"] == pytest.approx(180 - 2 * base, rel=1e-12)
    side = math.hypot(1, h)
    area = h
    r = 2 * area / (2 + 2 * side)
    R = 2 * side * side / (4 * area)
    assert q["radius_ratio"] == pytest.approx(R / (2 * r), rel=1e-6)
    assert q["aspect_ratio"] == pytest.approx(2 / (2 * S3 * r), rel=1e-6)


@pytest.mark.parametrize(
    "V",
    [
        [[0, 0, 0], [1, 0, 0], [2, 0, 0]],  # collinear, distinct corners
        [[0, 0, 0], [1, 0, 0], [1, 0, 0]],  # two coincident corners
        [[1, 1, 1], [1, 1, 1], [1, 1, 1]],  # a point
        [[0, 0, 0], [1e8, 0, 0], [2e8, 1e-9, 0]],  # flat beyond rounding
    ],
)
def test_zero_area_is_worst(V):
    q = metrics_of(V)
    assert q["min_angle"] == 0.0 and q["max_angle"] == 180.0
    assert q["aspect_ratio"] == math.inf and q["radius_ratio"] == math.inf and q["edge_ratio"] == math.inf
    assert q["scaled_jacobian"] == 0.0
    lmax = max(np.linalg.norm(np.subtract(V[i], V[j])) for i, j in ((0, 1), (1, 2), (2, 0)))
    assert q["area"] <= 1e-14 * lmax**2  # zero relative to the triangle's size


def test_repeated_vertex_face_and_mixed():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, S3 / 2, 0]])
    F = np.array([[0, 1, 2], [0, 0, 1], [0, 1, 2]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = all_triangle_metrics(V, F)
    assert q["min_angle"].tolist() == pytest.approx([60, 0, 60])
    assert q["radius_ratio"][1] == math.inf and np.isfinite(q["radius_ratio"][[0, 2]]).all()
    assert not any(np.isnan(v).any() for v in q.values())
    assert tq.degenerate_faces(V, F).tolist() == [False, True, False]
    empty = all_triangle_metrics(V, np.zeros((0, 3), int))
    assert all(v.shape == (0,) and v.dtype == np.float64 for v in empty.values())


def test_dispatcher():
    V, F = one([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    for name, f in METRICS.items():
        assert np.array_equal(triangle_quality(V, F, name), f(V, F))
        assert np.array_equal(all_triangle_metrics(V, F)[name], f(V, F))
    assert np.array_equal(triangle_quality(V, F, "Min Angle"), tq.min_angle(V, F))
    assert np.array_equal(triangle_quality(V, F, "radius-ratio"), tq.radius_ratio(V, F))
    with pytest.raises(FilterError, match=r"unknown triangle quality metric 'skewness'; valid metrics: min_angle, max_angle"):
        triangle_quality(V, F, "skewness")
    with pytest.raises(MeshInputError, match="face indices"):
        tq.min_angle(V, [[0, 1, 5]])


# -------------------------------------------------- independent, real meshes
def heron_radius_ratio(V, F):
    """R / (2r) from edge lengths only: Kahan's stable Heron formula."""
    P = V[F]
    L = np.sort(np.linalg.norm(P - np.roll(P, -1, axis=1), axis=2), axis=1)[:, ::-1]
    a, b, c = L[:, 0], L[:, 1], L[:, 2]  # a >= b >= c
    area = 0.25 * np.sqrt((a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c)))
    s = 0.5 * (a + b + c)
    with np.errstate(divide="ignore", invalid="ignore"):  # zero-area faces: inf, handled by callers
        r = area / s
        R = a * b * c / (4 * area)
        return R / (2 * r), area, a, c


@pytest.mark.parametrize("name", ["spot.obj", "wingnut.obj", "featuretype.stl", "hand_lowres.obj", "plate_holes.stl"])
def test_against_independent_computation(shared_meshes, name):
    s = load_surface(shared_meshes / "surface" / name)
    V, F = s.vertices, s.faces
    q = all_triangle_metrics(V, F)
    tm = trimesh.Trimesh(V, F, process=False)
    ang = np.degrees(tm.face_angles)
    assert np.allclose(q["min_angle"], ang.min(axis=1), atol=1e-6)
    assert np.allclose(q["max_angle"], ang.max(axis=1), atol=1e-6)
    assert np.allclose(q["area"], tm.area_faces, rtol=1e-9, atol=1e-14)
    rr, area, lmax, lmin = heron_radius_ratio(V, F)
    fine = area > 1e-8 * lmax**2  # Heron loses digits on needles: compare where it is accurate
    assert fine.mean() > 0.9
    assert np.allclose(q["radius_ratio"][fine], rr[fine], rtol=1e-7)
    perim = np.linalg.norm(V[F] - np.roll(V[F], -1, axis=1), axis=2).sum(axis=1)
    inr = 2 * area / perim
    assert np.allclose(q["aspect_ratio"][fine], (lmax / (2 * S3 * inr))[fine], rtol=1e-7)
    assert np.allclose(q["edge_ratio"], lmax / lmin, rtol=1e-12)
    sj = np.sin(np.radians(ang)).min(axis=1) * 2 / S3
    assert np.allclose(q["scaled_jacobian"], sj, atol=1e-9)
    assert np.all(q["radius_ratio"] >= 1 - 1e-12) and np.all(q["aspect_ratio"] >= 1 - 1e-12)


def test_readme_figures(shared_meshes):
    # /work/shared/meshes/README: blub min angle 4.5 deg, 40% of triangles under 30 deg
    s = load_surface(shared_meshes / "surface" / "blub.obj")
    summ = triangle_quality_summary(s)
    assert summ["metrics"]["min_angle"]["min"] == pytest.approx(4.5, abs=0.05)
    assert summ["min_angle_lt_30"] / summ["faces"] == pytest.approx(0.40, abs=0.01)


# ------------------------------------------------------------------- summary
def test_summary_counts_and_json(shared_meshes):
    path = shared_meshes / "bad" / "wallhole_degenerate.obj"
    tm = trimesh.load(str(path), process=False, force="mesh")
    V, F = np.asarray(tm.vertices), np.asarray(tm.faces)
    summ = triangle_quality_summary((V, F))
    ang = np.degrees(tm.face_angles).min(axis=1)
    zero = tm.area_faces < 1e-12
    assert summ["faces"] == len(F) and summ["vertices"] == len(V)
    assert summ["degenerate_faces"] == int(zero.sum()) > 0
    for t in (10, 20, 30):
        assert summ[f"min_angle_lt_{t}"] == int(np.sum(np.where(zero, 0, ang) < t))
    rr, *_ = heron_radius_ratio(V, F)
    rr = np.where(zero, np.inf, rr)
    for t in (2, 5, 10):
        assert summ[f"radius_ratio_gt_{t}"] == int(np.sum(rr > t))
    st = summ["metrics"]["min_angle"]
    assert set(st) >= {"min", "max", "mean", "p1", "p5", "p50"}
    assert st["min"] == 0.0 and st["p50"] == pytest.approx(np.percentile(np.where(zero, 0, ang), 50, method="lower"))
    assert summ["metrics"]["radius_ratio"]["max"] == math.inf
    with pytest.raises(ValueError):
        json.dumps(summ, allow_nan=False)
    safe = to_json_safe(summ)
    text = json.dumps(safe, allow_nan=False)
    assert json.loads(text)["metrics"]["radius_ratio"]["max"] == "inf"
    assert summ["nonmanifold_edges"] == 0 and isinstance(summ["faces"], int)


def test_summary_of_surface_mesh_and_tables():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, S3 / 2, 0], [0.5, -0.05, 0]])
    before = triangle_quality_summary(SurfaceMesh(V, [[0, 1, 2], [1, 0, 3]]))
    V2 = V.copy()
    V2[3, 1] = -S3 / 2
    after = triangle_quality_summary(SurfaceMesh(V2, [[0, 1, 2], [1, 0, 3]]))
    assert before["min_angle_lt_10"] == 1 and after["min_angle_lt_10"] == 0
    assert after["metrics"]["radius_ratio"]["max"] == pytest.approx(1.0)
    table = format_summary(before)
    for name in METRICS:
        assert name in table
    assert "min angle < 10/20/30 deg: 1 / 1 / 1" in table
    cmp = compare_summaries(before, after)
    assert "before" in cmp.splitlines()[0] and "after" in cmp.splitlines()[0]
    row = next(line for line in cmp.splitlines() if line.startswith("min_angle min"))
    assert row.split()[-1].startswith("+")  # min angle improved
    # works on JSON-safe copies too
    assert compare_summaries(to_json_safe(before), to_json_safe(after)).count("\n") == cmp.count("\n")
    empty = triangle_quality_summary((V, np.zeros((0, 3), int)))
    assert empty["faces"] == 0 and empty["metrics"]["min_angle"]["min"] is None
    with pytest.raises(MeshInputError):
        triangle_quality_summary("not a mesh")


# ---------------------------------------------------------------- histograms
def _is_png(p):
    return p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_histograms(tmp_path):
    rng = np.random.default_rng(0)
    V = rng.random((30, 3))
    F = rng.integers(0, 30, (40, 3))
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    a = SurfaceMesh(V, F)
    p = save_quality_histograms(tmp_path / "one.png", a)
    assert _is_png(p)
    p2 = save_quality_histograms(tmp_path / "two.png", a, a.with_vertices(V * 2), labels=("in", "out"))
    assert _is_png(p2) and p2.stat().st_size > p.stat().st_size * 0.5
    # tetrahedral values with inf radius ratios and dihedral angles above 60
    tets = {"tetgen": {"min angle": rng.uniform(0, 70.5, 100), "radius ratio": np.r_[rng.uniform(1, 20, 99), np.inf]}}
    assert _is_png(save_histograms_from_values(tmp_path / "tet.png", tets, title="tets"))
    with pytest.raises(MeshInputError, match="does not exist or is not writable"):
        save_quality_histograms(tmp_path / "missing" / "x.png", a)
    with pytest.raises(MeshInputError, match="labels must differ"):
        save_quality_histograms(tmp_path / "x.png", a, a, labels=("same", "same"))


def test_agrees_with_vtk_verdict():
    """Every metric against VTK's Verdict library on random triangles in 3D, needles and
    caps included."""
    vtk = pytest.importorskip("vtk")
    rng = np.random.default_rng(11)
    n = 300
    tri = rng.normal(size=(n, 3, 3))
    tri[: n // 4, 2] = tri[: n // 4, 0] + rng.uniform(0.9, 1.1, (n // 4, 1)) * (tri[: n // 4, 1] - tri[: n // 4, 0]) \
        + 1e-3 * rng.normal(size=(n // 4, 3))  # caps and needles
    V, F = tri.reshape(-1, 3), np.arange(3 * n).reshape(n, 3)
    q = all_triangle_metrics(V, F)
    names = {
        "min_angle": vtk.vtkMeshQuality.TriangleMinAngle,
        "max_angle": vtk.vtkMeshQuality.TriangleMaxAngle,
        "aspect_ratio": vtk.vtkMeshQuality.TriangleAspectRatio,
        "radius_ratio": vtk.vtkMeshQuality.TriangleRadiusRatio,
        "edge_ratio": vtk.vtkMeshQuality.TriangleEdgeRatio,
        "scaled_jacobian": vtk.vtkMeshQuality.TriangleScaledJacobian,
        "area": vtk.vtkMeshQuality.TriangleArea,
    }
    ref = verdict_values(vtk.vtkTriangle(), V, F, names)
    for k in names:
        np.testing.assert_allclose(q[k], ref[k], rtol=1e-8, atol=1e-10, err_msg=k)

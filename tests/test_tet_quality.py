"""Tet quality metrics: analytic values, VTK's Verdict, independent formulas, degenerate tets."""

import warnings

import numpy as np
import pytest

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.volume import read_tet_mesh
from meshlab_smooth.tet.improve._kernels import QUALITY_CODES
from meshlab_smooth.tet.improve._kernels import tet_quality as kernel_quality
from meshlab_smooth.tet.mesh import LOCAL_EDGES, TetMesh
from meshlab_smooth.tet.plots import plot_quality_histograms
from meshlab_smooth.tet.quality import (
    METRICS,
    REGULAR_SOLID_ANGLE,
    SOLID_ANGLE_BOUND,
    dihedral_angles,
    quality_summary,
    solid_angles,
    tet_quality,
)

from _checks import verdict_values

T1 = np.array([[0, 1, 2, 3]])
REGULAR = np.array([[1, 1, 1], [-1, 1, -1], [1, -1, -1], [-1, -1, 1.0]])  # positive
CORNER = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])


def random_positive_tets(n=300, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 4, 3))
    p[: n // 3, 3] = p[: n // 3, :3].mean(axis=1) + 0.05 * rng.normal(size=(n // 3, 3))  # flat-ish
    vol = np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
    p[vol < 0] = p[vol < 0][:, [0, 2, 1, 3]]
    return p.reshape(-1, 3), np.arange(4 * n).reshape(n, 4)


def test_regular_tet_is_ideal():
    assert REGULAR_SOLID_ANGLE == pytest.approx(0.5513, abs=1e-4)
    q = tet_quality(REGULAR, T1)
    assert np.allclose(dihedral_angles(REGULAR, T1), 70.5288, atol=1e-4)
    assert q["min_dihedral"][0] == pytest.approx(70.528779, abs=1e-6)
    assert q["max_dihedral"][0] == pytest.approx(70.528779, abs=1e-6)
    for key in ("radius_ratio", "aspect_ratio", "aspect_gamma", "scaled_jacobian", "min_solid_angle_normalized"):
        assert q[key][0] == pytest.approx(1.0, abs=1e-12), key
    assert np.allclose(solid_angles(REGULAR, T1), 0.5513, atol=1e-4)
    assert q["volume"][0] == pytest.approx(8 / 3)


def test_right_corner_solid_angle():
    om = solid_angles(CORNER, T1)[0]
    assert om[0] == pytest.approx(np.pi / 2, abs=1e-14)
    # the other corners: Girard's theorem, sum of the three dihedral angles - pi
    dih = np.radians(dihedral_angles(CORNER, T1)[0])
    for v in range(4):
        at = [k for k, e in enumerate(LOCAL_EDGES) if v in e]
        assert om[v] == pytest.approx(dih[at].sum() - np.pi, abs=1e-12)
    assert np.allclose(np.degrees(dih[:3]), 90.0)  # edges at the right corner


def independent(p):
    """Per-tet metrics from different formulas (circumcenter solve, arccos, Girard)."""
    out = {k: [] for k in ("radius_ratio", "aspect_ratio", "min_dihedral", "max_dihedral", "solid")}
    for t in p:
        A = 2 * (t[1:] - t[0])
        rhs = (t[1:] ** 2).sum(1) - (t[0] ** 2).sum()
        R = np.linalg.norm(np.linalg.solve(A, rhs) - t[0])
        V = abs(np.linalg.det(t[1:] - t[0])) / 6
        faces = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
        S = sum(np.linalg.norm(np.cross(t[f[1]] - t[f[0]], t[f[2]] - t[f[0]])) / 2 for f in faces)
        r = 3 * V / S
        out["radius_ratio"].append(R / (3 * r))
        L = max(np.linalg.norm(t[i] - t[j]) for i in range(4) for j in range(i))
        out["aspect_ratio"].append(L / (2 * np.sqrt(6) * r))
        angles = []
        for i, j in LOCAL_EDGES:
            k, m = [x for x in range(4) if x not in (i, j)]
            e = t[j] - t[i]
            e /= np.linalg.norm(e)
            u = t[k] - t[i] - np.dot(t[k] - t[i], e) * e  # perpendicular to the edge
            w = t[m] - t[i] - np.dot(t[m] - t[i], e) * e
            angles.append(np.degrees(np.arccos(np.clip(np.dot(u, w) / np.linalg.norm(u) / np.linalg.norm(w), -1, 1))))
        out["min_dihedral"].append(min(angles))
        out["max_dihedral"].append(max(angles))
        rad = np.radians(angles)
        out["solid"].append(min(sum(rad[k] for k, e in enumerate(LOCAL_EDGES) if v in e) - np.pi for v in range(4)))
    return {k: np.array(v) for k, v in out.items()}


def test_agrees_with_independent_formulas():
    pts, tets = random_positive_tets(200, seed=3)
    q = tet_quality(pts, tets)
    ind = independent(pts[tets])
    assert np.allclose(q["radius_ratio"], ind["radius_ratio"], rtol=1e-8)
    assert np.allclose(q["aspect_ratio"], ind["aspect_ratio"], rtol=1e-8)
    assert np.allclose(q["min_dihedral"], ind["min_dihedral"], atol=1e-6)
    assert np.allclose(q["max_dihedral"], ind["max_dihedral"], atol=1e-6)
    assert np.allclose(q["min_solid_angle"], ind["solid"], atol=1e-8)


@pytest.mark.parametrize("measure, column, scale", [
    ("min_dihedral", "min_dihedral", 1.0 / np.degrees(np.arccos(1.0 / 3.0))),
    ("solid_angle", "min_solid_angle_normalized", 1.0),
    ("radius_ratio", "radius_ratio", None),
])
def test_improvement_kernel_quality_agrees_with_the_numpy_metrics(measure, column, scale):
    """The scalar numba kernel the improver ranks tets by is the numpy metric, rescaled."""
    p, t = random_positive_tets(400, seed=7)
    ref = tet_quality(p, t, metrics=[column])[column]
    ref = 1.0 / ref if scale is None else ref * scale
    got = np.array([kernel_quality(p, *map(int, row), QUALITY_CODES[measure]) for row in t])
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-12)
    # a reflected tet is invalid for the kernel whatever its shape
    assert kernel_quality(p, int(t[0, 1]), int(t[0, 0]), int(t[0, 2]), int(t[0, 3]),
                          QUALITY_CODES[measure]) == -1.0


def test_agrees_with_vtk_verdict():
    vtk = pytest.importorskip("vtk")
    pts, tets = random_positive_tets(300, seed=5)
    q = tet_quality(pts, tets)
    names = {
        "radius_ratio": vtk.vtkMeshQuality.TetRadiusRatio,
        "aspect_ratio": vtk.vtkMeshQuality.TetAspectRatio,
        "aspect_gamma": vtk.vtkMeshQuality.TetAspectGamma,
        "scaled_jacobian": vtk.vtkMeshQuality.TetScaledJacobian,
        "volume": vtk.vtkMeshQuality.TetVolume,
        "verdict_min_angle": vtk.vtkMeshQuality.TetMinAngle,
    }
    ref = verdict_values(vtk.vtkTetra(), pts, tets, names)
    for k in names:
        if k in q:
            assert np.allclose(q[k], ref[k], rtol=1e-10, atol=1e-12), k
    # Verdict's TetMinAngle takes acos of face normals that are not consistently
    # oriented (ab x bc and ad x cd point inward, ab x ad and bc x cd outward), so
    # at edges 0-2 and 1-3 it sees 180 - angle: it is min(D01, 180 - D02, D03, D12,
    # 180 - D13, D23), not the minimum dihedral. That still checks all six angles.
    mins = ref["verdict_min_angle"]
    D = dihedral_angles(pts, tets)
    verdict_style = np.minimum.reduce([D[:, 0], 180 - D[:, 1], D[:, 2], D[:, 3], 180 - D[:, 4], D[:, 5]])
    assert np.allclose(verdict_style, mins, rtol=1e-9)
    assert np.allclose(D.min(axis=1), q["min_dihedral"])
    assert not np.allclose(q["min_dihedral"], mins)


def test_flat_and_collapsed_tets_get_worst_values_without_nan_or_warnings():
    cases = {
        "coplanar": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]],
        "vertex in face": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, 0.0]],
        "collinear": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]],
        "two coincide": [[0, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 1.0]],
        "all coincide": [[1, 2, 3]] * 4,
    }
    pts = np.array([p for c in cases.values() for p in c], dtype=float)
    tets = np.arange(len(pts)).reshape(-1, 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = tet_quality(pts, tets)
        s = quality_summary(q)
        dih = dihedral_angles(pts, tets)
        om = solid_angles(pts, tets)
    for k, v in q.items():
        assert not np.any(np.isnan(v)), k
    assert not np.any(np.isnan(dih)) and not np.any(np.isnan(om))
    assert np.all(np.isinf(q["radius_ratio"])) and np.all(np.isinf(q["aspect_ratio"]))
    assert np.all(np.isinf(q["aspect_gamma"]))
    assert np.all(q["min_dihedral"] == 0) and np.all(q["max_dihedral"] == 180)
    assert np.all(q["min_solid_angle"] == 0) and np.all(q["scaled_jacobian"] == 0)
    assert np.all(q["volume"] == 0)
    assert s["degenerate"] == 5 and s["slivers"] == 5 and s["share_below_solid_angle_bound"] == 1.0
    assert s["radius_ratio_p50"] == np.inf and not any(np.isnan(v) for v in s.values() if isinstance(v, float))
    assert om[1].max() == pytest.approx(2 * np.pi)  # vertex inside the opposite triangle


def test_inverted_tets():
    inv = REGULAR[[1, 0, 2, 3]]
    q = tet_quality(inv, T1)
    assert np.isinf(q["radius_ratio"][0]) and q["min_dihedral"][0] == 0
    assert q["scaled_jacobian"][0] == pytest.approx(-1.0) and q["volume"][0] < 0
    q2 = tet_quality(inv, T1, inverted_is_worst=False)
    assert q2["radius_ratio"][0] == pytest.approx(1.0) and q2["min_solid_angle_normalized"][0] == pytest.approx(1.0)
    assert quality_summary(inv, T1)["inverted"] == 1


def test_summary_counts():
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.02]])  # near-flat, good face angles
    needle = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 3.0]])
    pts = np.vstack([REGULAR, sliver, needle])
    tets = np.arange(12).reshape(3, 4)
    tets[1] = tets[1][[0, 2, 1, 3]] if np.linalg.det(sliver[1:] - sliver[0]) < 0 else tets[1]
    tets[2] = tets[2][[0, 2, 1, 3]] if np.linalg.det(needle[1:] - needle[0]) < 0 else tets[2]
    q = tet_quality(pts, tets)
    s = quality_summary(pts, tets)
    assert s["n_tets"] == 3 and s["inverted"] == 0 and s["degenerate"] == 0
    assert s["slivers"] == int(np.sum(q["radius_ratio"] > 10)) == 2
    assert s["min_dihedral_below_10"] == int(np.sum(q["min_dihedral"] < 10))
    assert s["min_dihedral_below_20"] == int(np.sum(q["min_dihedral"] < 20))
    assert s["solid_angle_bound_sr"] == pytest.approx(0.175 * np.pi / 3)
    assert s["share_below_solid_angle_bound"] == pytest.approx(np.mean(q["min_solid_angle"] < SOLID_ANGLE_BOUND))
    assert s["share_below_solid_angle_bound"] == pytest.approx(2 / 3)
    for k in METRICS:
        for stat in ("min", "max", "mean", "p1", "p5", "p50"):
            assert f"{k}_{stat}" in s
    assert s["min_dihedral_max"] == pytest.approx(70.528779, abs=1e-6)
    assert s["radius_ratio_p50"] in q["radius_ratio"]  # an actual tet value


def test_bad_arguments():
    with pytest.raises(MeshInputError, match="unknown tet metric"):
        tet_quality(REGULAR, T1, metrics=["nope"])
    with pytest.raises(MeshInputError, match="points and tets"):
        tet_quality(REGULAR)
    with pytest.raises(MeshInputError, match=r"ids must lie in \[0, 4\)"):
        tet_quality(REGULAR, [[0, 1, 2, 7]])


def test_real_mesh_summary_and_histograms(shared_meshes, tmp_path):
    octa = read_tet_mesh(shared_meshes / "tet" / "octahedron.node")
    s = quality_summary(octa)
    assert s["n_tets"] == 1224
    assert s["min_dihedral_below_10"] / s["n_tets"] == pytest.approx(0.015, abs=0.002)  # README: 1.5%
    assert s["inverted"] == 0 and s["min_dihedral_min"] > 0
    elbow = read_tet_mesh(shared_meshes / "tet" / "elbow.mesh")
    png = plot_quality_histograms([elbow, octa], tmp_path / "h.png", labels=["elbow", "octahedron"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    one = plot_quality_histograms(tet_quality(octa), tmp_path / "one.png")
    assert one.stat().st_size > 1000
    with pytest.raises(MeshInputError, match="does not exist"):
        plot_quality_histograms(octa, tmp_path / "missing" / "h.png")


def test_quality_of_tetmesh_equals_arrays(shared_meshes):
    elbow = read_tet_mesh(shared_meshes / "tet" / "elbow.mesh")
    a = tet_quality(elbow)
    b = tet_quality(elbow.points, elbow.tets)
    assert all(np.array_equal(a[k], b[k]) for k in METRICS)
    assert np.all(a["volume"] > 0) and isinstance(elbow, TetMesh)


def test_shape_metrics_invariant_under_similarity_and_even_permutation():
    pts, tets = random_positive_tets(100, seed=11)
    q = tet_quality(pts, tets)
    rng = np.random.default_rng(2)
    rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(rot) < 0:
        rot[:, 0] *= -1
    moved = 3.7 * pts @ rot.T + [10.0, -4.0, 2.5]
    perm = tets[:, [1, 2, 0, 3]]  # a 3-cycle keeps the orientation
    for other in (tet_quality(moved, tets), tet_quality(pts, perm)):
        for k in METRICS:
            if k == "volume":
                continue
            assert np.allclose(other[k], q[k], rtol=1e-7, atol=1e-9), k
    assert np.allclose(tet_quality(moved, tets)["volume"], 3.7**3 * q["volume"])


def test_flat_tet_with_cocircular_vertices_is_a_sliver_not_perfect():
    """Four points almost on one circle: the Cayley-Menger product cancels to 0 there;
    the radius ratio must be huge (a sliver), never 0."""
    theta = np.array([0.0, 1.3, 2.9, 4.4])
    for lift in (1e-3, 1e-6, 1e-9):
        points = np.c_[np.cos(theta), np.sin(theta), [0.0, 0.0, 0.0, lift]]
        tets = np.array([[0, 1, 2, 3]])
        rr = tet_quality(points, tets, metrics=["radius_ratio"], inverted_is_worst=False)["radius_ratio"]
        assert rr[0] > 10.0 and rr[0] > 0.1 / lift

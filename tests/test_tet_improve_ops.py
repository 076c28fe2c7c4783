"""Edge removal (the solid-angle paper's ES, Table 1), 2-3 / 3-2 / 4-4 flips and smoothing of tet meshes."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.improve._core import WorkMesh
from meshlab_smooth.tet.improve.edge_removal import remove_edge, remove_edges
from meshlab_smooth.tet.improve.flips import flip_tet_mesh
from meshlab_smooth.tet.improve.smoothing import METHODS, smooth_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh, tet_orientation

from _tet_improve_helpers import check_invariants, small_ball


def ring_mesh(n: int, h: float = 0.5, jitter: float = 0.0, seed: int = 0) -> TetMesh:
    """n tets around the edge a=(0,0,-h), b=(0,0,h) with a convex ring polygon."""
    rng = np.random.default_rng(seed)
    ang = 2 * np.pi * np.arange(n) / n + jitter * rng.uniform(-1, 1, n) / n
    ring = np.stack([np.cos(ang), np.sin(ang), 0.05 * rng.uniform(-1, 1, n) * (jitter > 0)], axis=1)
    pts = np.vstack([[0, 0, -h], [0, 0, h], ring])
    tets = [[0, 1, 2 + i, 2 + (i + 1) % n] for i in range(n)]
    return TetMesh(pts, tets, orient="fix")


@pytest.fixture(scope="module")
def ball():
    return small_ball()


def test_to_tetmesh_release_empties_the_work_mesh(ball):
    """release=True hands the arrays back before the new mesh is validated: the same mesh out."""
    wm, kept = WorkMesh(ball), WorkMesh(ball)
    out = wm.to_tetmesh(release=True)
    assert wm.n_tets == 0 and wm.T.size == 0 and wm.P.size == 0
    ref = kept.to_tetmesh()
    assert np.array_equal(out.tets, ref.tets) and np.array_equal(out.points, ref.points)


@pytest.mark.parametrize("n", [4, 5, 6, 8, 12, 16, 20])
def test_edge_swap_table1(n):
    """Seed 0's Table 1: ES on n >= 4 tets gives 2n - 4 tets, n - 2 solid angles at
    each end vertex (was n) and at most 4 tets on every new edge."""
    mesh = ring_mesh(n, jitter=0.5, seed=n)
    wm = WorkMesh(mesh)
    made = remove_edge(wm, 0, 1, require_improvement=False, max_ring=20)
    assert made == 2 * n - 4
    out = wm.to_tetmesh()
    check_invariants(mesh, out, frozen=False)
    assert out.n_tets == 2 * n - 4
    tets = out.tets
    ia, ib = out.point_map[0], out.point_map[1]
    assert (tets == ia).any(axis=1).sum() == n - 2
    assert (tets == ib).any(axis=1).sum() == n - 2
    assert not ((tets == ia).any(axis=1) & (tets == ib).any(axis=1)).any()  # edge ab is gone
    ring = {int(out.point_map[2 + i]) for i in range(n)}
    for e in out.edges:
        if int(e[0]) in ring and int(e[1]) in ring:
            k = len(out.edge_tets(int(np.flatnonzero((out.edges == e).all(axis=1))[0])))
            assert k <= 4
    # Table 1's "max solid angles from one vertex: n -> n - 2" is about a and b (the
    # only vertices with n before; asserted above). A ring vertex gets two tets per
    # ring triangle it is in: which triangulation the DP picks is a quality matter.
    counts = np.bincount(tets.ravel(), minlength=out.n_points)
    ring_ids = np.array(sorted(ring))
    in_tris = np.array([((tets == r).any(axis=1) & (tets == ia).any(axis=1)).sum() for r in ring_ids])
    assert (counts[ring_ids] == 2 * in_tris).all()
    assert in_tris.sum() == 3 * (n - 2)


def test_edge_removal_only_when_better():
    # a long edge through a flat ring: old tets are needles, removal improves
    for n, made in ((4, 4), (5, 6)):
        mesh = ring_mesh(n, h=3.0)
        wm = WorkMesh(mesh, quality="combined")
        before = wm.min_quality()
        assert remove_edge(wm, 0, 1) == made
        assert wm.min_quality() > before
    # a short edge through the ring (good tets, flat polygon): removal would make slivers
    mesh = ring_mesh(6, h=0.8)
    wm = WorkMesh(mesh)
    assert remove_edge(wm, 0, 1) == 0
    assert wm.n_tets == 6


def test_flip23_and_32():
    # two tets sharing a face, convex union: 2-3 by quality
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0], [0.5, 0.3, 0.15], [0.5, 0.3, -0.15]])
    mesh = TetMesh(pts, [[0, 1, 2, 3], [0, 1, 2, 4]], orient="fix")
    out, st = flip_tet_mesh(mesh, "quality")
    assert out.n_tets == 3 and st["flips"] == 1
    check_invariants(mesh, out, frozen=False)
    # and back: the 3 tets around the new edge, flattened the other way, 3-2
    pts2 = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0], [0.5, 0.3, 1.0], [0.5, 0.3, -1.0]])
    mesh3 = TetMesh(pts2, out.tets, orient="fix")
    out2, st2 = flip_tet_mesh(mesh3, "quality")
    assert out2.n_tets == 2
    # Delaunay criterion: the flat pair is non-Delaunay and flips
    out3, st3 = flip_tet_mesh(mesh, "delaunay", mode="naive")
    assert out3.n_tets == 3


def test_delaunay_flips_keep_invariants(ball):
    rng = np.random.default_rng(1)
    p = ball.points.copy()
    inner = ball.interior_vertices
    h = 0.3 * np.median(np.linalg.norm(np.diff(ball.points[ball.edges], axis=1)[:, 0], axis=1))
    for _ in range(20):  # perturb while keeping every tet valid
        trial = p.copy()
        trial[inner] += rng.normal(scale=h, size=(len(inner), 3))
        if (tet_orientation(trial, ball.tets) > 0).all():
            p = trial
            break
        h *= 0.5
    mesh = ball.with_points(p)
    for mode in ("naive", "guarded"):
        out, st = flip_tet_mesh(mesh, "delaunay", mode=mode)
        check_invariants(mesh, out)
        assert st["flips"] > 0
    s0 = int((mesh.orientation() > 0).sum())
    assert s0 == mesh.n_tets


@pytest.mark.parametrize("method", METHODS)
def test_smoothing_methods(ball, method):
    from meshlab_smooth.tet.improve._core import WorkMesh as W

    out, st = smooth_tet_mesh(ball, method, iterations=2)
    check_invariants(ball, out)
    assert np.array_equal(out.tets, ball.tets)  # no flipping: same connectivity
    before = W(ball).min_quality()
    after = W(out).min_quality()
    if method != "laplacian":  # Algorithm 1 without flips never lowers the worst star
        assert after >= before
    if method in ("optimize", "cvt", "odt", "smart_laplacian"):
        assert st["moved"] > 0
    moved = np.linalg.norm(out.points - ball.points, axis=1)
    assert moved[ball.boundary_vertices].max() == 0.0


@pytest.mark.parametrize("mode", ["guarded", "naive"])
def test_smoothing_with_flips(ball, mode):
    out, st = smooth_tet_mesh(ball, "cvt", iterations=2, flip=True, flip_mode=mode)
    check_invariants(ball, out)
    from meshlab_smooth.tet.quality import quality_summary

    if mode == "guarded":
        assert quality_summary(out)["slivers"] <= quality_summary(ball)["slivers"]


def test_edge_removal_sweep(ball):
    out, st = remove_edges(ball, max_ring=20)
    check_invariants(ball, out)
    assert st["removals"] > 0
    assert WorkMesh(out).min_quality() >= WorkMesh(ball).min_quality()


def test_bad_arguments(ball):
    with pytest.raises(MeshInputError, match="unknown smoothing method"):
        smooth_tet_mesh(ball, "nope")
    with pytest.raises(MeshInputError, match="criterion"):
        flip_tet_mesh(ball, "sideways")
    with pytest.raises(MeshInputError, match="max_ring"):
        remove_edges(ball, max_ring=99)
    with pytest.raises(MeshInputError, match="quality"):
        WorkMesh(ball, quality="pretty")

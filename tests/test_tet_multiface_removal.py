"""Multi-face removal (Shewchuk 2002): the inverse of edge removal, with the best set of faces."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.improve._core import WorkMesh
from meshlab_smooth.tet.improve.edge_removal import remove_edge
from meshlab_smooth.tet.improve.multiface_removal import remove_faces
from meshlab_smooth.tet.mesh import TetMesh

from _tet_improve_helpers import check_invariants, small_ball


def sandwich(n: int, h: float, seed: int = 0) -> TetMesh:
    """The 2n - 4 tets of a ring polygon's triangulation joined to a = (0, 0, -h) and b = (0, 0, h):
    n tets around edge a-b with the edge removed."""
    rng = np.random.default_rng(seed)
    ang = 2 * np.pi * np.arange(n) / n + 0.5 * rng.uniform(-1, 1, n) / n
    ring = np.stack([np.cos(ang), np.sin(ang), 0.05 * rng.uniform(-1, 1, n)], axis=1)
    pts = np.vstack([[0, 0, -h], [0, 0, h], ring])
    mesh = TetMesh(pts, [[0, 1, 2 + i, 2 + (i + 1) % n] for i in range(n)], orient="fix")
    wm = WorkMesh(mesh)
    assert remove_edge(wm, 0, 1, require_improvement=False) == 2 * n - 4
    return wm.to_tetmesh()


@pytest.mark.parametrize("n", [4, 5, 6])
def test_removal_restores_the_edge_through_the_sandwiched_faces(n):
    """a-b as long as a ring edge: the n tets around the edge beat the flat ones of the triangulated
    ring, and the removal takes all n - 2 sandwiched faces at once (a 2-3 flip takes one)."""
    mesh = sandwich(n, h=np.sin(np.pi / n), seed=n)
    out, st = remove_faces(mesh)
    check_invariants(mesh, out)  # valid, conforming, same volume, same boundary triangles
    assert st["removals"] == 1
    assert out.n_tets == n and out.n_points == mesh.n_points
    a, b = out.point_map[0], out.point_map[1]
    assert ((out.tets == a).any(axis=1) & (out.tets == b).any(axis=1)).all()  # every tet on edge a-b
    assert WorkMesh(out).min_quality() > WorkMesh(mesh).min_quality()


def test_a_partial_set_when_that_is_best():
    """An eight-tet ring with a jittered polygon: the best set is a part of the six faces."""
    mesh = sandwich(8, h=np.sin(np.pi / 8), seed=8)
    out, st = remove_faces(mesh)
    check_invariants(mesh, out)
    assert st["removals"] >= 1 and mesh.n_tets > out.n_tets > 8
    assert WorkMesh(out).min_quality() > WorkMesh(mesh).min_quality()


def test_removal_only_when_better():
    """Six good tets around an edge (regular hexagon, a-b as long as its sides): every face is
    sandwiched between two ring vertices, and no removal (here, 2-3 flips) makes them better."""
    ang = 2 * np.pi * np.arange(6) / 6
    pts = np.vstack([[0, 0, -0.5], [0, 0, 0.5], np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], axis=1)])
    mesh = TetMesh(pts, [[0, 1, 2 + i, 2 + (i + 1) % 6] for i in range(6)], orient="fix")
    out, st = remove_faces(mesh)
    assert st["removals"] == 0
    assert np.array_equal(np.sort(np.sort(out.tets, axis=1), axis=0), np.sort(np.sort(mesh.tets, axis=1), axis=0))


def test_a_vertex_inside_the_sandwiched_faces_is_kept():
    """Six faces around an inner vertex c, all sandwiched between u and w, and the six tets around
    u-w much better than the twelve: but removing all six faces would leave c in no tet."""
    ang = 2 * np.pi * np.arange(6) / 6
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], axis=1)
    pts = np.vstack([[0, 0, 0.5], [0, 0, -0.5], [0.12, 0.07, 0.0], ring])
    tets = []
    for i in range(6):
        p, q = 3 + i, 3 + (i + 1) % 6
        tets += [[0, 2, p, q], [1, 2, p, q]]
    mesh = TetMesh(pts, tets, orient="fix")
    out, st = remove_faces(mesh, max_passes=1)
    check_invariants(mesh, out)
    assert out.n_points == mesh.n_points  # c is still a vertex of some tet
    assert WorkMesh(out).min_quality() >= WorkMesh(mesh).min_quality()


def test_sweep_on_a_ball_keeps_the_boundary_and_raises_the_worst():
    ball = small_ball()
    out, st = remove_faces(ball)
    check_invariants(ball, out)
    assert st["removals"] > 0
    assert out.n_points == ball.n_points
    assert WorkMesh(out).min_quality() >= WorkMesh(ball).min_quality()


def test_one_face_is_the_23_flip():
    """max_faces=1: two tets sharing a face with a convex union become three (the 2-3 flip)."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0], [0.5, 0.3, 0.15], [0.5, 0.3, -0.15]])
    mesh = TetMesh(pts, [[0, 1, 2, 3], [0, 1, 2, 4]], orient="fix")
    out, st = remove_faces(mesh, max_faces=1)
    assert out.n_tets == 3 and st["removals"] == 1
    check_invariants(mesh, out)


def test_bad_max_faces():
    with pytest.raises(MeshInputError, match="max_faces"):
        remove_faces(small_ball(), max_faces=0)

"""Edge split and edge collapse on the surface layer: topology kept, adjacency exact, refusals."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshlab_smooth.samples import jittered_patch
from meshlab_smooth.surface.geometry import face_normals, largest_corner_move
from meshlab_smooth.surface.operators import (
    REMOVED,
    collapse_edge_nb,
    collapse_ok_nb,
    compact,
    editable_mesh,
    scratch,
    split_edge_nb,
)
from meshlab_smooth.surface.topology import Topology

COS_90 = 0.0  # any face normal within 90 degrees of its reference


def _editable(V, F, spare=64, locked=None):
    topo = Topology(F, len(V)).check()
    lk = np.zeros(F.shape, bool) if locked is None else locked
    return editable_mesh(V, topo.F, topo.N, topo.vf, lk, face_normals(V, topo.F), spare)


def _euler(V, F):
    e = np.unique(np.sort(np.c_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]].reshape(-1, 2), axis=1), axis=0)
    return len(V) - len(e) + len(F)


def _boundary_loops(F, n):
    from meshlab_smooth.surface import SurfaceMesh

    return len(SurfaceMesh(np.zeros((n, 3)), F).boundary_loops)


def _check(M, euler, loops):
    """The edited mesh is a consistently oriented manifold of the same topology, and the edited
    adjacency is exactly the one computed from scratch."""
    c = compact(M)
    topo = Topology(c.F, len(c.V)).check()  # raises on non-manifold or inconsistent faces
    np.testing.assert_array_equal(c.N, topo.N)
    assert _euler(c.V, c.F) == euler and _boundary_loops(c.F, len(c.V)) == loops
    assert np.all(np.isin(np.arange(len(c.V)), c.F)), "a vertex lost all its faces"
    # vf points at a live face holding the vertex
    nv = int(M.cnt[0])
    for v in range(nv):
        if M.vf[v] != REMOVED:
            assert M.F[M.vf[v], 0] >= 0 and v in M.F[M.vf[v]]
    return c


def _sphere():
    s = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(s.vertices, float), np.asarray(s.faces, np.int64)


def _patch():
    s = jittered_patch(n=8, seed=3)
    return s.vertices, s.faces


@pytest.mark.parametrize("shape, euler, loops", [(_sphere, 2, 0), (_patch, 1, 1)])
def test_random_splits_keep_topology_and_adjacency(shape, euler, loops):
    V, F = shape()
    M = _editable(V, F, spare=150)
    rng = np.random.default_rng(0)
    for _ in range(150):
        f = int(rng.integers(int(M.cnt[1])))
        i = int(rng.integers(3))
        a, b = M.F[f, i], M.F[f, (i + 1) % 3]
        x, y, z = 0.5 * (M.V[a] + M.V[b])
        m = split_edge_nb(M, f, i, x, y, z)
        assert m == M.cnt[0] - 1
    c = _check(M, euler, loops)
    assert len(c.V) == len(V) + 150 and len(c.F) > len(F) + 150
    np.testing.assert_array_equal(c.V[: len(V)], V)  # input vertices keep their rows
    # every new face keeps its parent's orientation: normals agree with the input's
    n_new = face_normals(c.V, c.F)
    assert np.all(np.einsum("ij,ij->i", n_new, face_normals(V, F)[c.origin]) > 0.99)


@pytest.mark.parametrize("shape, euler, loops", [(_sphere, 2, 0), (_patch, 1, 1)])
def test_random_collapses_keep_topology_and_adjacency(shape, euler, loops):
    V, F = shape()
    M = _editable(V, F)
    bufs = scratch()
    rng = np.random.default_rng(1)
    done = refused = 0
    for _ in range(400):
        f = int(rng.integers(int(M.cnt[1])))
        if M.F[f, 0] < 0:
            continue
        i = int(rng.integers(3))
        a, b = M.F[f, i], M.F[f, (i + 1) % 3]
        remove_first = bool(rng.integers(2))  # both directions of the same half-edge
        gone, kept = (a, b) if remove_first else (b, a)
        keep = M.V[kept].copy() if loops else 0.5 * (M.V[a] + M.V[b])  # boundary: keep it where it is
        before = (M.F.copy(), M.N.copy(), M.vf.copy(), M.V.copy())
        if collapse_edge_nb(M, f, i, remove_first, *keep, COS_90, *bufs):
            done += 1
            assert M.vf[gone] == REMOVED and M.vf[kept] >= 0 and M.F[f, 0] == -1
        else:
            refused += 1  # a refusal changes nothing
            for x, y in zip(before, (M.F, M.N, M.vf, M.V)):
                np.testing.assert_array_equal(x, y)
    c = _check(M, euler, loops)
    assert done > 20 and refused > 0
    assert len(c.V) == len(V) - done
    assert np.all(np.einsum("ij,ij->i", face_normals(c.V, c.F), M.RN[np.nonzero(M.F[: M.cnt[1], 0] >= 0)[0]]) > 0)


def test_split_keeps_the_lock_on_both_halves_and_collapse_merges_locks():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0.0]])
    F = np.array([[0, 1, 2], [1, 0, 3]])
    locked = np.zeros((2, 3), bool)
    locked[0, 0] = locked[1, 0] = True  # edge 0-1 is a feature
    M = _editable(V, F, locked=locked)
    m = split_edge_nb(M, 0, 0, 0.5, 0.0, 0.0)
    c = compact(M)
    locked_edges = {tuple(sorted((int(c.F[f, k]), int(c.F[f, (k + 1) % 3])))) for f, k in zip(*np.nonzero(c.locked))}
    assert locked_edges == {(0, m), (1, m)}
    # collapsing m into 1 along the feature: the two halves become one locked edge again
    f = next(f for f in range(int(M.cnt[1])) if M.F[f, 0] >= 0 and m in M.F[f] and 1 in M.F[f]
             and M.F[f, (list(M.F[f]).index(m) + 1) % 3] == 1)
    i = list(M.F[f]).index(m)
    assert collapse_edge_nb(M, f, i, True, *M.V[1], COS_90, *scratch())
    c = compact(M)
    locked_edges = {tuple(sorted((int(c.F[f, k]), int(c.F[f, (k + 1) % 3])))) for f, k in zip(*np.nonzero(c.locked))}
    assert locked_edges == {(0, 1)}
    _check(M, 1, 1)


def test_split_without_spare_rows_changes_nothing():
    V, F = _patch()
    M = _editable(V, F, spare=0)
    snap = [a.copy() for a in M]
    assert split_edge_nb(M, 0, 0, 0.0, 0.0, 0.0) == -1
    for x, y in zip(snap, M):
        np.testing.assert_array_equal(x, y)


def _any_collapse(M):
    bufs = scratch()
    for f in range(int(M.cnt[1])):
        for i in range(3):
            if M.F[f, 0] >= 0 and collapse_ok_nb(M, f, i, *M.V[M.F[f, (i + 1) % 3]], COS_90, *bufs):
                return f, i
    return None


def test_tetrahedron_and_lone_triangle_never_collapse():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert _any_collapse(_editable(V, F)) is None  # would fold into a double face
    assert _any_collapse(_editable(V[:3], np.array([[0, 1, 2]]))) is None  # would vanish


def test_octahedron_collapses_down_to_a_tetrahedron_and_stops():
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    hull = trimesh.Trimesh(V, process=False).convex_hull
    V, F = np.asarray(hull.vertices, float), np.asarray(hull.faces, np.int64)
    M = _editable(V, F)
    bufs = scratch()
    steps = 0
    while (fi := _any_collapse(M)) is not None:
        f, i = fi
        # keep a vertex where it is: every face stays a face of the convex solid
        assert collapse_edge_nb(M, f, i, True, *M.V[M.F[f, (i + 1) % 3]], COS_90, *bufs)
        steps += 1
        _check(M, 2, 0)
    assert steps == 2 and len(compact(M).F) == 4


def test_interior_edge_between_two_boundary_vertices_is_refused():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    F = np.array([[0, 1, 2], [0, 2, 3]])
    M = _editable(V, F)
    bufs = scratch()
    # the diagonal 0-2 is interior, both ends on the boundary
    assert not collapse_ok_nb(M, 0, 2, *M.V[0], COS_90, *bufs)
    assert not collapse_ok_nb(M, 1, 0, *M.V[2], COS_90, *bufs)


def test_link_condition_refuses_a_collapse_that_would_pinch_a_tube():
    # an open triangular tube: the ring edge 0-1 has a second common neighbour (2) besides its
    # opposite vertex, so collapsing it would glue the tube into a non-manifold pinch
    ring = np.array([[np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 3, endpoint=False)])
    V = np.r_[np.c_[ring, np.zeros(3)], np.c_[ring, np.ones(3)]]
    F = []
    for k in range(3):
        a, b = k, (k + 1) % 3
        F += [[a, b, b + 3], [a, b + 3, a + 3]]
    F = np.array(F)
    M = _editable(V, F)
    bufs = scratch()
    for f in range(len(F)):
        for i in range(3):
            a, b = M.F[f, i], M.F[f, (i + 1) % 3]
            if (a < 3) == (b < 3):  # ring edges
                assert not collapse_ok_nb(M, f, i, *M.V[b], COS_90, *bufs)


def test_a_collapse_that_would_invert_a_face_is_refused():
    # planar fan around vertex 0; moving the kept vertex far out across the fan inverts faces
    ang = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    V = np.r_[[[0.0, 0, 0]], np.c_[np.cos(ang), np.sin(ang), np.zeros(6)]]
    F = np.array([[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)])
    M = _editable(V, F)
    bufs = scratch()
    f, i = 0, 0  # half-edge 0 -> 1: 0 goes, 1 stays
    assert collapse_ok_nb(M, f, i, *M.V[1], COS_90, *bufs)
    assert not collapse_ok_nb(M, f, i, -3.0, 0.0, 0.0, COS_90, *bufs)  # across the fan: faces flip over


def test_largest_corner_move_bounds_a_face_distance():
    """The largest corner displacement of every face; a face's distance to a plane grows by no more."""
    rng = np.random.default_rng(5)
    then = rng.normal(size=(50, 3, 3))
    now = then + rng.normal(scale=0.1, size=(50, 3, 3))
    move = largest_corner_move(now, then)
    assert np.allclose(move, np.linalg.norm(now - then, axis=2).max(axis=1), rtol=0, atol=1e-15)
    # distance to the plane z = 0 of the face's points (its corners and centroid): within the bound
    for X0, X1, m in zip(then, now, move):
        for w in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1 / 3, 1 / 3, 1 / 3]):
            assert abs(np.dot(w, X1[:, 2])) <= abs(np.dot(w, X0[:, 2])) + m + 1e-12

"""Vertex insertion with a quality-maximising cavity (Stellar's insertion)."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.tet.improve._core import MAX_STAR, WorkMesh
from meshlab_smooth.tet.improve._kernels import orient, tet_quality
from meshlab_smooth.tet.improve.cavity_insertion import (
    MAX_TREE, best_cavity, cavity_insertion_sweep, cavity_star, insert_at,
)
from meshlab_smooth.tet.quality import quality_summary

from _tet_improve_helpers import check_invariants, small_ball


@pytest.fixture(scope="module")
def ball():
    return small_ball(subdivisions=2, volume=0.004)


def _bufs():
    return np.empty(MAX_STAR, np.int64), np.empty(MAX_STAR), np.empty(MAX_STAR, np.int64)


def _snapshot(wm):
    alive = wm.alive()
    return np.sort(np.sort(wm.T[alive], axis=1), axis=0), wm.n_tets, int(wm.cnt[0])


def test_best_cavity_star_is_valid_and_contains_the_tet(ball):
    wm = WorkMesh(ball)
    P, T, N, VT, VF, Q, FREE, MARK, cnt = wm.arrays
    node = np.empty(MAX_TREE, np.int64)
    cav = np.empty(MAX_TREE, np.int64)
    new = np.empty((4 * MAX_TREE, 4), np.int64)
    newq = np.empty(4 * MAX_TREE)
    m = int(cnt[0])
    checked = 0
    for t in np.argsort(Q[: wm.high])[:40]:
        P[m] = P[T[t]].mean(axis=0)
        nc, nnew, worst = cavity_star(P, T, N, MARK, cnt, t, m, wm.qm, 4, np.inf, node, cav, new, newq)
        assert nc > 0  # the centroid sees the faces of its own tet
        assert cav[0] == t and len(set(cav[:nc].tolist())) == nc
        # every new tet is positive, and the star has one tet per cavity face
        assert all(orient(P, *new[s]) == 1 for s in range(nnew))
        assert worst == pytest.approx(min(tet_quality(P, *new[s], wm.qm) for s in range(nnew)))
        faces = [tuple(sorted(np.delete(T[u], i))) for u in cav[:nc] for i in range(4)]
        inner = {f for f in faces if faces.count(f) == 2}
        assert nnew == len([f for f in faces if f not in inner])
        # the new tets fill exactly the cavity's volume
        vol = lambda rows: sum(np.linalg.det(P[r[1:]] - P[r[0]]) for r in rows) / 6.0
        assert vol(new[:nnew]) == pytest.approx(vol(T[cav[:nc]]), rel=1e-9)
        checked += 1
    assert checked == 40
    # depth 0 is the tet alone
    assert best_cavity(P, T, N, MARK, cnt, int(np.argmin(Q[: wm.high])), m, wm.qm, 0, node, cav, np.inf) in (0, 1)


def test_insert_at_keeps_invariants_or_changes_nothing(ball):
    wm = WorkMesh(ball)
    star, qbuf, slots = _bufs()
    before = wm.min_quality()
    made = rejected = 0
    for t in np.argsort(wm.Q[: wm.high])[:60]:
        if wm.T[t, 0] < 0:
            continue
        snap = _snapshot(wm)
        row = wm.T[t].copy()
        p = wm.P[wm.T[t]].mean(axis=0)
        r = insert_at(*wm.arrays, t, p[0], p[1], p[2], wm.qm, 5, 8, star, qbuf, slots, 0.3, np.inf, 2, 2, 0.8)
        if r > 0:
            made += 1
            assert int(wm.cnt[0]) == snap[2] + 1
        else:
            rejected += 1
            # nothing changed, and the tet is back in its own slot
            s2 = _snapshot(wm)
            assert np.array_equal(s2[0], snap[0]) and s2[1:] == snap[1:]
            assert np.array_equal(np.sort(wm.T[t]), np.sort(row))
    assert made > 0
    out = wm.to_tetmesh()
    check_invariants(ball, out)
    assert wm.min_quality() >= before


def test_cavity_sweep_raises_the_worst_quality(ball):
    wm = WorkMesh(ball, spare=1.0)
    q0 = wm.min_quality()
    bad = np.flatnonzero(wm.Q[: wm.high] < 0.5)
    bad = bad[np.argsort(wm.Q[bad])]
    done, full = cavity_insertion_sweep(*wm.arrays, bad, wm.qm, 0.5, 6, 8, 0.5, 2, 2, 2, 0.9)
    assert not full and done > 0
    out = wm.to_tetmesh()
    check_invariants(ball, out)
    assert wm.min_quality() > q0
    assert quality_summary(out)["slivers"] == 0


def test_frozen_boundary_vertices_never_move(ball):
    wm = WorkMesh(ball, spare=1.0)
    bad = np.argsort(wm.Q[: wm.high])[:200]
    cavity_insertion_sweep(*wm.arrays, bad, wm.qm, 0.6, 6, 8, 0.6, 2, 2, 2, 0.5)
    bv = ball.boundary_vertices
    assert np.array_equal(wm.P[bv], ball.points[bv])
    out = wm.to_tetmesh()
    check_invariants(ball, out)

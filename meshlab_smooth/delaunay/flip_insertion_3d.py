"""Incremental 3D Delaunay tetrahedralization by splits and flips.

For each point p:

1. locate it (walk) and split the simplex containing it: a 1-4 split of the
   tetrahedron (real, or the ghost whose hull facet p is beyond), a 2-6 split
   when p lies on a face, an n-2n split of the ring when p lies on an edge;
2. repeatedly take a face of the link of p (opposite p in a tetrahedron
   containing p) that is not locally Delaunay and flip it with the
   :mod:`.flips3d` routines: a 2-3 flip when the line from p to the opposite
   apex crosses the face, a 3-2 flip when it passes beyond an edge of degree
   3, a 4-4 flip when it meets an edge of degree 4 (Joe 1991). Faces between
   ghost tetrahedra are hull edges: one is flipped (2-3, or 3-2 around a hull
   vertex p swallows) when p lies strictly beyond the neighbouring hull facet,
   and a pair of coplanar hull facets failing the in-circle test is flipped by a
   4-4 flip through the ghost vertex (the 2-2 hull flip).

By Edelsbrunner & Shah (1996) some non-Delaunay link face is always flippable
in exact arithmetic with the lifted-point view; faces found unflippable are
retried after the others. Should no flip be possible while a link face is
still not locally Delaunay (degenerate configurations outside the cases
above), the star of p is re-triangulated as a Bowyer-Watson cavity (the star
plus every tetrahedron in conflict with p), which is exact; the number of such
repairs is reported.

References: B. Joe, "Construction of three-dimensional Delaunay
triangulations using local transformations", CAGD 8(2), 1991; H. Edelsbrunner
and N. R. Shah, "Incremental topological flipping works for regular
triangulations", Algorithmica 15, 1996; the thesis Sec. 2.1.2.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from .bowyer_watson_3d import cavity_3d, new_scratch
from .core2d import walk_state
from .core3d import (
    DEAD,
    FACE,
    GHOST,
    face_orient,
    fill_cavity,
    ghost_slot,
    grow_mesh,
    insphere_tet,
    locate,
    new_row,
    orient_pts,
    start_mesh,
)
from .flips3d import crossing_signs, edge_ring, flip23, flip32, flip44, slot_not_in, slot_of

# actions of _process_face
_NOTHING = 0
_FLIPPED = 1
_STUCK = 2


@kernel
def _orient_replaced(pts, tets, t, slot, v):
    """orient3d of t with slot replaced by v; 1 if the result has the ghost
    vertex (ghost tetrahedra are valid by construction)."""
    w0 = tets[t, 0]
    w1 = tets[t, 1]
    w2 = tets[t, 2]
    w3 = tets[t, 3]
    if slot == 0:
        w0 = v
    elif slot == 1:
        w1 = v
    elif slot == 2:
        w2 = v
    else:
        w3 = v
    if w0 == GHOST or w1 == GHOST or w2 == GHOST or w3 == GHOST:
        return 1
    return orient_pts(pts, w0, w1, w2, w3)


@kernel
def _free(free, cnt, r):
    free[cnt[1]] = r
    cnt[1] += 1


@kernel
def _star(tets, nbr, mark, stamp, p, t0, out):
    """All tetrahedra containing p, by a search from t0 (which contains p) across
    the faces through p. Returns their count, or -1 if ``out`` is too small."""
    mark[t0] = stamp
    out[0] = t0
    n = 1
    head = 0
    while head < n:
        t = out[head]
        head += 1
        for s in range(4):
            if tets[t, s] == p:
                continue
            u = nbr[t, s]
            if mark[u] != stamp:
                mark[u] = stamp
                if n >= out.shape[0]:
                    return -1
                out[n] = u
                n += 1
    return n


@kernel
def _push_ring_result(tets, queue, nq, rows, nrows):
    for k in range(nrows):
        r = rows[k]
        if r >= 0 and tets[r, 0] != DEAD:
            queue[nq] = r
            nq += 1
    return nq


@kernel
def _flip23_push(tets, nbr, free, cnt, t, ip, u, queue, nq, counters):
    """2-3 flip of t and its neighbour u across the face opposite slot ip; the
    three result rows are queued. Returns the new queue length."""
    spare = new_row(free, cnt)
    flip23(tets, nbr, t, ip, spare)
    counters[0] += 1
    queue[nq] = t
    queue[nq + 1] = u
    queue[nq + 2] = spare
    return nq + 3


@kernel
def _try_32(pts, tets, nbr, free, cnt, t, s0, s1, ring, queue, nq, counters):
    """3-2 flip of edge slots (s0, s1) of t if its degree is 3 and both new
    tetrahedra are valid. Returns the new queue length, or -1 if not done."""
    if edge_ring(tets, nbr, t, s0, s1, ring) != 3:
        return -1
    e0 = tets[t, s0]
    e1 = tets[t, s1]
    k = 0
    while k == s0 or k == s1:
        k += 1
    u1 = nbr[t, k]
    z = tets[u1, slot_not_in(tets, u1, e0, e1, tets[t, 6 - s0 - s1 - k])]
    if z == GHOST and ghost_slot(tets, t) < 0:
        return -1  # both new tetrahedra would be ghosts: real volume would vanish
    if _orient_replaced(pts, tets, t, s1, z) <= 0 or _orient_replaced(pts, tets, t, s0, z) <= 0:
        return -1
    freed = flip32(tets, nbr, t, s0, s1)
    _free(free, cnt, freed)
    counters[1] += 1
    queue[nq] = t
    queue[nq + 1] = u1
    return nq + 2


@kernel
def _try_44(pts, tets, nbr, free, cnt, t, s0, s1, ip, y, ring, queue, nq, counters):
    """4-4 flip of edge slots (s0, s1) of t towards the new edge from
    tets[t, ip] to y, if the edge has degree 4 and the new tetrahedra are valid."""
    if edge_ring(tets, nbr, t, s0, s1, ring) != 4:
        return -1
    # the other ring tetrahedron containing tets[t, ip]
    l = 6 - s0 - s1 - ip
    s = nbr[t, l]
    e0 = tets[t, s0]
    e1 = tets[t, s1]
    if _orient_replaced(pts, tets, t, s1, y) <= 0 or _orient_replaced(pts, tets, t, s0, y) <= 0:
        return -1
    if _orient_replaced(pts, tets, s, slot_of(tets, s, e1), y) <= 0:
        return -1
    if _orient_replaced(pts, tets, s, slot_of(tets, s, e0), y) <= 0:
        return -1
    rows = np.empty(5, dtype=np.int64)
    for k in range(4):
        rows[k] = ring[k]
    spare = new_row(free, cnt)
    rows[4] = spare
    freed = flip44(tets, nbr, t, s0, s1, ip, spare)
    _free(free, cnt, freed)
    counters[2] += 1
    return _push_ring_result(tets, queue, nq, rows, 5)


@kernel
def _process_face(pts, rank, tets, nbr, free, cnt, t, p, queue, nq, ring, counters):
    """Check the link face opposite p in t and flip it if needed.
    Returns (action, new queue length)."""
    if tets[t, 0] == DEAD:
        return _NOTHING, nq
    ip = slot_of(tets, t, p)
    if ip < 0:
        return _NOTHING, nq
    u = nbr[t, ip]
    fa = tets[t, FACE[ip, 0]]
    fb = tets[t, FACE[ip, 1]]
    fc = tets[t, FACE[ip, 2]]
    jy = slot_not_in(tets, u, fa, fb, fc)
    y = tets[u, jy]
    gt = ghost_slot(tets, t)
    gu = ghost_slot(tets, u)
    if gt < 0:
        if gu >= 0:
            return _NOTHING, nq  # hull facet, p inside: never flipped
        if insphere_tet(pts, rank, tets, t, y) <= 0:
            return _NOTHING, nq
        neg, zero, kneg, kzero = crossing_signs(
            _orient_replaced(pts, tets, t, FACE[ip, 0], y),
            _orient_replaced(pts, tets, t, FACE[ip, 1], y),
            _orient_replaced(pts, tets, t, FACE[ip, 2], y),
        )
        if neg == 0 and zero == 0:
            return _FLIPPED, _flip23_push(tets, nbr, free, cnt, t, ip, u, queue, nq, counters)
        if neg == 1 and zero == 0:
            r = _try_32(pts, tets, nbr, free, cnt, t, FACE[ip, (kneg + 1) % 3], FACE[ip, (kneg + 2) % 3],
                        ring, queue, nq, counters)
            if r >= 0:
                return _FLIPPED, r
            return _STUCK, nq
        if neg == 0 and zero == 1:
            r = _try_44(pts, tets, nbr, free, cnt, t, FACE[ip, (kzero + 1) % 3], FACE[ip, (kzero + 2) % 3],
                        ip, y, ring, queue, nq, counters)
            if r >= 0:
                return _FLIPPED, r
        return _STUCK, nq
    # t is a ghost: the face opposite p is (a, b, GHOST), u is a ghost too,
    # and y is the third vertex of u's hull facet.
    o = face_orient(pts, tets, u, gu, p)
    if o > 0:
        # The hull edge (a, b) is reflex as seen from p. In the link of the ghost
        # vertex (the hull surface) this is a 2D edge flip (a-b -> p-y, a 2-3
        # flip adding the real tetrahedron (p, a, b, y)), or, when a or b is a
        # hull vertex of degree 3 that p swallows, a 3-2 flip around (a, ghost).
        for k in range(3):
            s0 = FACE[ip, (k + 1) % 3]
            s1 = FACE[ip, (k + 2) % 3]
            if edge_ring(tets, nbr, t, s0, s1, ring) == 3:
                r = _try_32(pts, tets, nbr, free, cnt, t, s0, s1, ring, queue, nq, counters)
                if r >= 0:
                    return _FLIPPED, r
                return _STUCK, nq
        # the 2D flip needs the hull edge p-y to be absent: scan the ghosts
        # around the edge (p, ghost)
        r = edge_ring(tets, nbr, t, ip, gt, ring)
        if r < 0:
            r = -r
        for k in range(r):
            if slot_of(tets, ring[k], y) >= 0:
                return _STUCK, nq
        for k in range(3):
            if _orient_replaced(pts, tets, t, FACE[ip, k], y) <= 0:
                return _STUCK, nq
        return _FLIPPED, _flip23_push(tets, nbr, free, cnt, t, ip, u, queue, nq, counters)
    if o == 0 and insphere_tet(pts, rank, tets, nbr[u, gu], p) > 0:
        # coplanar hull facets (a, b, p), (a, b, y) not Delaunay in their plane:
        # 4-4 flip of the edge (a, b) through the ghost vertex (2-2 hull flip)
        s0 = -1
        s1 = -1
        for k in range(3):
            if tets[t, FACE[ip, k]] != GHOST:
                if s0 < 0:
                    s0 = FACE[ip, k]
                else:
                    s1 = FACE[ip, k]
        r = _try_44(pts, tets, nbr, free, cnt, t, s0, s1, ip, y, ring, queue, nq, counters)
        if r >= 0:
            return _FLIPPED, r
        return _STUCK, nq
    return _NOTHING, nq


@kernel
def _split_rows(tets, nbr, t, p_zero_slots, nz, ring):
    """Rows of the simplex star to split: t alone, t and its face neighbour, or
    the ring of an edge. Returns the count written to ``ring``."""
    if nz == 0:
        ring[0] = t
        return 1
    if nz == 1:
        ring[0] = t
        ring[1] = nbr[t, p_zero_slots[0]]
        return 2
    # p on the edge made of the two slots whose faces do not contain p
    s0 = -1
    s1 = -1
    for s in range(4):
        if s != p_zero_slots[0] and s != p_zero_slots[1]:
            if s0 < 0:
                s0 = s
            else:
                s1 = s
    r = edge_ring(tets, nbr, t, s0, s1, ring)
    return r if r > 0 else -r


@kernel
def triangulate_flips_3d(pts, rank, first, order, seed):
    """Same contract as :func:`.bowyer_watson_3d.triangulate_bw_3d`; also
    returns counters [2-3 flips, 3-2 flips, 4-4 flips, cavity repairs]."""
    n = pts.shape[0]
    tets, nbr, mark, free, cnt, start = start_mesh(pts, first)
    size = 1024
    stack, cav, bf, bo, hkey, hval, hused = new_scratch(size)
    ring = np.empty(4096, dtype=np.int64)
    queue = np.empty(4096, dtype=np.int64)
    stuck = np.empty(4096, dtype=np.int64)
    newrows = np.empty(2 * size + 8, dtype=np.int64)
    zslots = np.empty(4, dtype=np.int64)
    counters = np.zeros(4, dtype=np.int64)
    state = walk_state(seed)
    stamp = 0
    for k in range(order.shape[0]):
        p = order[k]
        if tets.shape[0] - cnt[0] + cnt[1] < 4096:
            tets, nbr, mark, free = grow_mesh(tets, nbr, mark, free, tets.shape[0] * 3 // 2 + 4096)
        t = locate(pts, tets, nbr, start, p, state, cnt[0])
        nz = 0
        if ghost_slot(tets, t) < 0:
            for i in range(4):
                if face_orient(pts, tets, t, i, p) == 0:
                    zslots[nz] = i
                    nz += 1
        nsplit = _split_rows(tets, nbr, t, zslots, nz, ring)
        while 2 * nsplit + 8 > bo.shape[0]:
            size *= 2
            stack, cav, bf, bo, hkey, hval, hused = new_scratch(size)
            newrows = np.empty(2 * size + 8, dtype=np.int64)
        # boundary of the split region -> cavity arrays
        stamp += 1
        for i in range(nsplit):
            mark[ring[i]] = stamp
        nb = 0
        for i in range(nsplit):
            c = ring[i]
            cav[i] = c
            for s in range(4):
                w = nbr[c, s]
                if mark[w] == stamp:
                    continue
                bf[nb, 0] = tets[c, FACE[s, 0]]
                bf[nb, 1] = tets[c, FACE[s, 1]]
                bf[nb, 2] = tets[c, FACE[s, 2]]
                bo[nb] = w
                nb += 1
        fill_cavity(tets, nbr, free, cnt, p, cav, nsplit, bf, bo, nb, hkey, hval, hused, n, newrows)
        nq = 0
        for i in range(nb):
            queue[nq] = newrows[i]
            nq += 1
        last = newrows[0]
        nstuck = 0
        while True:
            while nq > 0:
                nq -= 1
                if nq + 16 > queue.shape[0]:
                    grown = np.empty(2 * queue.shape[0], dtype=np.int64)
                    grown[: nq + 1] = queue[: nq + 1]
                    queue = grown
                if tets.shape[0] - cnt[0] + cnt[1] < 16:
                    tets, nbr, mark, free = grow_mesh(tets, nbr, mark, free, tets.shape[0] * 3 // 2 + 4096)
                t = queue[nq]
                action, nq = _process_face(pts, rank, tets, nbr, free, cnt, t, p, queue, nq, ring, counters)
                if action == _STUCK:
                    if nstuck >= stuck.shape[0]:
                        grown = np.empty(2 * stuck.shape[0], dtype=np.int64)
                        grown[:nstuck] = stuck[:nstuck]
                        stuck = grown
                    stuck[nstuck] = t
                    nstuck += 1
                elif tets[t, 0] != DEAD and slot_of(tets, t, p) >= 0:
                    last = t
            if nstuck == 0:
                break
            # retry the stuck faces; if none of them can be flipped any more,
            # repair the star of p as a Bowyer-Watson cavity
            before = counters[0] + counters[1] + counters[2]
            pending = 0
            for i in range(nstuck):
                r = stuck[i]
                action, nq2 = _process_face(pts, rank, tets, nbr, free, cnt, r, p, queue, nq, ring, counters)
                nq = nq2
                if action == _STUCK:
                    stuck[pending] = r
                    pending += 1
            nstuck = pending
            if counters[0] + counters[1] + counters[2] > before:
                continue
            if nstuck == 0:
                break
            # repair: seeds = every tetrahedron containing p
            counters[3] += 1
            t0 = stuck[0]
            while True:
                stamp += 1
                nseed = _star(tets, nbr, mark, stamp, p, t0, ring)
                if nseed >= 0:
                    break
                ring = np.empty(2 * ring.shape[0], dtype=np.int64)
            while True:
                stamp += 1
                ncav, nb2 = cavity_3d(pts, rank, tets, nbr, mark, stamp, p, ring, nseed, stack, cav, bf, bo)
                if ncav >= 0:
                    break
                size *= 2
                stack, cav, bf, bo, hkey, hval, hused = new_scratch(size)
                newrows = np.empty(2 * size + 8, dtype=np.int64)
            if cnt[0] + nb2 - ncav - cnt[1] + 8 > tets.shape[0]:
                tets, nbr, mark, free = grow_mesh(tets, nbr, mark, free, max(tets.shape[0] * 3 // 2, cnt[0] + nb2 + 64))
            last = fill_cavity(tets, nbr, free, cnt, p, cav, ncav, bf, bo, nb2, hkey, hval, hused, n, newrows[:0])
            nstuck = 0
            nq = 0
            break
        start = last
    return tets, nbr, cnt[0], counters

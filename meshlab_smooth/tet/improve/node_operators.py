"""Seed 0's node operators and their converse, as quality-driven local changes.

"On Measuring the Quality of 3-D Triangulation" (sec. 3-4) plants a node:

* **NI** (node in interior, the 1-4 flip): one tet -> 4 around a new vertex;
* **NF** (node on face): the two tets of an interior face -> 6;
* **NE** (node on edge): the n tets around an interior edge -> 2n, the only
  operator that shortens an existing edge. Which edge: **LE**, the longest edge
  of the bad tet, or **LE in LT**, the longest edge of its largest triangle; NF
  splits the largest triangle **LT** (solid-angle paper, sec. 4.2: the two tets sharing the
  largest triangle form a convex hexahedron).

The new vertex starts at the edge midpoint / face or tet centroid and is then
placed by optimization-based smoothing (:func:`~meshlab_smooth.tet.improve.smoothing.optimize_vertex`);
the operation is kept only if the worst quality of the new tets beats the worst
of the old ones, otherwise it is undone. The converse removes nodes: **edge
contraction** merges an interior vertex into a neighbour (the 4-1 flip is the
contraction of a vertex of degree 4), kept only if the worst quality rises.
Boundary faces are never split or merged, so boundary triangles stay unchanged.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.tet.improve._core import (
    C_NPTS,
    MAX_STAR,
    V_INTERIOR,
    edge_ring,
    even_pair,
    gather_star,
    neighbor_index,
    replace_cavity,
)
from meshlab_smooth.tet.improve._kernels import B1, F1, I1, I2, P2, signature, tet_quality
from meshlab_smooth.tet.improve.smoothing import optimize_vertex

EDGE_LE = 0      # longest edge of the tet
EDGE_LE_LT = 1   # longest edge of the largest triangle

_EDGE_I = (0, 0, 0, 1, 1, 2)
_EDGE_J = (1, 2, 3, 2, 3, 3)


@kernel(signature("int64", P2, I2, I2, I1, B1, F1, I1, I1, I1, I1, "int64", I2, "int64", "int64", "int64",
                      "int64", I1, F1, I1))
def _commit_insertion(P, T, N, VT, VF, Q, FREE, MARK, cnt, old, nold, new, nnew, m, qm, max_iter,
                      star, qbuf, slots):
    """Replace old by new (all containing the new vertex m), place m by
    optimization, keep it if the worst quality rose. Returns the number of new
    tets, 0 if undone/rejected, -1 if full."""
    oldmin = np.inf
    oldq = np.empty(nold)
    oldt = np.empty((nold, 4), dtype=np.int64)
    for k in range(nold):
        oldmin = min(oldmin, Q[old[k]])
        oldq[k] = Q[old[k]]
        for i in range(4):
            oldt[k, i] = T[old[k], i]
    newq = np.empty(nnew)
    for s in range(nnew):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if q <= 0.0:
            return 0
        newq[s] = q
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, old, nold, new, nnew, newq, slots, False)
    if r != 1:
        return -1 if r == 2 else 0
    # the star of m in slot order (slots[k] == old[k] for k < nold), so that an
    # undo puts every old tet back in its own slot
    ns = nnew
    for s in range(nnew):
        star[s] = slots[s]
    frame = np.zeros((1, 3))
    optimize_vertex(P, T, Q, m, star, ns, qm, 3, frame, max_iter, qbuf)
    worst = np.inf
    for k in range(ns):
        worst = min(worst, Q[star[k]])
    if worst > oldmin:
        return ns
    # undo: the star of m is exactly the old cavity
    slots2 = np.empty(nold, dtype=np.int64)
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, star[:ns].copy(), ns, oldt, nold, oldq, slots2, False)
    VT[m] = -1
    if m == cnt[C_NPTS] - 1:
        cnt[C_NPTS] -= 1
    return 0


@kernel
def _new_point(P, VT, VF, cnt, x, y, z):
    if cnt[C_NPTS] >= P.shape[0]:
        return -1
    m = cnt[C_NPTS]
    cnt[C_NPTS] += 1
    P[m, 0], P[m, 1], P[m, 2] = x, y, z
    VT[m] = -1
    VF[m] = V_INTERIOR
    return m


@kernel
def split_tet(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, qm, max_iter, star, qbuf, slots):
    """NI / 1-4 flip of tet t. Returns new tets, 0 if not better, -1 if full."""
    a, b, c, d = T[t, 0], T[t, 1], T[t, 2], T[t, 3]
    m = _new_point(P, VT, VF, cnt, 0.25 * (P[a, 0] + P[b, 0] + P[c, 0] + P[d, 0]),
                   0.25 * (P[a, 1] + P[b, 1] + P[c, 1] + P[d, 1]),
                   0.25 * (P[a, 2] + P[b, 2] + P[c, 2] + P[d, 2]))
    if m < 0:
        return -1
    new = np.empty((4, 4), dtype=np.int64)
    for s in range(4):
        for i in range(4):
            new[s, i] = m if i == s else T[t, i]
    old = np.empty(1, dtype=np.int64)
    old[0] = t
    r = _commit_insertion(P, T, N, VT, VF, Q, FREE, MARK, cnt, old, 1, new, 4, m, qm, max_iter,
                          star, qbuf, slots)
    if r <= 0 and VT[m] < 0 and m == cnt[C_NPTS] - 1:
        cnt[C_NPTS] -= 1
    return r


@kernel
def split_face(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, i, qm, max_iter, star, qbuf, slots):
    """NF: split the interior face of t opposite local vertex i (2 tets -> 6)."""
    u = N[t, i]
    if u < 0:
        return 0
    d = T[t, i]
    e = T[u, neighbor_index(N, u, t)]
    f0 = T[t, (i + 1) % 4]
    f1, f2 = even_pair(T, t, d, f0)   # (d, f0, f1, f2) positive
    g1, g2 = even_pair(T, u, e, f0)   # (e, f0, g1, g2) positive
    m = _new_point(P, VT, VF, cnt, (P[f0, 0] + P[f1, 0] + P[f2, 0]) / 3.0,
                   (P[f0, 1] + P[f1, 1] + P[f2, 1]) / 3.0, (P[f0, 2] + P[f1, 2] + P[f2, 2]) / 3.0)
    if m < 0:
        return -1
    new = np.empty((6, 4), dtype=np.int64)
    base = ((d, f0, f1, f2), (e, f0, g1, g2))
    s = 0
    for h in range(2):
        q = base[h]
        for k in range(1, 4):
            for i2 in range(4):
                new[s, i2] = m if i2 == k else q[i2]
            s += 1
    old = np.empty(2, dtype=np.int64)
    old[0] = t
    old[1] = u
    r = _commit_insertion(P, T, N, VT, VF, Q, FREE, MARK, cnt, old, 2, new, 6, m, qm, max_iter,
                          star, qbuf, slots)
    if r <= 0 and VT[m] < 0 and m == cnt[C_NPTS] - 1:
        cnt[C_NPTS] -= 1
    return r


@kernel
def split_edge(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, t0, qm, max_iter, star, qbuf, slots):
    """NE: split interior edge (a, b) (tet t0 contains it): n tets -> 2n."""
    ring_v = np.empty(66, dtype=np.int64)
    ring_t = np.empty(64, dtype=np.int64)
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n < 3:
        return 0
    m = _new_point(P, VT, VF, cnt, 0.5 * (P[a, 0] + P[b, 0]), 0.5 * (P[a, 1] + P[b, 1]),
                   0.5 * (P[a, 2] + P[b, 2]))
    if m < 0:
        return -1
    new = np.empty((2 * n, 4), dtype=np.int64)
    for k in range(n):
        r0 = ring_v[k]
        r1 = ring_v[(k + 1) % n]
        new[2 * k, 0], new[2 * k, 1], new[2 * k, 2], new[2 * k, 3] = a, m, r0, r1
        new[2 * k + 1, 0], new[2 * k + 1, 1], new[2 * k + 1, 2], new[2 * k + 1, 3] = m, b, r0, r1
    r = _commit_insertion(P, T, N, VT, VF, Q, FREE, MARK, cnt, ring_t[:n].copy(), n, new, 2 * n, m, qm,
                          max_iter, star, qbuf, slots)
    if r <= 0 and VT[m] < 0 and m == cnt[C_NPTS] - 1:
        cnt[C_NPTS] -= 1
    return r


@kernel
def contract_edge(P, T, N, VT, VF, Q, FREE, MARK, cnt, b, a, qm, star, slots):
    """Merge interior vertex b into its neighbour a (a stays where it is).

    The tets around edge (a, b) disappear and b is replaced by a in the others;
    kept only if every new tet is valid and the worst quality of the star of b
    rises. With a star of 4 tets this is the 4-1 flip. Returns new tets, 0, or -1.
    """
    if VF[b] != V_INTERIOR or VT[b] < 0:
        return 0
    ns = gather_star(b, T, N, VT, MARK, cnt, star)
    if ns <= 0:
        return 0
    oldmin = np.inf
    nnew = 0
    new = np.empty((ns, 4), dtype=np.int64)
    shares = 0
    for k in range(ns):
        t = star[k]
        oldmin = min(oldmin, Q[t])
        has_a = False
        for i in range(4):
            if T[t, i] == a:
                has_a = True
        if has_a:
            shares += 1
            continue
        for i in range(4):
            new[nnew, i] = a if T[t, i] == b else T[t, i]
        nnew += 1
    if shares == 0:
        return 0
    newq = np.empty(max(nnew, 1))
    for s in range(nnew):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if not q > oldmin:
            return 0
        newq[s] = q
    old = star[:ns].copy()
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, old, ns, new, nnew, newq, slots, False)
    if r == 1:
        VT[b] = -1
        return max(nnew, 1)
    return -1 if r == 2 else 0


@kernel
def _edge_len2(P, a, b):
    return (P[a, 0] - P[b, 0]) ** 2 + (P[a, 1] - P[b, 1]) ** 2 + (P[a, 2] - P[b, 2]) ** 2


@kernel
def _face_area2(P, a, b, c):
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    return nx * nx + ny * ny + nz * nz


@kernel
def insertion_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold, edge_choice,
                    use_ne, use_nf, use_ni, max_iter):
    """For each tet below ``threshold`` try NE (edges by decreasing length, the
    first by ``edge_choice``), then NF on its faces by decreasing area (LT first),
    then NI; keep the first that raises the local worst quality.
    Returns (operations, full)."""
    star = np.empty(MAX_STAR, dtype=np.int64)
    qbuf = np.empty(MAX_STAR)
    slots = np.empty(MAX_STAR, dtype=np.int64)
    done = 0
    order = np.empty(6, dtype=np.int64)
    key = np.empty(6)
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        if cnt[C_NPTS] + 2 > P.shape[0] or FREE.shape[0] - cnt[1] + cnt[2] < 200:
            return done, True
        r = 0
        if use_ne:
            for e in range(6):
                key[e] = -_edge_len2(P, T[t, _EDGE_I[e]], T[t, _EDGE_J[e]])
            if edge_choice == EDGE_LE_LT:
                # the largest face is opposite local vertex f; its longest edge first
                fbest = 0
                abest = -1.0
                for f in range(4):
                    ar = _face_area2(P, T[t, (f + 1) % 4], T[t, (f + 2) % 4], T[t, (f + 3) % 4])
                    if ar > abest:
                        abest = ar
                        fbest = f
                lbest = 0.0
                ebest = -1
                for e in range(6):
                    if _EDGE_I[e] != fbest and _EDGE_J[e] != fbest and -key[e] > lbest:
                        lbest = -key[e]
                        ebest = e
                key[ebest] = -np.inf
            order[:] = np.argsort(key)
            for k in range(6):
                e = order[k]
                r = split_edge(P, T, N, VT, VF, Q, FREE, MARK, cnt, T[t, _EDGE_I[e]], T[t, _EDGE_J[e]], t,
                               qm, max_iter, star, qbuf, slots)
                if r != 0:
                    break
        if r == 0 and use_nf:
            for f in range(4):
                key[f] = -_face_area2(P, T[t, (f + 1) % 4], T[t, (f + 2) % 4], T[t, (f + 3) % 4])
            fo = np.argsort(key[:4])
            for k in range(4):
                r = split_face(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, fo[k], qm, max_iter, star, qbuf, slots)
                if r != 0:
                    break
        if r == 0 and use_ni:
            r = split_tet(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, qm, max_iter, star, qbuf, slots)
        if r < 0:
            return done, True
        if r > 0:
            done += 1
    return done, False


@kernel
def contraction_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold):
    """For each tet below ``threshold`` try contracting its edges, shortest first,
    in both directions. Returns (contractions, full)."""
    star = np.empty(MAX_STAR, dtype=np.int64)
    slots = np.empty(MAX_STAR, dtype=np.int64)
    key = np.empty(6)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        for e in range(6):
            key[e] = _edge_len2(P, T[t, _EDGE_I[e]], T[t, _EDGE_J[e]])
        order = np.argsort(key)
        r = 0
        for k in range(6):
            e = order[k]
            a = T[t, _EDGE_I[e]]
            b = T[t, _EDGE_J[e]]
            r = contract_edge(P, T, N, VT, VF, Q, FREE, MARK, cnt, b, a, qm, star, slots)
            if r == 0:
                r = contract_edge(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, qm, star, slots)
            if r != 0:
                break
        if r < 0:
            return done, True
        if r > 0:
            done += 1
    return done, False

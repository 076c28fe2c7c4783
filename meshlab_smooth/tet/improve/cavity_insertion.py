"""Vertex insertion with a quality-maximising cavity (Stellar's insertion).

A new vertex m is placed at a candidate point p near a bad tet t, and a cavity C
of tets around t is replaced by the star of m: one tet (f, m) per boundary face f
of C. Which tets form C is an optimisation: Shewchuk's dynamic program ("Two
Discrete Optimization Algorithms for the Topological Improvement of Tetrahedral
Meshes", 2002, sec. 3; used for vertex insertion by Klingner & Shewchuk,
"Aggressive Tetrahedral Mesh Improvement", IMR 2007, sec. 3.3) grows C from t
through its faces, breadth first up to ``depth`` face hops, and chooses, face by
face, either to stop there (the new tet (f, m)) or to take in the tet behind it,
whichever gives the larger worst quality of the new tets of that subtree. So C
is not the Delaunay cavity: it is the one whose star is best. Then m is placed by
optimization-based smoothing; the change is kept only if the worst new tet beats
the worst old one of C, otherwise it is undone exactly.

Unlike the solid-angle paper's NE / NF / NI (:mod:`~meshlab_smooth.tet.improve.node_operators`),
whose new tets are fixed by the split element, the cavity may reach past the
bad tet and replace its neighbours too, which frees the tets around boundary
vertices. Boundary faces of the mesh are never crossed: a face of C on the
boundary stays a face of a new tet, so with the boundary frozen the boundary
triangles are unchanged. Every new tet is checked with the exact ``orient3d``
and the face matching of :func:`~meshlab_smooth.tet.improve._core.replace_cavity`.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.tet.improve._core import (
    C_NPTS,
    MAX_CAVITY,
    MAX_STAR,
    V_INTERIOR,
    best_subtrees,
    chosen_subtree,
    gather_star,
    new_stamp,
    replace_cavity,
)
from meshlab_smooth.tet.improve._kernels import B1, F1, I1, I2, P2, signature, tet_quality
from meshlab_smooth.tet.improve.smoothing import optimize_vertex

#: Largest search tree of the cavity program (tets).
MAX_TREE = 192


@kernel
def _stop_quality(P, T, u, i, m, qm):
    """Quality of tet u with its vertex i replaced by m (the new tet on face i)."""
    v0 = m if i == 0 else T[u, 0]
    v1 = m if i == 1 else T[u, 1]
    v2 = m if i == 2 else T[u, 2]
    v3 = m if i == 3 else T[u, 3]
    return tet_quality(P, v0, v1, v2, v3, qm)


@kernel
def best_cavity(P, T, N, MARK, cnt, t, m, qm, depth, node_t, chosen, grow_below=np.inf):
    """Shewchuk's cavity program for the new vertex m (coordinates in P[m]) from tet t.

    The search tree holds the tets within ``depth`` face hops of t (breadth
    first). A face between two tree tets that is not a tree edge closes a cycle
    (e.g. the ring around an edge); if m lies beyond it, the program assumes the
    tet behind it is taken in too, and afterwards any tet needed to make every
    new tet valid is added (m must see every face of the cavity). Faces whose
    new tet scores ``grow_below`` or more are not grown through. Fills
    ``chosen[:k]`` and returns k, 0 if no valid cavity was found.
    ``node_t`` is scratch of length >= MAX_TREE.
    """
    cap = min(node_t.shape[0], chosen.shape[0], MAX_TREE)
    entry = np.empty(cap, dtype=np.int64)   # face of the node tet facing its parent
    level = np.empty(cap, dtype=np.int64)
    child = np.full((cap, 4), -1, dtype=np.int64)
    stopq = np.empty((cap, 4))
    val = np.empty(cap)
    stamp = new_stamp(MARK, cnt)
    node_t[0] = t
    entry[0] = -1
    level[0] = 0
    MARK[t] = stamp
    nn = 1
    k = 0
    while k < nn:  # breadth first: the tree in level order
        u = node_t[k]
        for i in range(4):
            if i == entry[k]:
                continue
            q = _stop_quality(P, T, u, i, m, qm)
            w = N[u, i]
            if w >= 0 and MARK[w] == stamp:
                # a face closing a cycle: m beyond it means both sides go in
                stopq[k, i] = q if q > 0.0 else np.inf
                continue
            stopq[k, i] = q
            # a face whose new tet is already good enough is not grown through
            if w < 0 or level[k] >= depth or nn >= cap or q >= grow_below:
                continue
            MARK[w] = stamp
            node_t[nn] = w
            level[nn] = level[k] + 1
            for j in range(4):
                if N[w, j] == u:
                    entry[nn] = j
            child[k, i] = nn
            nn += 1
        k += 1
    best_subtrees(nn, child, stopq, entry, val)
    if not val[0] > 0.0:
        return 0
    # top down: collect the chosen tets
    nodes = np.empty(cap, dtype=np.int64)
    nc = chosen_subtree(child, stopq, entry, val, nodes)
    for j in range(nc):
        chosen[j] = node_t[nodes[j]]
    # repair: take in the tet behind every face m does not see
    inc = new_stamp(MARK, cnt)
    for k in range(nc):
        MARK[chosen[k]] = inc
    k = 0
    while k < nc:
        u = chosen[k]
        k += 1
        for i in range(4):
            w = N[u, i]
            if w >= 0 and MARK[w] == inc:
                continue
            if _stop_quality(P, T, u, i, m, qm) > 0.0:
                continue
            if w < 0 or nc >= cap:
                return 0
            MARK[w] = inc
            chosen[nc] = w
            nc += 1
            k = 0  # the new tet may hide faces seen before: check all again
            break
    return nc


@kernel
def _star_tets(T, N, MARK, cnt, cav, nc, m, new):
    """The star of m over the cavity ``cav[:nc]``: one tet per boundary face of the
    cavity (the cavity tet with its vertex opposite that face replaced by m)."""
    stamp = new_stamp(MARK, cnt)
    for k in range(nc):
        MARK[cav[k]] = stamp
    nnew = 0
    for k in range(nc):
        u = cav[k]
        for i in range(4):
            w = N[u, i]
            if w >= 0 and MARK[w] == stamp:
                continue
            if nnew >= new.shape[0]:
                return -1
            for j in range(4):
                new[nnew, j] = m if j == i else T[u, j]
            nnew += 1
    return nnew


@kernel
def cavity_star(P, T, N, MARK, cnt, t, m, qm, depth, grow_below, node_t, cav, new, newq):
    """Best cavity for m from t and its star: returns (nc, nnew, worst new
    quality); nc = 0 if there is no valid one (new tets in ``new``, ``newq``)."""
    nc = best_cavity(P, T, N, MARK, cnt, t, m, qm, depth, node_t, cav, grow_below)
    if nc == 0 or nc > MAX_CAVITY:
        return 0, 0, -1.0
    nnew = _star_tets(T, N, MARK, cnt, cav, nc, m, new)
    if nnew <= 0 or nnew > MAX_CAVITY:
        return 0, 0, -1.0
    best = np.inf
    for s in range(nnew):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if q <= 0.0:
            return 0, 0, -1.0
        newq[s] = q
        best = min(best, q)
    return nc, nnew, best


@kernel(signature("int64", P2, I2, I2, I1, B1, F1, I1, I1, "int64", I1, "int64", "int64", "int64", "float64",
                      I1, P2, "int64", I1, F1))
def _relax_neighbours(P, T, N, VT, VF, Q, MARK, cnt, m, star, ns, qm, max_iter, floor, mv, mvpos, nmv,
                      nbstar, qbuf):
    """Smooth the free vertices of m's star (other than m): the new vertex
    changed what their best positions are. A move is kept only if the worst tet
    of that vertex's star ends above ``floor`` (the worst tet the insertion
    replaces), so every tet changed here is better than what the insertion must
    beat. Moved vertices and their old positions are appended to ``mv`` /
    ``mvpos`` from index ``nmv``; returns the new count."""
    frame = np.zeros((1, 3))
    nv = 0
    verts = np.empty(4 * ns, dtype=np.int64)
    vmark = np.empty(4 * ns, dtype=np.int64)
    for k in range(ns):
        for i in range(4):
            v = T[star[k], i]
            if v == m or VF[v] != V_INTERIOR:
                continue
            dup = False
            for j in range(nv):
                if vmark[j] == v:
                    dup = True
                    break
            if not dup:
                vmark[nv] = v
                verts[nv] = v
                nv += 1
    for j in range(nv):
        v = verts[j]
        nsv = gather_star(v, T, N, VT, MARK, cnt, nbstar)
        if nsv <= 0 or nmv >= mv.shape[0]:
            continue
        ox, oy, oz = P[v, 0], P[v, 1], P[v, 2]
        if not optimize_vertex(P, T, Q, v, nbstar, nsv, qm, 3, frame, max_iter, qbuf):
            continue
        worst = np.inf
        for k in range(nsv):
            worst = min(worst, Q[nbstar[k]])
        if worst > floor:
            mv[nmv] = v
            mvpos[nmv, 0], mvpos[nmv, 1], mvpos[nmv, 2] = ox, oy, oz
            nmv += 1
        else:
            P[v, 0], P[v, 1], P[v, 2] = ox, oy, oz
            for k in range(nsv):
                u = nbstar[k]
                Q[u] = tet_quality(P, T[u, 0], T[u, 1], T[u, 2], T[u, 3], qm)
    return nmv


@kernel
def insert_at(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, x, y, z, qm, depth, max_iter, star, qbuf, slots,
              min_start=0.3, grow_below=np.inf, passes=2, relax=0, relax_from=0.0):
    """Insert a vertex m at (x, y, z) near tet t with the best cavity, smooth it,
    and keep it only if the worst quality of the replaced region rises.

    If smoothing moved m but the result is not good enough, the change is undone
    and the cavity is chosen again for the new position of m (up to ``passes``
    tries): the best cavity depends on where m is. A try whose unsmoothed star
    scores below ``min_start`` x the worst old tet is not made. An undone try
    puts every old tet back, t in its own slot. With ``relax`` > 0, a star of m
    still too poor after smoothing m is given up to ``relax`` rounds of smoothing
    its free neighbours, then m again (see :func:`_relax_neighbours`), if its
    worst tet scores at least ``relax_from`` x the worst old one.

    Returns the number of new tets, 0 if rejected (nothing changed), -1 if the
    arrays are full (nothing changed).
    """
    if cnt[C_NPTS] >= P.shape[0]:
        return -1
    m = cnt[C_NPTS]
    P[m, 0], P[m, 1], P[m, 2] = x, y, z
    cav = np.empty(MAX_TREE, dtype=np.int64)
    node_t = np.empty(MAX_TREE, dtype=np.int64)
    new = np.empty((4 * MAX_TREE, 4), dtype=np.int64)
    newq = np.empty(4 * MAX_TREE)
    oldt = np.empty((MAX_TREE, 4), dtype=np.int64)
    oldq = np.empty(MAX_TREE)
    frame = np.zeros((1, 3))
    mv = np.empty(4 * MAX_TREE, dtype=np.int64)
    mvpos = np.empty((4 * MAX_TREE, 3))
    nbstar = np.empty(MAX_STAR, dtype=np.int64)
    for _ in range(passes):
        nc, nnew, best = cavity_star(P, T, N, MARK, cnt, t, m, qm, depth, grow_below, node_t, cav, new, newq)
        if nc == 0:
            return 0
        oldmin = np.inf
        for k in range(nc):
            oldmin = min(oldmin, Q[cav[k]])
        if not best > min_start * oldmin:
            return 0  # smoothing m seldom lifts the worst that far: not worth a try
        for k in range(nc):
            oldq[k] = Q[cav[k]]
            for i in range(4):
                oldt[k, i] = T[cav[k], i]
        cnt[C_NPTS] += 1
        VF[m] = V_INTERIOR
        VT[m] = -1
        r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, cav, nc, new, nnew, newq, slots, False)
        if r != 1:
            cnt[C_NPTS] -= 1
            return -1 if r == 2 else 0
        # vertices inside the cavity are gone (their whole star was replaced)
        for k in range(nc):
            for i in range(4):
                v = oldt[k, i]
                gone = True
                for s in range(nnew):
                    if new[s, 0] == v or new[s, 1] == v or new[s, 2] == v or new[s, 3] == v:
                        gone = False
                        break
                if gone:
                    VT[v] = -1
        # the star of m in slot order: slots[k] == cav[k] for k < min(nc, nnew)
        for s in range(nnew):
            star[s] = slots[s]
        moved = False
        if max_iter > 0:
            moved = optimize_vertex(P, T, Q, m, star, nnew, qm, 3, frame, max_iter, qbuf)
        worst = np.inf
        for k in range(nnew):
            worst = min(worst, Q[star[k]])
        nmv = 0
        for _r in range(relax):
            if worst > oldmin or worst < relax_from * oldmin:
                break  # good already, or too far off for the neighbours to make up
            nmv = _relax_neighbours(P, T, N, VT, VF, Q, MARK, cnt, m, star, nnew, qm, max_iter, oldmin,
                                    mv, mvpos, nmv, nbstar, qbuf)
            optimize_vertex(P, T, Q, m, star, nnew, qm, 3, frame, max_iter, qbuf)
            worst = np.inf
            for k in range(nnew):
                worst = min(worst, Q[star[k]])
        if worst > oldmin:
            return nnew
        # undo: neighbours back (last moved first), then the old tets in order, so
        # t (cav[0]) gets its own slot again
        for k in range(nmv - 1, -1, -1):
            v = mv[k]
            P[v, 0], P[v, 1], P[v, 2] = mvpos[k, 0], mvpos[k, 1], mvpos[k, 2]
            nsv = gather_star(v, T, N, VT, MARK, cnt, nbstar)
            for j in range(nsv):
                u = nbstar[j]
                Q[u] = tet_quality(P, T[u, 0], T[u, 1], T[u, 2], T[u, 3], qm)
        replace_cavity(T, N, VT, Q, FREE, MARK, cnt, star[:nnew].copy(), nnew, oldt, nc, oldq, slots, False)
        VT[m] = -1
        cnt[C_NPTS] -= 1
        if not moved:
            return 0
    return 0


@kernel
def _face_apex(P, T, t, i, out):
    """The apex of the regular tet on the face of t opposite vertex i, on t's side."""
    a = T[t, (i + 1) % 4]
    b = T[t, (i + 2) % 4]
    c = T[t, (i + 3) % 4]
    d = T[t, i]
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    ln = math.sqrt(nx * nx + ny * ny + nz * nz)
    if ln == 0.0:
        return False
    cx = (P[a, 0] + P[b, 0] + P[c, 0]) / 3.0
    cy = (P[a, 1] + P[b, 1] + P[c, 1]) / 3.0
    cz = (P[a, 2] + P[b, 2] + P[c, 2]) / 3.0
    if (P[d, 0] - cx) * nx + (P[d, 1] - cy) * ny + (P[d, 2] - cz) * nz < 0.0:
        nx, ny, nz = -nx, -ny, -nz
    e = (math.sqrt(ux * ux + uy * uy + uz * uz) + math.sqrt(wx * wx + wy * wy + wz * wz)
         + math.sqrt((P[c, 0] - P[b, 0]) ** 2 + (P[c, 1] - P[b, 1]) ** 2 + (P[c, 2] - P[b, 2]) ** 2)) / 3.0
    h = math.sqrt(2.0 / 3.0) * e / ln
    out[0] = cx + h * nx
    out[1] = cy + h * ny
    out[2] = cz + h * nz
    return True


@kernel
def cavity_insertion_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold, depth, max_iter,
                           grow_below, passes, tries, relax, relax_from):
    """For each tet below ``threshold``: score the candidate positions of a new
    vertex -- its centroid and the regular apex over each of its faces -- by the
    worst tet of their best cavity (unsmoothed), and insert by :func:`insert_at`
    at the ``tries`` best ones in turn until one raises the local worst quality.
    Returns (insertions, full)."""
    star = np.empty(1024, dtype=np.int64)
    qbuf = np.empty(1024)
    slots = np.empty(1024, dtype=np.int64)
    cav = np.empty(MAX_TREE, dtype=np.int64)
    node_t = np.empty(MAX_TREE, dtype=np.int64)
    new = np.empty((4 * MAX_TREE, 4), dtype=np.int64)
    newq = np.empty(4 * MAX_TREE)
    x = np.empty(3)
    cand = np.empty((5, 3))
    score = np.empty(5)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        if cnt[C_NPTS] + 2 > P.shape[0] or FREE.shape[0] - cnt[1] + cnt[2] < 2 * MAX_CAVITY:
            return done, True
        m = cnt[C_NPTS]
        nc_ = 0
        for d in range(3):
            cand[0, d] = 0.25 * (P[T[t, 0], d] + P[T[t, 1], d] + P[T[t, 2], d] + P[T[t, 3], d])
        nc_ = 1
        for i in range(4):
            if _face_apex(P, T, t, i, x):
                cand[nc_, 0], cand[nc_, 1], cand[nc_, 2] = x[0], x[1], x[2]
                nc_ += 1
        for k in range(nc_):
            P[m, 0], P[m, 1], P[m, 2] = cand[k, 0], cand[k, 1], cand[k, 2]
            score[k] = cavity_star(P, T, N, MARK, cnt, t, m, qm, depth, grow_below, node_t, cav, new, newq)[2]
        order = np.argsort(-score[:nc_])
        r = 0
        for k in range(min(tries, nc_)):
            c = order[k]
            if score[c] <= 0.0:
                break
            r = insert_at(P, T, N, VT, VF, Q, FREE, MARK, cnt, t, cand[c, 0], cand[c, 1], cand[c, 2], qm,
                          depth, max_iter, star, qbuf, slots, 0.3, grow_below, passes, relax, relax_from)
            if r != 0:
                break
        if r < 0:
            return done, True
        if r > 0:
            done += 1
    return done, False

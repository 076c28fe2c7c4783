"""Shared kernels of the incremental 3D Delaunay constructions.

Data layout (also used by :mod:`meshlab_smooth.delaunay.flips3d`)
-----------------------------------------------------------------
``tets`` (m, 4) int32: vertex ids of each tetrahedron, positively oriented
(``orient3d(t0, t1, t2, t3) = +1``, i.e. det[t1-t0, t2-t0, t3-t0] > 0).
``nbr``  (m, 4) int32: ``nbr[t, i]`` is the tetrahedron across the face
*opposite vertex slot i*, or -1 on a boundary.
``FACE[i]`` lists the three other slots in the order that makes the face
oriented *inwards*: ``orient3d(tets[t, FACE[i]], tets[t, i]) = +1``.

The Delaunay code closes the triangulation with *ghost tetrahedra*: each convex
hull facet (a, b, c) carries a tetrahedron whose fourth vertex is the symbolic
vertex ``GHOST = -1`` outside the hull, so the structure is a triangulated
3-sphere and there are no -1 neighbours (Shewchuk, "Delaunay Mesh Generation",
2012, ch. 5). A ghost tetrahedron is oriented as if GHOST were a point beyond
its hull facet, so the inward face opposite the ghost slot has every real
vertex on its negative side.

A point p *conflicts* with a real tetrahedron if it is strictly inside its
circumsphere (symbolically perturbed: :func:`insphere_sos_xyz`), and with a
ghost tetrahedron if it is strictly beyond its hull facet, or on the facet's
plane and in conflict with the real tetrahedron across the facet (its
circumsphere cuts that plane in the facet's circumcircle, so this is the
in-circle test in the plane, with the same tie-breaking).

Deleted rows have ``tets[t, 0] == DEAD`` and go to a free stack.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.hashset import hash_slot
from meshlab_smooth.jit import kernel

from ..predicates.kernels import insphere_sos_xyz, orient3d_xyz
from .core2d import new_row, walk_random

GHOST = -1
DEAD = -2
FACE = np.array([[1, 3, 2], [0, 2, 3], [0, 3, 1], [0, 1, 2]], dtype=np.int64)


@kernel
def ghost_slot(tets, t):
    """Slot of the ghost vertex in t, or -1 for a real tetrahedron."""
    for i in range(4):
        if tets[t, i] == GHOST:
            return i
    return -1


@kernel
def orient_pts(pts, a, b, c, d):
    return orient3d_xyz(
        pts[a, 0], pts[a, 1], pts[a, 2], pts[b, 0], pts[b, 1], pts[b, 2],
        pts[c, 0], pts[c, 1], pts[c, 2], pts[d, 0], pts[d, 1], pts[d, 2],
    )


@kernel
def insphere_tet(pts, rank, tets, t, p):
    a = tets[t, 0]
    b = tets[t, 1]
    c = tets[t, 2]
    d = tets[t, 3]
    return insphere_sos_xyz(
        pts[a, 0], pts[a, 1], pts[a, 2], pts[b, 0], pts[b, 1], pts[b, 2],
        pts[c, 0], pts[c, 1], pts[c, 2], pts[d, 0], pts[d, 1], pts[d, 2],
        pts[p, 0], pts[p, 1], pts[p, 2], rank[a], rank[b], rank[c], rank[d], rank[p],
    )


@kernel
def face_orient(pts, tets, t, i, p):
    """orient3d of the inward face opposite slot i of t with point p."""
    return orient_pts(pts, tets[t, FACE[i, 0]], tets[t, FACE[i, 1]], tets[t, FACE[i, 2]], p)


@kernel
def conflict(pts, rank, tets, nbr, t, p):
    """True if p conflicts with tetrahedron t (real or ghost)."""
    g = ghost_slot(tets, t)
    if g < 0:
        return insphere_tet(pts, rank, tets, t, p) > 0
    o = face_orient(pts, tets, t, g, p)
    if o != 0:
        return o > 0
    return insphere_tet(pts, rank, tets, nbr[t, g], p) > 0


@kernel
def locate(pts, tets, nbr, start, p, state, nrows):
    """Real tetrahedron containing p (closed), or a ghost tetrahedron whose hull
    facet p is strictly beyond. Remembering stochastic walk (Devillers, Pion &
    Teillaud, "Walking in a triangulation", IJFCS 13(2), 2002) from ``start``,
    with a scan as a safety net."""
    t = start
    g = ghost_slot(tets, t)
    if g >= 0:
        t = nbr[t, g]
    prev = -1
    steps = 0
    while True:
        r = walk_random(state) & 3
        moved = False
        for k in range(4):
            i = (r + k) & 3
            u = nbr[t, i]
            if u == prev:
                continue  # p is on the inner side of the face we came through
            if face_orient(pts, tets, t, i, p) < 0:
                prev = t
                t = u
                moved = True
                break
        if not moved:
            return t
        if ghost_slot(tets, t) >= 0:
            return t
        steps += 1
        if steps > nrows:
            break
    for s in range(nrows):
        if tets[s, 0] == DEAD or ghost_slot(tets, s) >= 0:
            continue
        ok = True
        for i in range(4):
            if face_orient(pts, tets, s, i, p) < 0:
                ok = False
                break
        if ok:
            return s
    for s in range(nrows):
        g = ghost_slot(tets, s)
        if tets[s, 0] == DEAD or g < 0:
            continue
        if face_orient(pts, tets, s, g, p) > 0:
            return s
    return -1


@kernel
def kill_row(tets, free, cnt, t):
    for i in range(4):
        tets[t, i] = DEAD
    free[cnt[1]] = t
    cnt[1] += 1


@kernel
def slot_not_in(tets, x, a, b, c):
    """Slot of the vertex of tet x that is none of a, b, c."""
    for s in range(4):
        v = tets[x, s]
        if v != a and v != b and v != c:
            return s
    return -1


@kernel
def init_tetrahedron(pts, tets, nbr, free, cnt, a, b, c, d):
    """The real tetrahedron (a, b, c, d) (made positive) and its four ghosts.
    Returns the real row."""
    if orient_pts(pts, a, b, c, d) < 0:
        c, d = d, c
    t = new_row(free, cnt)
    tets[t, 0] = a
    tets[t, 1] = b
    tets[t, 2] = c
    tets[t, 3] = d
    rows = np.empty(5, dtype=np.int64)
    rows[0] = t
    for i in range(4):
        g = new_row(free, cnt)
        rows[i + 1] = g
        for s in range(4):
            tets[g, s] = tets[t, s]
        tets[g, i] = GHOST
        # the ghost is on the other side of the shared face: odd permutation
        s1 = (i + 1) & 3
        s2 = (i + 2) & 3
        tmp = tets[g, s1]
        tets[g, s1] = tets[g, s2]
        tets[g, s2] = tmp
    # link by matching faces (brute force over the 5 tetrahedra)
    for x in range(5):
        tx = rows[x]
        for i in range(4):
            fa = tets[tx, FACE[i, 0]]
            fb = tets[tx, FACE[i, 1]]
            fc = tets[tx, FACE[i, 2]]
            for y in range(5):
                ty = rows[y]
                if ty == tx:
                    continue
                s = slot_not_in(tets, ty, fa, fb, fc)
                cnt_in = 0
                for q in range(4):
                    v = tets[ty, q]
                    if v == fa or v == fb or v == fc:
                        cnt_in += 1
                if cnt_in == 3:
                    nbr[tx, i] = ty
                    nbr[ty, s] = tx
    return t


@kernel
def start_mesh(pts, first):
    """Mesh arrays for the n points (7n + 64 rows; callers grow them with
    :func:`grow_mesh`) holding the tetrahedron ``first[:4]`` and its ghosts.
    Returns (tets, nbr, mark, free, cnt, start row)."""
    cap = 7 * pts.shape[0] + 64
    tets = np.full((cap, 4), DEAD, dtype=np.int32)
    nbr = np.full((cap, 4), -1, dtype=np.int32)
    mark = np.zeros(cap, dtype=np.int64)
    free = np.empty(cap, dtype=np.int32)
    cnt = np.zeros(2, dtype=np.int64)
    start = init_tetrahedron(pts, tets, nbr, free, cnt, first[0], first[1], first[2], first[3])
    return tets, nbr, mark, free, cnt, start


@kernel
def _edge_key(u, v, n):
    if u > v:
        u, v = v, u
    return np.int64(u + 1) * (n + 2) + (v + 1)


@kernel
def fill_cavity(tets, nbr, free, cnt, p, cav, ncav, bf, bo, nb, hkey, hval, hused, n, out_rows):
    """Replace the cavity rows ``cav[:ncav]`` by the tetrahedra (bf[k], p) over
    its boundary faces ``bf[k]`` (oriented inwards, outer neighbour ``bo[k]``).

    ``hkey`` (size a power of two, all -1), ``hval`` and ``hused`` are scratch
    for matching the new faces around p by their boundary edge; ``hkey`` is
    left all -1. The new rows are written to ``out_rows[:nb]`` if it is long
    enough. Returns one new row.
    """
    for k in range(ncav):
        kill_row(tets, free, cnt, cav[k])
    nused = 0
    last = -1
    for k in range(nb):
        r = new_row(free, cnt)
        f0 = bf[k, 0]
        f1 = bf[k, 1]
        f2 = bf[k, 2]
        tets[r, 0] = f0
        tets[r, 1] = f1
        tets[r, 2] = f2
        tets[r, 3] = p
        if k < out_rows.shape[0]:
            out_rows[k] = r
        o = bo[k]
        nbr[r, 3] = o
        nbr[o, slot_not_in(tets, o, f0, f1, f2)] = r
        for s in range(3):
            # face opposite slot s is (the other two boundary vertices, p)
            if s == 0:
                u = f1
                v = f2
            elif s == 1:
                u = f0
                v = f2
            else:
                u = f0
                v = f1
            key = _edge_key(u, v, n)
            h = hash_slot(hkey, key)
            if hkey[h] == -1:
                hkey[h] = key
                hval[h] = r * 4 + s
                hused[nused] = h
                nused += 1
            else:
                other = hval[h]
                r2 = other >> 2
                s2 = other & 3
                nbr[r, s] = r2
                nbr[r2, s2] = r
                hkey[h] = -3  # matched: occupied, matches no key (cleared below)
        last = r
    for k in range(nused):
        hkey[hused[k]] = -1
    return last


@kernel
def grow_mesh(tets, nbr, mark, free, newcap):
    """Copies of the mesh arrays with ``newcap`` rows."""
    m = tets.shape[0]
    t2 = np.full((newcap, 4), DEAD, dtype=np.int32)
    n2 = np.full((newcap, 4), -1, dtype=np.int32)
    k2 = np.zeros(newcap, dtype=np.int64)
    f2 = np.empty(newcap, dtype=np.int32)
    t2[:m] = tets
    n2[:m] = nbr
    k2[:m] = mark
    f2[:m] = free
    return t2, n2, k2, f2


@kernel
def extract_real(tets, nrows):
    """The live real tetrahedra as an (m, 4) int64 array."""
    m = 0
    for t in range(nrows):
        if tets[t, 0] != DEAD and ghost_slot(tets, t) < 0:
            m += 1
    out = np.empty((m, 4), dtype=np.int64)
    m = 0
    for t in range(nrows):
        if tets[t, 0] != DEAD and ghost_slot(tets, t) < 0:
            for i in range(4):
                out[m, i] = tets[t, i]
            m += 1
    return out

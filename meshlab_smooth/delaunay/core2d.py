"""Shared kernels of the incremental 2D Delaunay constructions.

The triangulation is stored as in :mod:`meshlab_smooth.delaunay.flips2d`
(``tri``/``nbr`` int32 arrays, counterclockwise triangles, ``nbr[t, i]`` across
the edge opposite slot i) and is closed by *ghost triangles*: every convex-hull
edge ``(u, w)`` has a ghost triangle ``(GHOST, u, w)`` whose third vertex is the
symbolic vertex ``GHOST = -1`` lying outside the hull. The ghost triangles make
the structure a triangulated sphere, so insertion outside the hull is no special
case (Shewchuk, "Delaunay Mesh Generation", Chapman & Hall 2012, ch. 3).

Deleted rows have ``tri[t, 0] == DEAD`` and are kept on a free stack.

A point p *conflicts* with a real triangle if it is strictly inside its
circumcircle (symbolically perturbed, see
:func:`meshlab_smooth.predicates.kernels.incircle_sos_nb`), and with a ghost
triangle over hull edge (u, w) if it is strictly outside that edge, or on its
line and in conflict with the real triangle across it (which means: strictly
between u and w).

Every topological decision uses the exact predicates.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from ..predicates.kernels import incircle_sos_nb, orient2d_nb
from ..surface.topology import local_index

GHOST = -1
DEAD = -2


@kernel
def ghost_slot(tri, t):
    """Slot of the ghost vertex in triangle t, or -1 for a real triangle."""
    return local_index(tri, t, GHOST)


@kernel
def orient_pts(pts, a, b, c):
    return orient2d_nb(pts[a, 0], pts[a, 1], pts[b, 0], pts[b, 1], pts[c, 0], pts[c, 1])


@kernel
def incircle_tri(pts, rank, tri, t, p):
    a = tri[t, 0]
    b = tri[t, 1]
    c = tri[t, 2]
    return incircle_sos_nb(
        pts[a, 0], pts[a, 1], pts[b, 0], pts[b, 1], pts[c, 0], pts[c, 1], pts[p, 0], pts[p, 1],
        rank[a], rank[b], rank[c], rank[p],
    )


@kernel
def conflict(pts, rank, tri, nbr, t, p):
    """True if point p conflicts with triangle t (real or ghost)."""
    g = ghost_slot(tri, t)
    if g < 0:
        return incircle_tri(pts, rank, tri, t, p) > 0
    u = tri[t, (g + 1) % 3]
    w = tri[t, (g + 2) % 3]
    o = orient_pts(pts, u, w, p)
    if o != 0:
        return o > 0
    return incircle_tri(pts, rank, tri, nbr[t, g], p) > 0


@kernel
def walk_random(state):
    """xorshift64*: cheap randomness for the stochastic walks of both dimensions."""
    x = state[0]
    x ^= x >> 12
    x ^= x << 25
    x ^= x >> 27
    state[0] = x
    return (x * np.int64(2685821657736338717)) >> 33


@kernel
def walk_state(seed):
    """Nonzero xorshift state for :func:`walk_random` from an integer seed."""
    return np.array([np.int64(seed) * 2 + 88172645463325252], dtype=np.int64)


@kernel
def locate(pts, tri, nbr, start, p, state, ntri):
    """Triangle containing p (closed), or the ghost triangle whose hull edge p is
    strictly beyond. Stochastic visibility walk from ``start``; falls back to a
    scan if the walk exceeds ``ntri`` steps (it never should on a Delaunay
    triangulation)."""
    t = start
    g = ghost_slot(tri, t)
    if g >= 0:
        t = nbr[t, g]
    steps = 0
    while True:
        r = walk_random(state) % 3
        moved = False
        for k in range(3):
            i = (r + k) % 3
            u = tri[t, (i + 1) % 3]
            w = tri[t, (i + 2) % 3]
            if orient_pts(pts, u, w, p) < 0:
                t = nbr[t, i]
                moved = True
                break
        if not moved:
            return t
        if ghost_slot(tri, t) >= 0:
            return t
        steps += 1
        if steps > ntri:
            break
    # Scan fallback: a real triangle containing p, else a ghost p is beyond.
    for s in range(ntri):
        if tri[s, 0] == DEAD or ghost_slot(tri, s) >= 0:
            continue
        ok = True
        for i in range(3):
            if orient_pts(pts, tri[s, (i + 1) % 3], tri[s, (i + 2) % 3], p) < 0:
                ok = False
                break
        if ok:
            return s
    for s in range(ntri):
        g = ghost_slot(tri, s)
        if tri[s, 0] == DEAD or g < 0:
            continue
        if orient_pts(pts, tri[s, (g + 1) % 3], tri[s, (g + 2) % 3], p) > 0:
            return s
    return -1


@kernel
def new_row(free, cnt):
    """Index of an unused row (free stack first)."""
    if cnt[1] > 0:
        cnt[1] -= 1
        return free[cnt[1]]
    r = cnt[0]
    cnt[0] += 1
    return r


@kernel
def kill_row(tri, free, cnt, t):
    tri[t, 0] = DEAD
    tri[t, 1] = DEAD
    tri[t, 2] = DEAD
    free[cnt[1]] = t
    cnt[1] += 1


@kernel
def init_triangle(pts, tri, nbr, free, cnt, a, b, c):
    """Start with the real triangle (a, b, c) (made counterclockwise) and its
    three ghosts. Returns the real triangle's row."""
    if orient_pts(pts, a, b, c) < 0:
        b, c = c, b
    t = new_row(free, cnt)
    tri[t, 0] = a
    tri[t, 1] = b
    tri[t, 2] = c
    g = np.empty(3, dtype=np.int64)
    for i in range(3):
        s = new_row(free, cnt)
        g[i] = s
        # ghost across the edge opposite slot i: (GHOST, w, u) for edge (u, w)
        u = tri[t, (i + 1) % 3]
        w = tri[t, (i + 2) % 3]
        tri[s, 0] = GHOST
        tri[s, 1] = w
        tri[s, 2] = u
        nbr[t, i] = s
        nbr[s, 0] = t
    # ghost g[i] = (G, v[i+2], v[i+1]): its edge (v[i+1], G) (opposite slot 1) is
    # shared with the ghost over edge (v[i], v[i+1]) = g[i+2]; its edge
    # (G, v[i+2]) (opposite slot 2) with the ghost over (v[i+2], v[i]) = g[i+1].
    for i in range(3):
        nbr[g[i], 1] = g[(i + 2) % 3]
        nbr[g[i], 2] = g[(i + 1) % 3]
    return t


@kernel
def start_mesh(pts, first):
    """Mesh arrays for the n points (2n + 16 rows, enough for every triangle and
    ghost) holding the triangle ``first[:3]`` and its ghosts.
    Returns (tri, nbr, free, cnt, start row)."""
    cap = 2 * pts.shape[0] + 16
    tri = np.full((cap, 3), DEAD, dtype=np.int32)
    nbr = np.full((cap, 3), -1, dtype=np.int32)
    free = np.empty(cap, dtype=np.int32)
    cnt = np.zeros(2, dtype=np.int64)
    start = init_triangle(pts, tri, nbr, free, cnt, first[0], first[1], first[2])
    return tri, nbr, free, cnt, start


@kernel
def fill_cavity(tri, nbr, free, cnt, p, cav, ncav, bu, bw, bo, nb, by_first, nvert):
    """Replace the cavity triangles ``cav[:ncav]`` by the fan from p over the
    boundary edges ``(bu[k], bw[k])`` (counterclockwise as seen from inside, with
    outer neighbour ``bo[k]``). ``by_first`` is scratch of size nvert + 1.
    Returns the row of one new triangle."""
    for k in range(ncav):
        kill_row(tri, free, cnt, cav[k])
    last = -1
    for k in range(nb):
        t = new_row(free, cnt)
        u = bu[k]
        w = bw[k]
        tri[t, 0] = p
        tri[t, 1] = u
        tri[t, 2] = w
        o = bo[k]
        nbr[t, 0] = o
        # the outer triangle pointed to a (now dead) cavity row across (w, u)
        for j in range(3):
            a = tri[o, (j + 1) % 3]
            b = tri[o, (j + 2) % 3]
            if a == w and b == u:
                nbr[o, j] = t
                break
        by_first[u if u >= 0 else nvert] = t
        last = t
    # link the fan: (p, u, w) is next to (p, w, x) across their edge (w, p)
    for k in range(nb):
        u = bu[k]
        w = bw[k]
        t = by_first[u if u >= 0 else nvert]
        s = by_first[w if w >= 0 else nvert]
        nbr[t, 1] = s
        nbr[s, 2] = t
    return last


@kernel
def extract_real(tri, nrows):
    """The real (non-ghost, live) triangles as an (m, 3) int64 array."""
    m = 0
    for t in range(nrows):
        if tri[t, 0] != DEAD and ghost_slot(tri, t) < 0:
            m += 1
    out = np.empty((m, 3), dtype=np.int64)
    m = 0
    for t in range(nrows):
        if tri[t, 0] != DEAD and ghost_slot(tri, t) < 0:
            out[m, 0] = tri[t, 0]
            out[m, 1] = tri[t, 1]
            out[m, 2] = tri[t, 2]
            m += 1
    return out

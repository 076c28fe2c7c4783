"""Incremental 2D Delaunay triangulation by Lawson flips.

For each new point p: locate it, split the triangle containing it into three
(1-3 split; 2-4 split of the two triangles sharing an edge when p lies on that
edge; a ghost triangle when p is outside the hull), then flip every edge of the
link of p that is not locally Delaunay, pushing the two new link edges of each
flip, until all are (thesis Sec. 2.1.2, Algorithm "insert by flips"). Edges
between two ghost triangles are hull edges incident to the ghost vertex: such an
edge is flipped when p lies strictly outside the hull edge of the other ghost
(the hull is reflex there), which adds the real triangle that closes it.

Reference: C. L. Lawson, "Software for C1 surface interpolation", 1977;
B. Joe / L. Guibas & J. Stolfi for the insertion-by-flips analysis.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from .core2d import GHOST, conflict, fill_cavity, ghost_slot, locate, orient_pts, start_mesh, walk_state
from .flips2d import flip22_2d, slot_towards


@kernel
def _split(pts, tri, nbr, free, cnt, p, t, cav, bu, bw, bo, by_first, n):
    """Split the triangle(s) containing p: returns a new row."""
    ncav = 1
    cav[0] = t
    g = ghost_slot(tri, t)
    on_edge = -1
    if g < 0:
        for i in range(3):
            if orient_pts(pts, tri[t, (i + 1) % 3], tri[t, (i + 2) % 3], p) == 0:
                on_edge = i
                break
    nb = 0
    if on_edge >= 0:
        s = nbr[t, on_edge]
        cav[1] = s
        ncav = 2
        for c in (np.int64(t), np.int64(s)):
            for i in range(3):
                if nbr[c, i] == t or nbr[c, i] == s:
                    continue
                bu[nb] = tri[c, (i + 1) % 3]
                bw[nb] = tri[c, (i + 2) % 3]
                bo[nb] = nbr[c, i]
                nb += 1
    else:
        for i in range(3):
            bu[nb] = tri[t, (i + 1) % 3]
            bw[nb] = tri[t, (i + 2) % 3]
            bo[nb] = nbr[t, i]
            nb += 1
    fill_cavity(tri, nbr, free, cnt, p, cav, ncav, bu, bw, bo, nb, by_first, n)
    return nb


@kernel
def _want_flip(pts, rank, tri, nbr, t, i):
    """Should the link edge opposite p = tri[t, i] be flipped? Decided exactly;
    the flip must also leave a counterclockwise real triangle."""
    u = nbr[t, i]
    gt = ghost_slot(tri, t)
    gu = ghost_slot(tri, u)
    p = tri[t, i]
    a = tri[t, (i + 1) % 3]
    b = tri[t, (i + 2) % 3]
    j = slot_towards(nbr, u, t)
    q = tri[u, j]
    if gt < 0 and gu >= 0:
        return False  # hull edge seen from inside: never flipped
    if not conflict(pts, rank, tri, nbr, u, p):
        return False
    # New triangles (p, a, q) and (p, q, b): the real ones must be ccw.
    if a != GHOST and q != GHOST and orient_pts(pts, p, a, q) <= 0:
        return False
    if b != GHOST and q != GHOST and orient_pts(pts, p, q, b) <= 0:
        return False
    return True


@kernel
def triangulate_lawson_2d(pts, rank, first, order, seed):
    """Same contract as :func:`.bowyer_watson_2d.triangulate_bw_2d`; also
    returns the number of flips performed."""
    n = pts.shape[0]
    tri, nbr, free, cnt, start = start_mesh(pts, first)
    cav = np.empty(4, dtype=np.int64)
    bu = np.empty(8, dtype=np.int64)
    bw = np.empty(8, dtype=np.int64)
    bo = np.empty(8, dtype=np.int64)
    by_first = np.empty(n + 1, dtype=np.int64)
    queue = np.empty(tri.shape[0], dtype=np.int64)
    state = walk_state(seed)
    nflips = 0
    for k in range(order.shape[0]):
        p = order[k]
        t = locate(pts, tri, nbr, start, p, state, cnt[0])
        nb = _split(pts, tri, nbr, free, cnt, p, t, cav, bu, bw, bo, by_first, n)
        # The new triangles are the rows last taken; find them through by_first.
        nq = 0
        for e in range(nb):
            u = bu[e]
            queue[nq] = by_first[u if u >= 0 else n]
            nq += 1
        # Stack of triangles whose edge opposite p must be checked.
        while nq > 0:
            nq -= 1
            t = queue[nq]
            i = 0
            while i < 3 and tri[t, i] != p:
                i += 1
            if i == 3:
                continue
            start = t
            if _want_flip(pts, rank, tri, nbr, t, i):
                u = flip22_2d(tri, nbr, t, i)
                nflips += 1
                if nq + 2 > queue.shape[0]:
                    grown = np.empty(2 * queue.shape[0], dtype=np.int64)
                    grown[:nq] = queue[:nq]
                    queue = grown
                queue[nq] = t
                queue[nq + 1] = u
                nq += 2
    return tri, nbr, cnt[0], nflips

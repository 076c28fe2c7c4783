"""Incremental 2D Delaunay triangulation by Bowyer-Watson cavity insertion.

For each new point p: locate the triangle containing p by a walk, grow the
*cavity* of all triangles in conflict with p (circumcircle strictly containing
p, symbolically perturbed; ghost triangles per :mod:`.core2d`) by a search over
neighbours, delete it and connect p to the cavity boundary.

References: A. Bowyer, "Computing Dirichlet tessellations", Comput. J. 24(2),
1981; D. F. Watson, "Computing the n-dimensional Delaunay tessellation with
application to Voronoi polytopes", Comput. J. 24(2), 1981; the thesis Sec. 2.1.1.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from .core2d import conflict, fill_cavity, locate, start_mesh, walk_state


@kernel
def cavity_2d(pts, rank, tri, nbr, mark, stamp, p, seed, stack, cav, bu, bw, bo):
    """Collect the conflict region of p grown from ``seed`` (which must conflict).

    Fills ``cav`` with the cavity rows and (bu, bw, bo) with its boundary edges
    (counterclockwise from inside) and their outer neighbours. ``mark`` rows are
    set to ``stamp`` (inside) or ``-stamp`` (tested, outside).
    Returns (ncav, nboundary).
    """
    ns = 0
    stack[ns] = seed
    ns += 1
    mark[seed] = stamp
    ncav = 0
    nb = 0
    while ns > 0:
        ns -= 1
        c = stack[ns]
        cav[ncav] = c
        ncav += 1
        for i in range(3):
            u = nbr[c, i]
            mu = mark[u]
            if mu == stamp:
                continue
            if mu != -stamp:
                if conflict(pts, rank, tri, nbr, u, p):
                    mark[u] = stamp
                    stack[ns] = u
                    ns += 1
                    continue
                mark[u] = -stamp
            bu[nb] = tri[c, (i + 1) % 3]
            bw[nb] = tri[c, (i + 2) % 3]
            bo[nb] = u
            nb += 1
    return ncav, nb


@kernel
def triangulate_bw_2d(pts, rank, first, order, seed):
    """Delaunay triangulation of ``pts`` (n, 2), all distinct.

    ``first`` holds three non-collinear vertex ids forming the initial triangle,
    ``order`` the remaining ids in insertion order, ``rank`` the symbolic
    perturbation priorities. Returns (tri, nbr, nrows) including ghosts.
    """
    n = pts.shape[0]
    tri, nbr, free, cnt, start = start_mesh(pts, first)
    cap = tri.shape[0]
    mark = np.zeros(cap, dtype=np.int64)
    stack = np.empty(cap, dtype=np.int64)
    cav = np.empty(cap, dtype=np.int64)
    bu = np.empty(cap, dtype=np.int64)
    bw = np.empty(cap, dtype=np.int64)
    bo = np.empty(cap, dtype=np.int64)
    by_first = np.empty(n + 1, dtype=np.int64)
    state = walk_state(seed)
    for k in range(order.shape[0]):
        p = order[k]
        t = locate(pts, tri, nbr, start, p, state, cnt[0])
        ncav, nb = cavity_2d(pts, rank, tri, nbr, mark, k + 1, p, t, stack, cav, bu, bw, bo)
        start = fill_cavity(tri, nbr, free, cnt, p, cav, ncav, bu, bw, bo, nb, by_first, n)
    return tri, nbr, cnt[0]

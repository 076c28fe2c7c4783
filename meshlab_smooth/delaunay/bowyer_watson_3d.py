"""Incremental 3D Delaunay tetrahedralization by Bowyer-Watson cavity insertion.

For each point p: walk to the tetrahedron containing p, collect the cavity of
all tetrahedra in conflict with p (circumsphere strictly containing p under
symbolic perturbation; ghost tetrahedra per :mod:`.core3d`) by a search over
face neighbours, delete it and connect p to every boundary face of the cavity.
Exact predicates make the cavity star-shaped from p, so every new tetrahedron is
positively oriented.

References: A. Bowyer, Comput. J. 24(2), 1981; D. F. Watson, Comput. J. 24(2),
1981; the thesis Sec. 2.1.1 ("In 3D, all tetrahedra are deleted whose
circumspheres contain p forming a cavity").
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from .core2d import walk_state
from .core3d import FACE, conflict, fill_cavity, grow_mesh, locate, start_mesh


@kernel
def cavity_3d(pts, rank, tets, nbr, mark, stamp, p, seeds, nseeds, stack, cav, bf, bo):
    """Conflict region of p grown from ``seeds[:nseeds]`` (which are taken as
    in conflict without testing). Returns (ncav, nboundary), or (-1, -1) if the
    scratch arrays are too small (marks are then stale: use a new stamp).

    Boundary faces are stored inward-oriented in ``bf`` with their outer
    neighbour in ``bo``.
    """
    cap = stack.shape[0]
    ns = 0
    for k in range(nseeds):
        s = seeds[k]
        if mark[s] != stamp:
            mark[s] = stamp
            stack[ns] = s
            ns += 1
    ncav = 0
    nb = 0
    while ns > 0:
        ns -= 1
        c = stack[ns]
        if ncav >= cap:
            return -1, -1
        cav[ncav] = c
        ncav += 1
        for i in range(4):
            u = nbr[c, i]
            mu = mark[u]
            if mu == stamp:
                continue
            if mu != -stamp:
                if conflict(pts, rank, tets, nbr, u, p):
                    mark[u] = stamp
                    if ns >= cap:
                        return -1, -1
                    stack[ns] = u
                    ns += 1
                    continue
                mark[u] = -stamp
            if nb >= bo.shape[0]:
                return -1, -1
            bf[nb, 0] = tets[c, FACE[i, 0]]
            bf[nb, 1] = tets[c, FACE[i, 1]]
            bf[nb, 2] = tets[c, FACE[i, 2]]
            bo[nb] = u
            nb += 1
    return ncav, nb


@kernel
def new_scratch(size):
    """Scratch arrays for cavities of up to ``size`` tetrahedra."""
    stack = np.empty(size, dtype=np.int64)
    cav = np.empty(size, dtype=np.int64)
    bf = np.empty((2 * size + 8, 3), dtype=np.int64)
    bo = np.empty(2 * size + 8, dtype=np.int64)
    hsize = 64
    while hsize < 8 * (2 * size + 8):
        hsize *= 2
    hkey = np.full(hsize, -1, dtype=np.int64)
    hval = np.empty(hsize, dtype=np.int64)
    hused = np.empty(hsize, dtype=np.int64)
    return stack, cav, bf, bo, hkey, hval, hused


@kernel
def triangulate_bw_3d(pts, rank, first, order, seed):
    """Delaunay tetrahedralization of distinct points ``pts`` (n, 3).

    ``first``: four non-coplanar vertex ids for the initial tetrahedron;
    ``order``: the other ids in insertion order; ``rank``: perturbation
    priorities. Returns (tets, nbr, nrows) including ghost tetrahedra.
    """
    n = pts.shape[0]
    tets, nbr, mark, free, cnt, start = start_mesh(pts, first)
    size = 1024
    stack, cav, bf, bo, hkey, hval, hused = new_scratch(size)
    seeds = np.empty(1, dtype=np.int64)
    no_rows = np.empty(0, dtype=np.int64)
    state = walk_state(seed)
    stamp = 0
    for k in range(order.shape[0]):
        p = order[k]
        t = locate(pts, tets, nbr, start, p, state, cnt[0])
        seeds[0] = t
        while True:
            stamp += 1
            ncav, nb = cavity_3d(pts, rank, tets, nbr, mark, stamp, p, seeds, 1, stack, cav, bf, bo)
            if ncav >= 0:
                break
            size *= 2
            stack, cav, bf, bo, hkey, hval, hused = new_scratch(size)
        # rows needed beyond the reusable ones
        if cnt[0] + nb - ncav - cnt[1] + 8 > tets.shape[0]:
            newcap = max(tets.shape[0] * 3 // 2, cnt[0] + nb + 64)
            tets, nbr, mark, free = grow_mesh(tets, nbr, mark, free, newcap)
        start = fill_cavity(tets, nbr, free, cnt, p, cav, ncav, bf, bo, nb, hkey, hval, hused, n, no_rows)
    return tets, nbr, cnt[0]

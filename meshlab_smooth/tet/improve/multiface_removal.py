"""Multi-face removal: the inverse of edge removal, with the best set of faces.

Two vertices u and w are *sandwiched* around a set of interior triangles when every
triangle ``(p, q, x)`` of the set is a face of two tets, ``(u, p, q, x)`` above it and
``(w, p, q, x)`` below. If the set is a triangulated polygon with no vertex inside, its
2k tets can be replaced by the k + 2 tets ``(u, w, p, q)`` around a new edge u-w, one per
edge ``(p, q)`` of the polygon's outline. The 2-3 flip is the case k = 1; edge removal is
the inverse (a ring of n tets around u-w becomes 2n - 4). Starting from a bad tet's face,
the sandwiched triangles reachable across polygon edges form a tree (grown breadth first
up to ``max_faces``); the set whose outline tets have the best worst quality is found by
dynamic programming over that tree: at each triangle, every outline edge is either kept
(its tet ``(u, w, p, q)``) or crossed into the triangle beyond, whichever gives the better
worst quality of its subtree.

J. R. Shewchuk, "Two Discrete Optimization Algorithms for the Topological Improvement of
Tetrahedral Meshes" (2002), sec. 3; used with edge removal, smoothing and vertex insertion
by B. M. Klingner and J. R. Shewchuk, "Aggressive Tetrahedral Mesh Improvement" (Stellar,
IMR 2007). As every change here, a removal is kept only if the worst new tet is better
than the worst old one; every new tet is checked with the exact ``orient3d`` (through the
quality, which is -1 for a tet that is not positive), and interior faces only are removed,
so the boundary never changes.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.delaunay.core3d import slot_not_in
from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.jit import kernel
from meshlab_smooth.tet.improve._core import (WorkMesh, best_subtrees, chosen_subtree, even_pair, find_edge_tet,
                                              local_index, neighbor_index, replace_cavity)
from meshlab_smooth.tet.improve._kernels import tet_quality
from meshlab_smooth.tet.improve.regions import keeps_cell_data

#: Most sandwiched triangles one removal considers (2k old tets become k + 2)
MAX_FACES = 12


@kernel
def try_multiface_removal(P, T, N, VT, Q, FREE, MARK, cnt, t, i, qm, max_faces, S, slots_out):
    """Remove the face of tet ``t`` opposite local vertex ``i``, with the best set of the faces
    sandwiched between the two apexes around it (module docstring). ``S`` is
    :func:`removal_scratch`. Returns the number of new tets, 0 if not improved or not possible,
    -1 if the arrays are full."""
    up, lo, pv, entry, er, ec, ed, kid, stop, val, seen, buf, nodes, old, new, newq = S
    tn = N[t, i]
    if tn < 0:
        return 0
    u = T[t, i]
    w = T[tn, neighbor_index(N, tn, t)]
    if find_edge_tet(u, w, T, N, VT, MARK, cnt, buf) >= 0:
        return 0  # the new edge is there already
    # the tree of sandwiched faces: node k is the face (up[k] minus u) = (lo[k] minus w)
    up[0] = t
    lo[0] = tn
    pv[0] = -1
    entry[0] = -1
    nn = 1
    head = 0
    while head < nn:
        k = head
        head += 1
        s = 0
        for li in range(4):
            r = T[up[k], li]
            if r == u:
                continue
            # the polygon edge opposite r in this face
            c, d = even_pair(T, up[k], u, r)  # (u, c, d, r) positive, so (u, c, d, w) is the new tet
            er[k, s] = r
            ec[k, s] = c
            ed[k, s] = d
            kid[k, s] = -1
            if r == pv[k]:
                entry[k] = s  # the edge to the parent: not an outline edge of this subtree
                s += 1
                continue
            stop[k, s] = tet_quality(P, u, c, d, w, qm)
            tu = N[up[k], li]
            tw = N[lo[k], local_index(T, lo[k], r)]
            if tu >= 0 and tw >= 0 and nn < max_faces:
                su = slot_not_in(T, tu, u, c, d)
                sw = slot_not_in(T, tw, w, c, d)
                y = T[tu, su] if su >= 0 else -1
                if y >= 0 and sw >= 0 and y == T[tw, sw] and y != w:
                    fresh = True
                    for m in range(nn):
                        if up[m] == tu:
                            fresh = False
                    if fresh:
                        up[nn] = tu
                        lo[nn] = tw
                        pv[nn] = y
                        kid[k, s] = nn
                        nn += 1
            s += 1
    best_subtrees(nn, kid, stop, entry, val)
    if not val[0] > 0.0:
        return 0
    # the chosen faces, their old tets and the outline's new tets
    nchosen = chosen_subtree(kid, stop, entry, val, nodes)
    nold = 0
    nnew = 0
    nseen = 0
    for j in range(nchosen):
        k = nodes[j]
        old[nold] = up[k]
        old[nold + 1] = lo[k]
        nold += 2
        for s in range(3):
            g = kid[k, s]
            if s == entry[k] or (g >= 0 and val[g] > stop[k, s]):
                continue  # the parent's edge, or grown into the face beyond
            new[nnew, 0] = u
            new[nnew, 1] = ec[k, s]
            new[nnew, 2] = ed[k, s]
            new[nnew, 3] = w
            newq[nnew] = stop[k, s]
            nnew += 1
        for s in range(3):
            x = er[k, s]
            known = False
            for m in range(nseen):
                if seen[m] == x:
                    known = True
            if not known:
                seen[nseen] = x
                nseen += 1
    # a polygon with no vertex inside has (faces + 2) vertices: a vertex all of whose faces were
    # chosen would be left in no tet. The tree cannot reach all the faces around a vertex without
    # cutting one of its edges, whose two outline tets then face opposite ways (one is invalid), so
    # this is a backstop
    if nseen != nold // 2 + 2:
        return 0
    oldmin = np.inf
    for k in range(nold):
        oldmin = min(oldmin, Q[old[k]])
    if not val[0] > oldmin:
        return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, old, nold, new, nnew, newq, slots_out, False)
    if r == 1:
        return nnew
    return -1 if r == 2 else 0


def removal_scratch(max_faces: int = MAX_FACES):
    """Scratch arrays of :func:`try_multiface_removal` (one tuple, allocated once per sweep, so that a
    removal allocates nothing): the tree (faces' upper and lower tets, the vertex opposite the parent
    edge, the parent's slot, each slot's vertex and edge, child, stop quality), the subtree values,
    the vertices seen, a buffer for the edge search, and the chosen nodes, old tets, new tets and
    their qualities."""
    m = max_faces
    return (np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m, np.int64),
            np.empty((m, 3), np.int64), np.empty((m, 3), np.int64), np.empty((m, 3), np.int64),
            np.empty((m, 3), np.int64), np.empty((m, 3)), np.empty(m), np.empty(m + 2, np.int64),
            np.empty(1024, np.int64), np.empty(m, np.int64), np.empty(2 * m, np.int64),
            np.empty((m + 2, 4), np.int64), np.empty(m + 2))


@kernel
def multiface_removal_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, max_faces, threshold, S):
    """Try removing each face of every tet in ``tets`` whose quality is below ``threshold``
    (worst first is the caller's order). Returns (removals, full), full True if the arrays
    ran out of space."""
    slots = np.empty(max_faces + 2, np.int64)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        for i in range(4):
            r = try_multiface_removal(P, T, N, VT, Q, FREE, MARK, cnt, t, i, qm, max_faces, S, slots)
            if r < 0:
                return done, True
            if r > 0:
                done += 1
                break
    return done, False


@keeps_cell_data
def remove_faces(tet, *, quality: str = "combined", max_faces: int = MAX_FACES, threshold: float = np.inf,
                 max_passes: int = 5):
    """Multi-face removal over a whole tet mesh: for every tet below ``threshold`` (worst first),
    remove the first of its interior faces whose best sandwiched set raises the worst quality.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified).
    quality : str, default "combined"
        Quality measure.
    max_faces : int, default MAX_FACES (12)
        Most sandwiched triangles one removal considers (at least 1; 1 is the 2-3 flip).
    threshold : float, default inf
        Only tets below this quality are visited.
    max_passes : int, default 5
        Sweeps; stops early when a sweep removes nothing.

    Returns
    -------
    (TetMesh, dict)
        The new mesh and ``{"removals", "passes"}``.
    """
    if not 1 <= max_faces <= 64:
        raise MeshInputError(f"max_faces must be in [1, 64], got {max_faces}")
    wm = WorkMesh(tet, quality=quality, spare=0.5)
    total, passes = wm.sweep_passes(multiface_removal_sweep, threshold, max_passes, wm.qm, max_faces, threshold,
                                    removal_scratch(max_faces))
    return wm.to_tetmesh(release=True), {"removals": total, "passes": passes}

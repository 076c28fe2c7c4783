"""Edge removal: the solid-angle paper's edge swap ES generalised to rings of any size.

An interior edge (a, b) shared by a ring of n tets (a, b, r_i, r_{i+1}) is removed
by triangulating the ring polygon r_0 ... r_{n-1} into n - 2 triangles and joining
each triangle to a and to b: n tets become 2n - 4 ("On Measuring the
Quality of 3-D Triangulation", sec. 4.2 and Table 1: after ES at most n - 2 solid
angles meet at a or b and at most 4 tets share a new edge). n = 3 is the 3-2 flip,
n = 4 the 4-4 flip. The best triangulation -- the one maximising the worst quality
of the new tets -- is found by dynamic programming over the sub-polygons
r_i ... r_j in O(n^3) (Klincsek, "Minimal triangulations of polygonal domains",
1980; as used for tetrahedral edge removal by Shewchuk, "Two Discrete
Optimization Algorithms for the Topological Improvement of Tetrahedral Meshes",
2002). Rings up to :data:`MAX_RING` tets are handled.

Removal is accepted only if the worst new tet is better than the worst old one,
and only for interior edges, so boundary triangles never change. Every new tet is
checked with the exact ``orient3d``.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.jit import kernel
from meshlab_smooth.tet.improve._core import WorkMesh, edge_ring, find_edge_tet, replace_cavity
from meshlab_smooth.tet.improve._kernels import F1, I1, I2, P2, is_sliver, signature, tet_quality
from meshlab_smooth.tet.improve.regions import keeps_cell_data

#: Largest ring (tets around the edge) the dynamic program considers.
MAX_RING = 32


@kernel(signature("float64", P2, "int64", "int64", I1, "int64", "int64", P2, I2))
def ring_triangulation(P, a, b, ring_v, n, qm, B, K):
    """Best triangulation of the ring polygon ``ring_v[:n]`` around edge (a, b).

    ``B[i, j]`` receives the best worst quality of the sub-polygon r_i..r_j and
    ``K[i, j]`` its apex; returns ``B[0, n-1]`` (-1 if no valid triangulation).
    Triangle (i, k, j), i < k < j, gives tets (r_i, r_k, r_j, b) and (r_k, r_i, r_j, a).
    """
    for i in range(n - 1):
        B[i, i + 1] = np.inf
    for length in range(2, n):
        for i in range(n - length):
            j = i + length
            best = -1.0
            bk = -1
            for k in range(i + 1, j):
                s = min(B[i, k], B[k, j])
                if s <= best:
                    continue
                q1 = tet_quality(P, ring_v[i], ring_v[k], ring_v[j], b, qm)
                if q1 <= best:
                    continue
                q2 = tet_quality(P, ring_v[k], ring_v[i], ring_v[j], a, qm)
                s = min(s, q1, q2)
                if s > best:
                    best = s
                    bk = k
            B[i, j] = best
            K[i, j] = bk
    return B[0, n - 1]


@kernel(signature("int64", I2, "int64", I2))
def triangles_from_table(K, n, tris):
    """Triangles (i, k, j) of the DP solution into ``tris`` (n - 2, 3); returns count."""
    stack = np.empty((n, 2), dtype=np.int64)
    ns = 1
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    nt = 0
    while ns > 0:
        ns -= 1
        i = stack[ns, 0]
        j = stack[ns, 1]
        if j - i < 2:
            continue
        k = K[i, j]
        tris[nt, 0] = i
        tris[nt, 1] = k
        tris[nt, 2] = j
        nt += 1
        stack[ns, 0] = i
        stack[ns, 1] = k
        ns += 1
        stack[ns, 0] = k
        stack[ns, 1] = j
        ns += 1
    return nt


@kernel(signature("int64", P2, I2, I2, I1, F1, I1, I1, I1, "int64", "int64", I1, I1, "int64", I2, "int64",
                      "int64", F1, I1, "int64", "float64", "boolean"))
def apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, n, tris, nt, qm,
                         newq, slots_out, criterion, oldmin, open_ring):
    """Replace the ring tets by the tets of triangles ``tris[:nt]`` joined to a and b.

    criterion 0: accept only if every new tet is valid and the worst new quality
    beats ``oldmin``; 1: accept if valid; 2: valid and no more slivers than before.
    ``open_ring``: (a, b) is a boundary edge with ``n`` tets and ``n + 1`` ring vertices, and the
    two faces on the closing edge (r_0, r_n) become the boundary faces (the caller has checked that
    the boundary keeps its shape, :mod:`~meshlab_smooth.tet.improve.boundary_surface`).
    Returns the number of new tets (0 if rejected, -1 if the arrays are full).
    """
    new = np.empty((2 * nt, 4), dtype=np.int64)
    worst = np.inf
    for s in range(nt):
        ri = ring_v[tris[s, 0]]
        rk = ring_v[tris[s, 1]]
        rj = ring_v[tris[s, 2]]
        new[2 * s, 0] = ri
        new[2 * s, 1] = rk
        new[2 * s, 2] = rj
        new[2 * s, 3] = b
        new[2 * s + 1, 0] = rk
        new[2 * s + 1, 1] = ri
        new[2 * s + 1, 2] = rj
        new[2 * s + 1, 3] = a
    for s in range(2 * nt):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if q <= 0.0:
            return 0
        newq[s] = q
        worst = min(worst, q)
    if criterion == 0 and not worst > oldmin:
        return 0
    if criterion == 2:
        old_s = 0
        for k in range(n):
            t = ring_t[k]
            if is_sliver(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3]):
                old_s += 1
        new_s = 0
        for s in range(2 * nt):
            if is_sliver(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3]):
                new_s += 1
        if new_s > old_s:
            return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, ring_t, n, new, 2 * nt, newq, slots_out, open_ring)
    if r == 1:
        return 2 * nt
    if r == 2:
        return -1
    return 0


@kernel
def try_edge_removal(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t0, qm, max_ring,
                     ring_v, ring_t, B, K, tris, newq, slots_out):
    """Remove interior edge (a, b) (tet t0 contains it) if that raises the worst
    quality of the ring. Returns the number of new tets, 0 if not improved or not
    removable, -1 if the arrays are full."""
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n < 3 or n > max_ring:
        return 0  # open ring (boundary edge), too long, or degenerate
    oldmin = np.inf
    for k in range(n):
        oldmin = min(oldmin, Q[ring_t[k]])
    best = ring_triangulation(P, a, b, ring_v, n, qm, B, K)
    if not best > oldmin:
        return 0
    nt = triangles_from_table(K, n, tris)
    return apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, n, tris, nt,
                                qm, newq, slots_out, 0, oldmin, False)


def removal_buffers(max_ring: int = MAX_RING):
    """Scratch arrays for :func:`try_edge_removal`."""
    return (np.empty(max_ring + 2, np.int64), np.empty(max_ring + 2, np.int64),
            np.empty((max_ring + 2, max_ring + 2)), np.zeros((max_ring + 2, max_ring + 2), np.int64),
            np.empty((max_ring, 3), np.int64), np.empty(2 * max_ring + 8), np.empty(2 * max_ring + 8, np.int64))


@kernel
def edge_removal_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, max_ring, threshold):
    """Try removing each of the six edges of every tet in ``tets`` whose quality is
    below ``threshold`` (worst edges first is the caller's order). Returns
    (removals, full) where full is True if the arrays ran out of space."""
    ring_v = np.empty(max_ring + 2, np.int64)
    ring_t = np.empty(max_ring + 2, np.int64)
    B = np.empty((max_ring + 2, max_ring + 2))
    K = np.zeros((max_ring + 2, max_ring + 2), np.int64)
    tris = np.empty((max_ring, 3), np.int64)
    newq = np.empty(2 * max_ring + 8)
    slots = np.empty(2 * max_ring + 8, np.int64)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        for e in range(6):
            if T[t, 0] < 0:
                break
            i = 0 if e < 3 else (1 if e < 5 else 2)
            j = (1, 2, 3, 2, 3, 3)[e]
            a = T[t, i]
            b = T[t, j]
            r = try_edge_removal(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t, qm, max_ring,
                                 ring_v, ring_t, B, K, tris, newq, slots)
            if r < 0:
                return done, True
            if r > 0:
                done += 1
                break
    return done, False


def remove_edge(wm, a: int, b: int, *, require_improvement: bool = True, max_ring: int = MAX_RING) -> int:
    """Remove edge (a, b) of a :class:`~meshlab_smooth.tet.improve._core.WorkMesh` in place
    with the best ring triangulation.

    Parameters
    ----------
    wm : WorkMesh
    a, b : int
        The edge's vertex ids.
    require_improvement : bool, default True
        Keep the change only if the worst quality rises; False applies the best
        valid triangulation whenever one exists.
    max_ring : int, default MAX_RING
        Largest ring handled.

    Returns
    -------
    int
        Number of new tets (2n - 4), 0 if the edge was not removed.
    """
    buf = np.empty(1024, np.int64)
    t0 = find_edge_tet(a, b, wm.T, wm.N, wm.VT, wm.MARK, wm.cnt, buf)
    if t0 < 0:
        return 0
    ring_v, ring_t, B, K, tris, newq, slots = removal_buffers(max_ring)
    wm.ensure(2 * max_ring)
    if require_improvement:
        r = try_edge_removal(*wm.arrays[:3], wm.VT, wm.Q, wm.FREE, wm.MARK, wm.cnt, a, b, t0, wm.qm,
                             max_ring, ring_v, ring_t, B, K, tris, newq, slots)
        return max(r, 0)
    n = edge_ring(a, b, t0, wm.T, wm.N, ring_v, ring_t)
    if n < 3 or n > max_ring:
        return 0
    if ring_triangulation(wm.P, a, b, ring_v, n, wm.qm, B, K) <= 0:
        return 0
    nt = triangles_from_table(K, n, tris)
    r = apply_ring_triangles(wm.P, wm.T, wm.N, wm.VT, wm.Q, wm.FREE, wm.MARK, wm.cnt, a, b, ring_t, ring_v,
                             n, tris, nt, wm.qm, newq, slots, 1, -np.inf, False)
    return max(r, 0)


@keeps_cell_data
def remove_edges(tet, *, quality: str = "combined", max_ring: int = 20, threshold: float = np.inf,
                 max_passes: int = 5):
    """Edge removal over a whole tet mesh: for every tet below ``threshold`` (worst
    first), remove the first of its interior edges whose best ring triangulation
    raises the worst quality.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified).
    quality : str, default "combined"
        Quality measure.
    max_ring : int, default 20
        Largest ring (tets around an edge) considered; at most :data:`MAX_RING`.
    threshold : float, default inf
        Only tets below this quality are visited.
    max_passes : int, default 5
        Sweeps; stops early when a sweep removes nothing.

    Returns
    -------
    (TetMesh, dict)
        The new mesh and ``{"removals", "passes"}``.
    """

    if not 3 <= max_ring <= MAX_RING:
        raise MeshInputError(f"max_ring must be in [3, {MAX_RING}], got {max_ring}")
    wm = WorkMesh(tet, quality=quality, spare=0.5)
    total, passes = wm.sweep_passes(edge_removal_sweep, threshold, max_passes, wm.qm, max_ring, threshold)
    return wm.to_tetmesh(release=True), {"removals": total, "passes": passes}

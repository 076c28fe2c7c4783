"""Tetrahedral flips by two criteria: Delaunay (exact insphere) and quality.

The flips of the thesis ("A Comparative Study of Mesh Smoothing Methods with
Flipping in 2D and 3D", sec. 2.1, after Joe, "Construction of three-dimensional
Delaunay triangulations using local transformations", 1991): 2-3 (a face shared
by two tets whose union is convex becomes an edge of three tets), 3-2 (its
inverse), 4-4 (four tets around an edge whose ring is coplanar with it), 2-2
(two coplanar boundary faces, slide mode only) and 1-4 / 4-1 (in
:mod:`~meshlab_smooth.tet.improve.node_operators`). 3-2 and 4-4 are edge
removals of rings of 3 and 4 tets (:mod:`~meshlab_smooth.tet.improve.edge_removal`).

Criteria
--------
* Delaunay: a face is flipped when the apex of one tet lies strictly inside the
  circumsphere of the other (exact ``insphere``); Lawson's queue (thesis,
  Algorithm 2, ``makeDelaunay``) then re-checks the new tets.
* quality: a flip is made when the worst quality of the new tets beats the worst
  of the old ones.

``mode`` for Delaunay flips: ``"naive"`` flips whenever the new tets are valid,
the thesis's immediate flipping that multiplied slivers (its Table 4.4:
10 -> 1933); ``"guarded"`` (default) also refuses any flip that leaves more
slivers (radius ratio > 10) than it removes, so flipping never adds slivers.
Every new tet is positive by the exact ``orient3d``; boundary faces never change
(except by the 2-2 flip in slide mode, on exactly coplanar faces).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.jit import kernel
from meshlab_smooth.tet.improve._core import (WorkMesh, check_boundary_mode, edge_ring, even_pair, neighbor_index,
                                              replace_cavity)
from meshlab_smooth.tet.improve._kernels import (
    B1,
    F1,
    I1,
    I2,
    P2,
    insphere,
    is_sliver,
    orient,
    signature,
    tet_quality,
)
from meshlab_smooth.tet.improve.edge_removal import (
    apply_ring_triangles,
    ring_triangulation,
    triangles_from_table,
)
from meshlab_smooth.tet.improve.regions import keeps_cell_data

CRIT_QUALITY = 0
CRIT_VALID = 1    # naive Delaunay
CRIT_GUARDED = 2  # Delaunay, never more slivers


@kernel
def _count_slivers(P, T, tets, n):
    c = 0
    for k in range(n):
        t = tets[k]
        if is_sliver(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3]):
            c += 1
    return c


_MESH = (P2, I2, I2, I1, F1, I1, I1, I1)  # P, T, N, VT, Q, FREE, MARK, cnt


@kernel(signature("int64", *_MESH, "int64", "int64", "int64", "int64", I1))
def try_flip23(P, T, N, VT, Q, FREE, MARK, cnt, t, i, qm, criterion, slots_out):
    """2-3 flip of the face of tet t opposite local vertex i.

    Returns 3 on success, 0 if the flip is impossible (boundary face, union not
    convex) or rejected by ``criterion``, -1 if the arrays are full.
    """
    u = N[t, i]
    if u < 0:
        return 0
    d = T[t, i]
    j = neighbor_index(N, u, t)
    e = T[u, j]
    f0 = T[t, (i + 1) % 4]
    f1, f2 = even_pair(T, t, d, f0)  # (d, f0, f1, f2) positive
    new = np.empty((3, 4), dtype=np.int64)
    new[0, 0] = d
    new[0, 1] = e
    new[0, 2] = f1
    new[0, 3] = f2
    new[1, 0] = d
    new[1, 1] = f0
    new[1, 2] = e
    new[1, 3] = f2
    new[2, 0] = d
    new[2, 1] = f0
    new[2, 2] = f1
    new[2, 3] = e
    newq = np.empty(3)
    worst = np.inf
    for s in range(3):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if q <= 0.0:
            return 0
        newq[s] = q
        worst = min(worst, q)
    old = np.empty(2, dtype=np.int64)
    old[0] = t
    old[1] = u
    if criterion == CRIT_QUALITY and not worst > min(Q[t], Q[u]):
        return 0
    if criterion == CRIT_GUARDED:
        ns = 0
        for s in range(3):
            if is_sliver(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3]):
                ns += 1
        if ns > _count_slivers(P, T, old, 2):
            return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, old, 2, new, 3, newq, slots_out, False)
    if r == 1:
        return 3
    return -1 if r == 2 else 0


@kernel(signature("int64", *_MESH, "int64", "int64", "int64", "int64", "int64", "int64", I1))
def try_ring_flip(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t0, qm, criterion, need_v, slots_out):
    """3-2 or 4-4 flip: remove edge (a, b) whose closed ring has 3 or 4 tets.

    With ``need_v`` >= 0 (Delaunay use) the 4-4 triangulation must use the
    diagonal through ``need_v``; otherwise the better of the two is taken.
    Returns the number of new tets, 0 if impossible/rejected, -1 if full.
    """
    ring_v = np.empty(6, dtype=np.int64)
    ring_t = np.empty(6, dtype=np.int64)
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n != 3 and n != 4:
        return 0
    oldmin = np.inf
    for k in range(n):
        oldmin = min(oldmin, Q[ring_t[k]])
    tris = np.empty((2, 3), dtype=np.int64)
    newq = np.empty(4)
    if n == 3:
        tris[0, 0] = 0
        tris[0, 1] = 1
        tris[0, 2] = 2
        return apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, 3, tris, 1,
                                    qm, newq, slots_out, criterion, oldmin, False)
    if need_v >= 0:
        p = -1
        for k in range(4):
            if ring_v[k] == need_v:
                p = k
        if p < 0:
            return 0
        # diagonal (p, p+2): triangles (0, 1, 2) + (0, 2, 3) if p even, else (1, 2, 3) + (0, 1, 3)
        if p % 2 == 0:
            tris[0, 0], tris[0, 1], tris[0, 2] = 0, 1, 2
            tris[1, 0], tris[1, 1], tris[1, 2] = 0, 2, 3
        else:
            tris[0, 0], tris[0, 1], tris[0, 2] = 1, 2, 3
            tris[1, 0], tris[1, 1], tris[1, 2] = 0, 1, 3
        return apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, 4, tris, 2,
                                    qm, newq, slots_out, criterion, oldmin, False)
    B = np.empty((6, 6))
    K = np.zeros((6, 6), dtype=np.int64)
    best = ring_triangulation(P, a, b, ring_v, 4, qm, B, K)
    if best <= 0.0:
        return 0
    nt = triangles_from_table(K, 4, tris)
    return apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, 4, tris, nt,
                                qm, newq, slots_out, criterion, oldmin, False)


@kernel(signature("int64", P2, I2, I2, I1, B1, F1, I1, I1, I1, "int64", "int64", "int64", "int64", "int64", I1))
def try_flip22(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, t0, qm, criterion, slots_out):
    """2-2 flip of boundary edge (a, b): its two boundary faces (a, b, r0) and
    (a, b, r2) must be exactly coplanar, its two tets share an interior vertex r1,
    and a, b must be free to slide (VF < 3). Returns 2, 0 or -1 (full)."""
    ring_v = np.empty(4, dtype=np.int64)
    ring_t = np.empty(4, dtype=np.int64)
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n != -2:
        return 0
    if VF[a] >= 3 and VF[b] >= 3:
        pass  # corners may lose an edge: the surface keeps its shape (faces coplanar)
    r0 = ring_v[0]
    r2 = ring_v[2]
    if orient(P, a, b, r0, r2) != 0:
        return 0
    oldmin = min(Q[ring_t[0]], Q[ring_t[1]])
    new = np.empty((2, 4), dtype=np.int64)
    new[0, 0], new[0, 1], new[0, 2], new[0, 3] = r0, ring_v[1], r2, b
    new[1, 0], new[1, 1], new[1, 2], new[1, 3] = ring_v[1], r0, r2, a
    newq = np.empty(2)
    for s in range(2):
        q = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if q <= 0.0:
            return 0
        newq[s] = q
    if criterion == CRIT_QUALITY and not min(newq[0], newq[1]) > oldmin:
        return 0
    if criterion != CRIT_QUALITY:
        if insphere(P, T[ring_t[0], 0], T[ring_t[0], 1], T[ring_t[0], 2], T[ring_t[0], 3], r2) <= 0:
            return 0
    if criterion == CRIT_GUARDED:
        ns = 0
        for s in range(2):
            if is_sliver(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3]):
                ns += 1
        if ns > _count_slivers(P, T, ring_t, 2):
            return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, ring_t, 2, new, 2, newq, slots_out, True)
    if r == 1:
        return 2
    return -1 if r == 2 else 0


@kernel
def delaunay_flip_queue(P, T, N, VT, VF, Q, FREE, MARK, cnt, start, nstart, qm, criterion,
                        boundary_flips, max_flips):
    """Lawson flipping from the tets ``start[:nstart]`` until every face reached is
    locally Delaunay or unflippable (thesis Algorithm 2). ``criterion`` is
    CRIT_VALID (naive) or CRIT_GUARDED. Returns (flips, full)."""
    cap = 4 * nstart + 4096
    queue = np.empty(cap, dtype=np.int64)
    nq = 0
    for k in range(nstart):
        queue[nq] = start[k]
        nq += 1
    slots = np.empty(8, dtype=np.int64)
    flips = 0
    while nq > 0 and flips < max_flips:
        nq -= 1
        t = queue[nq]
        if T[t, 0] < 0:
            continue
        for i in range(4):
            u = N[t, i]
            if u < 0:
                continue
            e = T[u, neighbor_index(N, u, t)]
            if insphere(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], e) <= 0:
                continue
            d = T[t, i]
            f0 = T[t, (i + 1) % 4]
            f1, f2 = even_pair(T, t, d, f0)
            # which 2-3 tets are positive decides the flip (Joe's cases)
            s0 = orient(P, d, e, f1, f2)  # edge f1 f2
            s1 = orient(P, d, f0, e, f2)  # edge f0 f2
            s2 = orient(P, d, f0, f1, e)  # edge f0 f1
            r = 0
            if s0 > 0 and s1 > 0 and s2 > 0:
                r = try_flip23(P, T, N, VT, Q, FREE, MARK, cnt, t, i, qm, criterion, slots)
            else:
                neg = (s0 < 0) + (s1 < 0) + (s2 < 0)
                zer = (s0 == 0) + (s1 == 0) + (s2 == 0)
                x = -1
                y = -1
                if neg == 1 and zer == 0:
                    if s0 < 0:
                        x, y = f1, f2
                    elif s1 < 0:
                        x, y = f0, f2
                    else:
                        x, y = f0, f1
                    r = try_ring_flip(P, T, N, VT, Q, FREE, MARK, cnt, x, y, t, qm, criterion, -1, slots)
                elif zer == 1 and neg == 0:
                    if s0 == 0:
                        x, y = f1, f2
                    elif s1 == 0:
                        x, y = f0, f2
                    else:
                        x, y = f0, f1
                    r = try_ring_flip(P, T, N, VT, Q, FREE, MARK, cnt, x, y, t, qm, criterion, d, slots)
                    if r == 0 and boundary_flips:
                        r = try_flip22(P, T, N, VT, VF, Q, FREE, MARK, cnt, x, y, t, qm, criterion, slots)
            if r < 0:
                return flips, True
            if r > 0:
                flips += 1
                if nq + r >= cap:
                    return flips, False
                for s in range(r):
                    queue[nq] = slots[s]
                    nq += 1
                break
    return flips, False


@kernel
def quality_flip_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold, boundary_flips):
    """For each tet below ``threshold``: try 2-3 flips of its faces, then 3-2 / 4-4
    flips of its edges (and 2-2 of its boundary edges in slide mode), keeping the
    first that raises the worst quality. Returns (flips, full)."""
    slots = np.empty(8, dtype=np.int64)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        r = 0
        for i in range(4):
            r = try_flip23(P, T, N, VT, Q, FREE, MARK, cnt, t, i, qm, CRIT_QUALITY, slots)
            if r != 0:
                break
        if r == 0:
            for e in range(6):
                ia = 0 if e < 3 else (1 if e < 5 else 2)
                ib = (1, 2, 3, 2, 3, 3)[e]
                a = T[t, ia]
                b = T[t, ib]
                r = try_ring_flip(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t, qm, CRIT_QUALITY, -1, slots)
                if r == 0 and boundary_flips:
                    r = try_flip22(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, t, qm, CRIT_QUALITY, slots)
                if r != 0:
                    break
        if r < 0:
            return done, True
        if r > 0:
            done += 1
    return done, False


def flip_work_mesh(wm, criterion: str = "delaunay", mode: str = "guarded", max_passes: int = 10,
                   threshold: float = np.inf) -> dict:
    """:func:`flip_tet_mesh` on a WorkMesh in place; returns ``{"flips", "passes"}``."""
    slide = wm.boundary == "slide"
    total = 0
    passes = 0
    for _ in range(max_passes):
        passes += 1
        for _retry in range(20):
            if criterion == "delaunay":
                crit = CRIT_VALID if mode == "naive" else CRIT_GUARDED
                start = wm.alive()
                n, full = delaunay_flip_queue(*wm.arrays, start, len(start), wm.qm, crit, slide,
                                              50 * len(start) + 1000)
            else:
                n, full = quality_flip_sweep(*wm.arrays, wm.bad_sorted(threshold), wm.qm, threshold, slide)
            total += n
            if not full:
                break
            wm.ensure(max(len(wm.T) // 2, 1024))
        if n == 0 or criterion == "delaunay":
            break
    return {"flips": total, "passes": passes}


@keeps_cell_data
def flip_tet_mesh(tet, criterion: str = "delaunay", *, mode: str = "guarded", boundary: str = "frozen",
                  quality: str = "combined", max_passes: int = 10, threshold: float = np.inf,
                  feature_angle: float = 30.0):
    """Flip a tet mesh by the Delaunay or the quality criterion.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified).
    criterion : {"delaunay", "quality"}, default "delaunay"
        Lawson flipping to local Delaunayhood (exact insphere), or 2-3 / 3-2 / 4-4
        (and 2-2) flips that raise the worst quality of the tets they replace.
    mode : {"guarded", "naive"}, default "guarded"
        Delaunay only: "naive" flips whenever the new tets are valid (thesis);
        "guarded" never leaves more slivers (radius ratio > 10) than it removes.
    boundary : {"frozen", "slide"}, default "frozen"
        "slide" allows 2-2 flips of exactly coplanar boundary faces.
    quality : str, default "combined"
        Measure of the quality criterion.
    max_passes : int, default 10
        Sweeps of the quality criterion (the Delaunay queue runs to completion).
    threshold : float, default inf
        Quality criterion: only tets below this are visited.
    feature_angle : float, default 30.0
        Feature angle (degrees) of ``boundary="slide"``.

    Returns
    -------
    (TetMesh, dict)
    """

    if criterion not in ("delaunay", "quality"):
        raise MeshInputError(f"criterion must be 'delaunay' or 'quality', got {criterion!r}")
    if mode not in ("guarded", "naive"):
        raise MeshInputError(f"mode must be 'guarded' or 'naive', got {mode!r}")
    check_boundary_mode(boundary, "flip_tet_mesh")
    wm = WorkMesh(tet, quality=quality, boundary=boundary, feature_angle=feature_angle, spare=0.3)
    stats = flip_work_mesh(wm, criterion, mode, max_passes, threshold)
    return wm.to_tetmesh(release=True), stats

"""Recovery of constrained segments in a 2D Delaunay triangulation by flips.

For every segment (a, b) that is not yet an edge, the edges it crosses are
collected by walking from a to b; they are then flipped in FIFO order, a
crossing edge whose quadrilateral is not strictly convex being put back at the
end of the queue, until none crosses (S. W. Sloan, "A fast algorithm for
generating constrained Delaunay triangulations", Computers & Structures 47(3),
1993). A vertex lying exactly on a segment splits it into two sub-segments
(exact orient2d). Afterwards every unconstrained edge that is not locally
Delaunay is flipped (Lawson) so that the result is the constrained Delaunay
triangulation. The thesis recovers boundary edges "using only flips" the same
way (Ch. 3, Tessellation2D).

Segments that cross each other raise GeometryError.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.hashset import hash_add, hash_has
from meshlab_smooth.jit import kernel

from ..errors import GeometryError
from ..surface.topology import local_index
from .core2d import DEAD, GHOST, ghost_slot, incircle_tri, orient_pts
from .flips2d import flip22_2d, slot_towards

_OK = 0
_CROSS = 1  # the segment crosses a constrained edge


@kernel
def _hkey(u, v, n):
    if u > v:
        u, v = v, u
    return np.int64(u) * (n + 1) + v


@kernel
def _find_edge(tri, nbr, vt, u, v):
    """(t, i): a triangle t and slot i with the edge opposite i equal to {u, v};
    (-1, -1) if u-v is not an edge. Rotates around u from vt[u]."""
    t0 = vt[u]
    t = t0
    while True:
        k = local_index(tri, t, u)
        x = tri[t, (k + 1) % 3]
        y = tri[t, (k + 2) % 3]
        if x == v:
            return t, (k + 2) % 3
        if y == v:
            return t, (k + 1) % 3
        t = nbr[t, (k + 1) % 3]  # next triangle counterclockwise around u
        if t == t0:
            return -1, -1


@kernel
def _set_vt(tri, vt, t):
    for k in range(3):
        if tri[t, k] >= 0:
            vt[tri[t, k]] = t


@kernel
def _between(pts, a, b, x):
    """x (collinear with a, b) lies strictly between them."""
    d = 0.0
    for c in range(2):
        d += (pts[x, c] - pts[a, c]) * (pts[b, c] - pts[a, c])
    e = 0.0
    for c in range(2):
        e += (pts[x, c] - pts[b, c]) * (pts[a, c] - pts[b, c])
    return d > 0.0 and e > 0.0


@kernel
def _crossings(pts, tri, nbr, vt, cons, a, b, cu, cv):
    """Walk from a towards b. Returns (status, ncross, stop): the edges crossed
    are (cu[k], cv[k]); ``stop`` is b, or a vertex lying on the open segment
    (the caller then handles (a, stop) and (stop, b) separately)."""
    n = pts.shape[0]
    t0 = vt[a]
    t = t0
    found = -1
    while True:
        k = local_index(tri, t, a)
        x = tri[t, (k + 1) % 3]
        y = tri[t, (k + 2) % 3]
        if x != GHOST and y != GHOST:
            if x == b or y == b:
                return _OK, 0, b
            ox = orient_pts(pts, a, b, x)
            oy = orient_pts(pts, a, b, y)
            if ox == 0 and _between(pts, a, b, x):
                return _OK, 0, x
            if oy == 0 and _between(pts, a, b, y):
                return _OK, 0, y
            if ox < 0 and oy > 0:
                found = t
                break
        t = nbr[t, (k + 1) % 3]
        if t == t0:
            break
    if found < 0:
        return _CROSS, 0, b  # cannot happen for a segment inside the hull
    nc = 0
    t = found
    k = local_index(tri, t, a)
    x = tri[t, (k + 1) % 3]
    y = tri[t, (k + 2) % 3]
    while True:
        if hash_has(cons, _hkey(x, y, n)):
            return _CROSS, nc, b
        cu[nc] = x
        cv[nc] = y
        nc += 1
        # step across (x, y)
        s = -1
        for i in range(3):
            if tri[t, i] != x and tri[t, i] != y:
                s = nbr[t, i]
                break
        z = -1
        for i in range(3):
            if tri[s, i] != x and tri[s, i] != y:
                z = tri[s, i]
        t = s
        if z == b:
            return _OK, nc, b
        oz = orient_pts(pts, a, b, z)
        if oz == 0:
            return _OK, nc, z
        if oz < 0:
            x = z
        else:
            y = z


@kernel
def _insert_segment(pts, tri, nbr, vt, cons, a, b, cu, cv, queue, newedges, counters):
    """Make (a, b) an edge (no vertex on its interior). Returns a status."""
    n = pts.shape[0]
    st, nc, stop = _crossings(pts, tri, nbr, vt, cons, a, b, cu, cv)
    if st != _OK:
        return st
    # FIFO ring buffer of crossing edges
    cap = queue.shape[0]
    head = 0
    size = 0
    for k in range(nc):
        queue[(head + size) % cap, 0] = cu[k]
        queue[(head + size) % cap, 1] = cv[k]
        size += 1
    while size > 0:
        u = queue[head, 0]
        v = queue[head, 1]
        head = (head + 1) % cap
        size -= 1
        t, i = _find_edge(tri, nbr, vt, u, v)
        s = nbr[t, i]
        j = slot_towards(nbr, s, t)
        p = tri[t, i]
        q = tri[s, j]
        ea = tri[t, (i + 1) % 3]
        eb = tri[t, (i + 2) % 3]
        convex = (
            p != GHOST and q != GHOST
            and orient_pts(pts, p, ea, q) > 0 and orient_pts(pts, p, q, eb) > 0
        )
        if not convex:
            queue[(head + size) % cap, 0] = u
            queue[(head + size) % cap, 1] = v
            size += 1
            continue
        s2 = flip22_2d(tri, nbr, t, i)
        counters[0] += 1
        _set_vt(tri, vt, t)
        _set_vt(tri, vt, s2)
        if p == a or p == b or q == a or q == b:
            crosses = False
        else:
            crosses = orient_pts(pts, a, b, p) * orient_pts(pts, a, b, q) < 0
        if crosses:
            queue[(head + size) % cap, 0] = p
            queue[(head + size) % cap, 1] = q
            size += 1
        else:
            m = counters[1]
            if m < newedges.shape[0]:
                newedges[m, 0] = p
                newedges[m, 1] = q
                counters[1] = m + 1
    hash_add(cons, _hkey(a, b, n))
    return _OK


@kernel
def _restore_delaunay(pts, rank, tri, nbr, vt, cons, nrows, counters):
    """Lawson flips of every unconstrained, non-locally-Delaunay interior edge."""
    n = pts.shape[0]
    stack = np.empty((3 * nrows + 16, 2), dtype=np.int64)
    ns = 0
    for t in range(nrows):
        if tri[t, 0] == DEAD or ghost_slot(tri, t) >= 0:
            continue
        for i in range(3):
            u = tri[t, (i + 1) % 3]
            v = tri[t, (i + 2) % 3]
            if u < v:
                stack[ns, 0] = u
                stack[ns, 1] = v
                ns += 1
    while ns > 0:
        ns -= 1
        u = stack[ns, 0]
        v = stack[ns, 1]
        if hash_has(cons, _hkey(u, v, n)):
            continue
        t, i = _find_edge(tri, nbr, vt, u, v)
        if t < 0 or ghost_slot(tri, t) >= 0:
            continue
        s = nbr[t, i]
        if ghost_slot(tri, s) >= 0:
            continue
        j = slot_towards(nbr, s, t)
        q = tri[s, j]
        if incircle_tri(pts, rank, tri, t, q) <= 0:
            continue
        p = tri[t, i]
        ea = tri[t, (i + 1) % 3]
        eb = tri[t, (i + 2) % 3]
        if orient_pts(pts, p, ea, q) <= 0 or orient_pts(pts, p, q, eb) <= 0:
            continue
        s2 = flip22_2d(tri, nbr, t, i)
        counters[0] += 1
        _set_vt(tri, vt, t)
        _set_vt(tri, vt, s2)
        if ns + 4 > stack.shape[0]:
            grown = np.empty((2 * stack.shape[0], 2), dtype=np.int64)
            grown[:ns] = stack[:ns]
            stack = grown
        # the four outer edges of the new pair (p, ea, q), (p, q, eb)
        stack[ns, 0] = ea
        stack[ns, 1] = q
        stack[ns + 1, 0] = q
        stack[ns + 1, 1] = eb
        stack[ns + 2, 0] = p
        stack[ns + 2, 1] = ea
        stack[ns + 3, 0] = eb
        stack[ns + 3, 1] = p
        ns += 4


@kernel
def _recover_all(pts, rank, tri, nbr, nrows, seg):
    """Recover every segment of ``seg`` (internal ids); returns
    (status, index of the failing segment, constrained edges (k, 2), flips)."""
    n = pts.shape[0]
    vt = np.full(n, -1, dtype=np.int64)
    for t in range(nrows):
        if tri[t, 0] != DEAD:
            _set_vt(tri, vt, t)
    size = 16
    while size < 4 * (seg.shape[0] + n // 4 + 4):
        size *= 2
    cons = np.full(size, -1, dtype=np.int64)
    cu = np.empty(nrows + 4, dtype=np.int64)
    cv = np.empty(nrows + 4, dtype=np.int64)
    queue = np.empty((nrows + 4, 2), dtype=np.int64)
    newedges = np.empty((0, 2), dtype=np.int64)
    counters = np.zeros(2, dtype=np.int64)
    out = np.empty((2 * seg.shape[0] + n, 2), dtype=np.int64)
    nout = 0
    work = np.empty((seg.shape[0] + n, 2), dtype=np.int64)
    for s in range(seg.shape[0]):
        nw = 1
        work[0, 0] = seg[s, 0]
        work[0, 1] = seg[s, 1]
        while nw > 0:
            nw -= 1
            a = work[nw, 0]
            b = work[nw, 1]
            st, nc, stop = _crossings(pts, tri, nbr, vt, cons, a, b, cu, cv)
            if st != _OK:
                return st, s, out[:nout], counters[0]
            if stop != b:
                # a vertex lies on the segment: split there
                work[nw, 0] = stop
                work[nw, 1] = b
                work[nw + 1, 0] = a
                work[nw + 1, 1] = stop
                nw += 2
                continue
            st = _insert_segment(pts, tri, nbr, vt, cons, a, b, cu, cv, queue, newedges, counters)
            if st != _OK:
                return st, s, out[:nout], counters[0]
            out[nout, 0] = a
            out[nout, 1] = b
            nout += 1
    _restore_delaunay(pts, rank, tri, nbr, vt, cons, nrows, counters)
    return _OK, -1, out[:nout], counters[0]


def recover_segments(pts, rank, tri, nbr, nrows, segments, raw, ids, skipped, dup_of):
    """Validate input ``segments`` (indices into the input points), map them to
    internal vertex ids and recover them in place. Returns (edges, flips) with
    edges as internal ids (unique, each sorted)."""
    seg = np.asarray(segments)
    if seg.size == 0:
        return np.empty((0, 2), dtype=np.int64), 0
    if seg.ndim != 2 or seg.shape[1] != 2:
        raise GeometryError(f"delaunay_2d: segments must have shape (s, 2), got {seg.shape}")
    if not np.issubdtype(seg.dtype, np.integer):
        if np.issubdtype(seg.dtype, np.floating) and np.all(np.isfinite(seg)) and np.all(seg == np.round(seg)):
            seg = seg.astype(np.int64)
        else:
            raise GeometryError("delaunay_2d: segments must hold integer point indices")
    seg = seg.astype(np.int64)
    npts = len(raw)
    bad = (seg < 0) | (seg >= npts)
    if bad.any():
        k = int(np.nonzero(bad.any(axis=1))[0][0])
        raise GeometryError(
            f"delaunay_2d: segment {k} = {seg[k].tolist()} refers to a point outside 0..{npts - 1}"
        )
    # map skipped points to the point they duplicate, then to internal ids
    to_kept = np.arange(npts)
    to_kept[skipped] = dup_of
    internal = np.full(npts, -1, dtype=np.int64)
    internal[ids] = np.arange(len(ids))
    mapped = internal[to_kept[seg]]
    same = mapped[:, 0] == mapped[:, 1]
    if same.any():
        k = int(np.nonzero(same)[0][0])
        raise GeometryError(
            f"delaunay_2d: segment {k} = {seg[k].tolist()} has coincident end points "
            f"(equal or duplicates within the tolerance)"
        )
    st, k, edges, flips = _recover_all(pts, rank, tri, nbr, nrows, np.ascontiguousarray(mapped))
    if st != _OK:
        raise GeometryError(
            f"delaunay_2d: segment {k} = {seg[k].tolist()} crosses another segment "
            f"(constrained segments may only meet at their end points)"
        )
    return edges, flips

"""The reverse distance check: does a change of the surface leave input behind?

The distance check of new triangles (:func:`meshlab_smooth.surface.projection.face_distance_nb`)
measures the input *under* them, both ways. At a fold of the input, an input part that was near
the triangles a change removes (a flip's old pair, a moved vertex's old star) can lie beside the
new ones or bridge over them, over faces the change did not touch, and no check measures it again:
the flips alone on folded, scan-like input left it 2.6x the bound away
(``benchmarks/bench_folded_distance.py``). :func:`input_left_behind_nb` measures it: every point
of the input near the old triangles must be near the new ones (or the unchanged ones around them).

It is exact where it can be: a piece of an input face is certified by convexity (the distance to
one triangle, to a tetrahedron, is convex, so corners within reach certify the whole piece), passed
over when it is apart from the old triangles (a separating direction), and split in four where
neither decides; the hulls of a flip's quad and of two new triangles sharing an edge certify input
that straddles their diagonal (:func:`pair_hull_depth_nb`).
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.hashset import first_time, hash_slot
from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.surface.projection import closest_point_triangle
from meshlab_smooth.surface.vectors import segment_toward_line, sub


#: most input faces one reverse check (:func:`input_left_behind_nb`) visits
LEFT_BEHIND_CAPACITY = 256
#: subdivision levels of an input face in a reverse check (:func:`_piece_left_behind`): a piece is
#: certified when its corners are within reach of one triangle (the distance to one triangle is
#: convex, so the whole piece is), split in four otherwise; at this level only its corners count
LEFT_BEHIND_LEVELS = 4


#: what :func:`_piece_verdict` finds of a piece of input
_PIECE_FINE, _PIECE_LEFT_BEHIND, _PIECE_SPLIT = 0, 1, 2


#: the bit of an old-side mask that stands for the hull (:func:`input_left_behind_nb`)
_HULL_BIT = np.int64(1) << 62


@kernel
def _bounding_balls(T, n):  # pragma: no cover - compiled
    """(n, 4) a ball around each of triangles ``T[:n]`` ((k, 3, 3) corners): centroid and radius."""
    B = np.empty((n, 4))
    for k in range(n):
        r2 = 0.0
        for x in range(3):
            B[k, x] = (T[k, 0, x] + T[k, 1, x] + T[k, 2, x]) / 3.0
        for j in range(3):
            e2 = 0.0
            for x in range(3):
                e2 += (T[k, j, x] - B[k, x]) ** 2
            r2 = max(r2, e2)
        B[k, 3] = math.sqrt(r2)
    return B


@kernel
def _near_masks(px, py, pz, T, B, n, lim2, reach):  # pragma: no cover - compiled
    """``(d, mask)``: the distance of ``p`` to the nearest of triangles ``T[:n]`` ((k, 3, 3) corners, n <= 63,
    bounding balls ``B``) and the bit mask of those within ``sqrt(lim2)`` (<= ``reach``). A triangle whose
    ball is farther than ``reach`` is not measured: ``d`` is exact when within ``reach``, a lower bound
    otherwise."""
    best = np.inf
    mask = 0
    for k in range(n):
        c = math.sqrt((px - B[k, 0]) ** 2 + (py - B[k, 1]) ** 2 + (pz - B[k, 2]) ** 2) - B[k, 3]
        if c > reach:
            best = min(best, c * c)
            continue
        _, _, _, d2 = closest_point_triangle(px, py, pz, T[k], 0, 1, 2)
        best = min(best, d2)
        if d2 <= lim2:
            mask |= 1 << k
    return math.sqrt(best), mask


@kernel
def _in_tetrahedron(px, py, pz, H):  # pragma: no cover - compiled
    """True if ``p`` is inside (or on) tetrahedron ``H`` ((4, 3) corners, either orientation). Floating
    point: a point misjudged is within rounding of a face, where the face's distance says the same."""
    for k in range(4):
        # the face opposite corner k, and the side of it corner k and p are on
        i0, i1, i2 = (k + 1) % 4, (k + 2) % 4, (k + 3) % 4
        ux, uy, uz = H[i1, 0] - H[i0, 0], H[i1, 1] - H[i0, 1], H[i1, 2] - H[i0, 2]
        vx, vy, vz = H[i2, 0] - H[i0, 0], H[i2, 1] - H[i0, 1], H[i2, 2] - H[i0, 2]
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        side_k = nx * (H[k, 0] - H[i0, 0]) + ny * (H[k, 1] - H[i0, 1]) + nz * (H[k, 2] - H[i0, 2])
        side_p = nx * (px - H[i0, 0]) + ny * (py - H[i0, 1]) + nz * (pz - H[i0, 2])
        if side_k == 0.0 or side_k * side_p < 0.0:
            return False
    return True


@kernel
def _near_tetrahedron(px, py, pz, H, reach2):  # pragma: no cover - compiled
    """True if ``p`` is within ``sqrt(reach2)`` of tetrahedron ``H`` ((4, 3) corners): inside it or that
    near one of its faces."""
    if _in_tetrahedron(px, py, pz, H):
        return True
    for f in range(4):
        if closest_point_triangle(px, py, pz, H, f, (f + 1) % 4, (f + 2) % 4)[3] <= reach2:
            return True
    return False


@kernel
def _within_tetrahedron(T, H, reach):  # pragma: no cover - compiled
    """True if the corners of triangle ``T`` are within ``reach`` of tetrahedron ``H`` ((4, 3) corners)."""
    for k in range(3):
        if not _near_tetrahedron(T[k, 0], T[k, 1], T[k, 2], H, reach * reach):
            return False
    return True


@kernel
def _gap_along(A, B, nx, ny, nz):  # pragma: no cover - compiled
    """How far apart triangles ``A`` and ``B`` ((3, 3) corners each) are along direction ``n`` (not unit:
    the gap is scaled by its length); <= 0 if their projections overlap."""
    a_lo, a_hi, b_lo, b_hi = np.inf, -np.inf, np.inf, -np.inf
    for j in range(3):
        pa = A[j, 0] * nx + A[j, 1] * ny + A[j, 2] * nz
        pb = B[j, 0] * nx + B[j, 1] * ny + B[j, 2] * nz
        a_lo, a_hi = min(a_lo, pa), max(a_hi, pa)
        b_lo, b_hi = min(b_lo, pb), max(b_hi, pb)
    return max(b_lo - a_hi, a_lo - b_hi)


@kernel
def _triangles_apart(A, B, limit):  # pragma: no cover - compiled
    """True if triangles ``A`` and ``B`` are farther apart than ``limit``, shown by a separating direction:
    the normal of either, or the in-plane normal of one of their edges (a lower bound of their
    distance; False does not mean they are near)."""
    for t in range(2):
        T = A if t == 0 else B
        ux, uy, uz = T[1, 0] - T[0, 0], T[1, 1] - T[0, 1], T[1, 2] - T[0, 2]
        vx, vy, vz = T[2, 0] - T[0, 0], T[2, 1] - T[0, 1], T[2, 2] - T[0, 2]
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn == 0.0:
            continue
        if _gap_along(A, B, nx, ny, nz) > limit * nn:
            return True
        for j in range(3):
            ex, ey, ez = T[(j + 1) % 3, 0] - T[j, 0], T[(j + 1) % 3, 1] - T[j, 1], T[(j + 1) % 3, 2] - T[j, 2]
            # n x e: in the triangle's plane, across edge j
            mx, my, mz = ny * ez - nz * ey, nz * ex - nx * ez, nx * ey - ny * ex
            mm = math.sqrt(mx * mx + my * my + mz * mz)
            if mm > 0.0 and _gap_along(A, B, mx, my, mz) > limit * mm:
                return True
    return False


@kernel
def _has_corner(T, P, i):  # pragma: no cover - compiled
    """True if corner ``i`` of ``P`` is a corner of triangle ``T`` (equal coordinate for coordinate)."""
    for j in range(3):
        if T[j, 0] == P[i, 0] and T[j, 1] == P[i, 1] and T[j, 2] == P[i, 2]:
            return True
    return False


@kernel
def _shared_edge(A, B):  # pragma: no cover - compiled
    """``(i, j)``: the corner of triangle ``A`` and the corner of ``B`` off the edge they share (corners
    equal coordinate for coordinate), or ``(-1, -1)`` if they do not share exactly one edge."""
    off_a, off_b = -1, -1
    shared = 0
    for i in range(3):
        if _has_corner(B, A, i):
            shared += 1
        else:
            off_a = i
        if not _has_corner(A, B, i):
            off_b = i
    if shared != 2 or off_b < 0:
        return -1, -1
    return off_a, off_b


@kernel
def pair_hull_depth_nb(A, B, i, j):  # pragma: no cover - compiled
    """How far a point of the hull of triangles ``A`` and ``B`` ((3, 3) corners), which share an edge, can
    be from them (an upper bound); ``i``, ``j``: the corners of ``A`` and ``B`` off the shared edge.

    The hull, the tetrahedron of the four corners, is spanned by segments from the shared edge (in both
    triangles) to the segment rs between the off corners, so by convexity each of its points is no
    farther from the triangle nearer its end on rs than that end is. Along rs the distance to ``A`` is
    convex and 0 at r, that to ``B`` convex and 0 at s: for any point z of rs the larger of z's two
    distances bounds the nearer one all along. z: the point of rs nearest the line of the shared edge
    (0 away for a flat convex pair). A flip of the quad's other diagonal turns the pair the hull's other
    two faces bound into this one: every point of the old pair is within this depth of the new pair.
    """
    p0, p1 = (i + 1) % 3, (i + 2) % 3
    u = (B[j, 0] - A[i, 0], B[j, 1] - A[i, 1], B[j, 2] - A[i, 2])  # from r to s
    t, _ = segment_toward_line(u, sub(A, p1, p0), sub(A, i, p0))
    zx, zy, zz = A[i, 0] + t * u[0], A[i, 1] + t * u[1], A[i, 2] + t * u[2]
    return math.sqrt(max(closest_point_triangle(zx, zy, zz, A, 0, 1, 2)[3],
                         closest_point_triangle(zx, zy, zz, B, 0, 1, 2)[3]))


@kernel
def _pair_certifies(T, A, B, i, j, limit):  # pragma: no cover - compiled
    """True if every point of triangle ``T`` is within ``limit`` of triangles ``A`` or ``B``, which share an
    edge (``i``, ``j``: their corners off it): ``T``'s corners within ``limit - depth`` of the pair's hull
    (:func:`pair_hull_depth_nb`; the distance to a tetrahedron is convex)."""
    inner = limit - pair_hull_depth_nb(A, B, i, j)
    if inner <= 0.0:
        return False
    p0, p1 = (i + 1) % 3, (i + 2) % 3
    H = np.empty((4, 3))
    H[0], H[1], H[2], H[3] = A[p0], A[p1], A[i], B[j]
    return _within_tetrahedron(T, H, inner)


@kernel
def _near_one_pair(T, K, new, limit):  # pragma: no cover - compiled
    """True if two new triangles sharing an edge, each corner of input triangle ``T`` within ``limit`` of
    one of them (new-side masks in ``K[:, 1]``), certify all of ``T`` (:func:`_pair_certifies`)."""
    m0 = K[0, 1]
    for a in range(63):
        if not (m0 >> a) & 1:
            continue
        # b must be near every corner that a is not near
        cand = -1
        for j in range(1, 3):
            if not (K[j, 1] >> a) & 1:
                cand &= K[j, 1]
        if cand == -1:
            return False  # a alone is near every corner: the common-mask test would have passed
        for b in range(63):
            if b == a or not (cand >> b) & 1:
                continue
            i, j = _shared_edge(new[a], new[b])
            if i >= 0 and _pair_certifies(T, new[a], new[b], i, j, limit):
                return True
    return False


@kernel
def _point_reach(px, py, pz, old, old_b, n_old, hull, limit, shift, dist, masks, k):  # pragma: no cover
    """Row ``k`` of ``dist`` and ``masks`` for point ``p`` (:func:`input_left_behind_nb`): its distance to the
    old triangles and the mask of those within ``limit - shift`` of it (every point of them is within
    ``shift`` of the new ones), with :data:`_HULL_BIT` if ``hull`` has 4 rows and ``p`` is within
    ``limit - shift`` of that tetrahedron; the new side is not measured yet (inf, mask -1: see
    :func:`_new_reach`)."""
    inner = limit - shift
    # shift >= limit: nothing certifies (-1: not even the points on the old triangles)
    inner2 = inner * inner if inner > 0.0 else -1.0
    dist[k, 0], masks[k, 0] = _near_masks(px, py, pz, old, old_b, n_old, inner2, limit)
    dist[k, 1], masks[k, 1] = np.inf, -1
    if hull.shape[0] == 4 and inner > 0.0 and (masks[k, 0] != 0 or _near_tetrahedron(px, py, pz, hull, inner2)):
        masks[k, 0] |= _HULL_BIT


@kernel
def _new_reach(px, py, pz, new, new_b, n_new, limit, dist, masks, k):  # pragma: no cover - compiled
    """Measure the new side of row ``k`` (:func:`_point_reach`) if it is not yet: the distance of ``p`` to
    the new triangles and the mask of those within ``limit``."""
    if masks[k, 1] == -1:
        dist[k, 1], masks[k, 1] = _near_masks(px, py, pz, new, new_b, n_new, limit * limit, limit)


@kernel
def _piece_verdict(T, D, K, old, n_old, new, new_b, n_new, limit):  # pragma: no cover - compiled
    """Is input triangle ``T`` ((3, 3); ``D``, ``K``: its corners' rows of :func:`_point_reach`, the new side
    measured here if it is needed) fine, left behind (a corner within ``limit`` of the old triangles and
    farther from the new ones), or to be split?

    Fine: its corners are within ``limit - shift`` of one old triangle or within ``limit`` of one new
    triangle (the distance to one triangle is convex over the piece), a corner's distance to the new
    triangles plus the piece's size is within ``limit``, or no point of it is within ``limit`` of the old
    ones (a corner's distance minus its size). The new triangles (the longer list) are measured only
    when the old ones do not decide.
    """
    if K[0, 0] & K[1, 0] & K[2, 0] != 0:
        return _PIECE_FINE
    diam2 = 0.0
    for j in range(3):
        e2 = 0.0
        for x in range(3):
            e2 += (T[j, x] - T[(j + 1) % 3, x]) ** 2
        diam2 = max(diam2, e2)
    diam = math.sqrt(diam2)
    d_old = min(D[0, 0], D[1, 0], D[2, 0])
    if d_old - diam > limit:
        return _PIECE_FINE
    if d_old > limit:
        # no corner near the old triangles: is all of the piece apart from them?
        apart = True
        for k in range(n_old):
            if not _triangles_apart(T, old[k], limit):
                apart = False
                break
        if apart:
            return _PIECE_FINE
    mn = -1
    d_new = np.inf
    for j in range(3):
        _new_reach(T[j, 0], T[j, 1], T[j, 2], new, new_b, n_new, limit, D, K, j)
        if D[j, 0] <= limit and K[j, 0] == 0 and K[j, 1] == 0:
            return _PIECE_LEFT_BEHIND
        mn &= K[j, 1]
        d_new = min(d_new, D[j, 1])
    if mn != 0 or d_new + diam <= limit:
        return _PIECE_FINE
    if K[0, 1] != 0 and K[1, 1] != 0 and K[2, 1] != 0 and _near_one_pair(T, K, new, limit):
        return _PIECE_FINE
    return _PIECE_SPLIT


@kernel
def _piece_left_behind(P, D, K, old, old_b, n_old, hull, new, new_b, n_new, limit, shift):  # pragma: no cover
    """True if a point of the input triangle ``P`` ((3, 3); ``D``, ``K``: its corners' rows of
    :func:`_point_reach`) within ``limit`` of the old triangles is farther than ``limit`` from the new
    ones: :func:`_piece_verdict` of the pieces of ``P`` split in four (three corner pieces and the middle
    one) until they are decided, down to :data:`LEFT_BEHIND_LEVELS`, where their corners alone count."""
    cap = 3 * LEFT_BEHIND_LEVELS + 4
    stack = np.empty((cap, 3, 3))
    dist = np.empty((cap, 3, 2))
    masks = np.empty((cap, 3, 2), np.int64)
    level = np.empty(cap, np.int64)
    stack[0] = P
    dist[0] = D
    masks[0] = K
    level[0] = 0
    top = 1
    M = np.empty((3, 3))
    MD = np.empty((3, 2))
    MK = np.empty((3, 2), np.int64)
    C = np.empty((3, 3))
    CD = np.empty((3, 2))
    CK = np.empty((3, 2), np.int64)
    while top > 0:
        top -= 1
        verdict = _piece_verdict(stack[top], dist[top], masks[top], old, n_old, new, new_b, n_new, limit)
        if verdict == _PIECE_LEFT_BEHIND:
            return True
        if verdict == _PIECE_FINE or level[top] >= LEFT_BEHIND_LEVELS:
            continue
        for j in range(3):
            for x in range(3):
                M[j, x] = 0.5 * (stack[top, j, x] + stack[top, (j + 1) % 3, x])
            _point_reach(M[j, 0], M[j, 1], M[j, 2], old, old_b, n_old, hull, limit, shift, MD, MK, j)
        C[:] = stack[top]
        CD[:] = dist[top]
        CK[:] = masks[top]
        lv = level[top] + 1
        for piece in range(4):
            for j in range(3):
                # corner j of this piece: a corner of the parent (m = -1) or midpoint m
                m = j if piece == 3 else (piece if j == 1 else ((piece + 2) % 3 if j == 2 else -1))
                if m < 0:
                    stack[top, j] = C[piece]
                    dist[top, j] = CD[piece]
                    masks[top, j] = CK[piece]
                else:
                    stack[top, j] = M[m]
                    dist[top, j] = MD[m]
                    masks[top, j] = MK[m]
            level[top] = lv
            top += 1
    return False


@kernel
def input_left_behind_nb(old, n_old, hull, new, n_new, shift, starts, V0, F0, vptr, vidx, limit):  # pragma: no cover
    """True if replacing triangles ``old[:n_old]`` by ``new[:n_new]`` ((k, 3, 3) corner coordinates)
    leaves input behind: a point of the input within ``limit`` of an old triangle and farther than
    ``limit`` from every new one.

    The check of the new triangles (:func:`face_distance_nb`) measures the input *under* them; at a
    fold of the input, an input part that was near the old triangles can lie beside the new ones,
    or bridge over them, and no check measures it again. ``shift``: an upper bound of the distance
    of the old triangles' points to the new ones (a moved corner's displacement), so that input
    within ``limit - shift`` of one old triangle is certified at once; ``hull`` ((4, 3), or (0, 3) for
    none): a tetrahedron whose every point is within ``shift`` of the new triangles too (a flip's quad,
    :func:`pair_hull_depth_nb`), certifying the input within ``limit - shift`` of it. ``new`` may hold unchanged
    triangles around the patch after the added ones (what input near the patch's rim is near; 63
    triangles in all at most, the bit masks' width, more are left out: a stricter check).
    Visited: the input faces ``starts`` (-1: none), grown over the faces around their corners within
    ``limit`` of the old triangles, each decided by :func:`_piece_verdict` or split by
    :func:`_piece_left_behind`; more than :data:`LEFT_BEHIND_CAPACITY` of them refuse the change (a
    check that cannot see all the input near the patch cannot vouch for it).
    """
    n_old = min(n_old, 62)  # bit 62: the hull
    n_new = min(n_new, 63)
    old_b = _bounding_balls(old, n_old)
    new_b = _bounding_balls(new, n_new)
    queue = np.empty(LEFT_BEHIND_CAPACITY, np.int64)
    seen = np.full(2 * LEFT_BEHIND_CAPACITY, -1, np.int64)
    # the input vertices met, by hash slot, and their :func:`_point_reach`, measured once
    vkeys = np.full(4 * LEFT_BEHIND_CAPACITY, -1, np.int64)
    vdist = np.empty((vkeys.shape[0], 2))
    vmasks = np.empty((vkeys.shape[0], 2), np.int64)
    nvk = 0
    nq = 0
    ns = 0
    for s in range(starts.shape[0]):
        g = starts[s]
        if g < 0:
            continue
        fresh, ns = first_time(g, seen, ns)
        if fresh and nq < LEFT_BEHIND_CAPACITY:
            queue[nq] = g
            nq += 1
    P = np.empty((3, 3))
    D = np.empty((3, 2))
    K = np.empty((3, 2), np.int64)
    slots = np.empty(3, np.int64)
    r = 0
    while r < nq:
        g = queue[r]
        r += 1
        for j in range(3):
            q = F0[g, j]
            for x in range(3):
                P[j, x] = V0[q, x]
            h = hash_slot(vkeys, q)
            slots[j] = h
            if vkeys[h] != q:
                if 2 * nvk >= vkeys.shape[0]:
                    return True  # as below
                vkeys[h] = q
                nvk += 1
                _point_reach(V0[q, 0], V0[q, 1], V0[q, 2], old, old_b, n_old, hull, limit, shift, vdist,
                             vmasks, h)
                if vdist[h, 0] <= limit:
                    for t in range(vptr[q], vptr[q + 1]):
                        fresh, ns = first_time(vidx[t], seen, ns)
                        if fresh:
                            if nq >= LEFT_BEHIND_CAPACITY:
                                return True  # more input near the patch than a check can see: refuse
                            queue[nq] = vidx[t]
                            nq += 1
            D[j] = vdist[h]
            K[j] = vmasks[h]
        verdict = _piece_verdict(P, D, K, old, n_old, new, new_b, n_new, limit)
        for j in range(3):
            vdist[slots[j]] = D[j]  # the new side, if it was measured
            vmasks[slots[j]] = K[j]
        if verdict == _PIECE_LEFT_BEHIND:
            return True
        if verdict == _PIECE_SPLIT and _piece_left_behind(P, D, K, old, old_b, n_old, hull, new, new_b, n_new,
                                                             limit, shift):
            return True
    return False


#: no hull (:func:`input_left_behind_nb`): built once (numba freezes it as a constant)
_NO_HULL = np.zeros((0, 3))


@kernel(parallel=True)
def faces_left_behind_nb(V_old, V, F, faces, feet, nptr, nidx, V0, F0, vptr, vidx, limit):  # pragma: no cover
    """(k,) bool: does moving the corners of face ``faces[t]`` of ``F`` from ``V_old`` to ``V`` leave input
    behind (:func:`input_left_behind_nb`, in parallel)? Each face is measured against itself moved and
    the faces ``nidx[nptr[t]:nptr[t + 1]]`` (the result near it, nearest first), with its largest corner
    move as the shift; ``feet``: the input faces under the vertices."""
    out = np.zeros(faces.shape[0], np.bool_)
    for t in prange(faces.shape[0]):
        f = faces[t]
        old = np.empty((1, 3, 3))
        new = np.empty((63, 3, 3))
        shift2 = 0.0
        starts = np.empty(3, np.int64)
        for j in range(3):
            u = F[f, j]
            starts[j] = feet[u]
            m2 = 0.0
            for x in range(3):
                old[0, j, x] = V_old[u, x]
                new[0, j, x] = V[u, x]
                m2 += (V[u, x] - V_old[u, x]) ** 2
            shift2 = max(shift2, m2)
        n_new = 1
        for s in range(nptr[t], nptr[t + 1]):
            e = nidx[s]
            if e == f:
                continue
            if n_new >= new.shape[0]:
                break
            for i in range(3):
                for x in range(3):
                    new[n_new, i, x] = V[F[e, i], x]
            n_new += 1
        out[t] = input_left_behind_nb(old, 1, _NO_HULL, new, n_new, math.sqrt(shift2), starts, V0, F0, vptr,
                                      vidx, limit)
    return out


def faces_leave_input_behind(surface, V_old: np.ndarray, V: np.ndarray, F: np.ndarray, faces: np.ndarray,
                             feet: np.ndarray, limit: float) -> np.ndarray:
    """(k,) bool: the faces ``faces`` of ``F`` whose corners' move from ``V_old`` to ``V`` leaves input of
    ``surface`` (:class:`~meshlab_smooth.surface.projection.InputSurface`) farther than ``limit`` from
    the result (:func:`faces_left_behind_nb`); all False when the surface's checks are one-sided.

    What input near a face is near afterwards is found in space, not along the mesh: at a fold of
    the input a point near one face is near faces of another sheet. Candidates: the 62 result faces
    whose centroids are nearest the old face's, within reach (the largest radii of both, and twice the
    limit: no farther can a face be within ``limit`` of a point within ``limit`` of it).
    """
    from scipy.spatial import cKDTree

    faces = np.ascontiguousarray(faces, dtype=np.int64)
    if not surface.two_sided or faces.size == 0:
        return np.zeros(faces.size, dtype=bool)
    V_old = np.ascontiguousarray(V_old, dtype=np.float64)
    V = np.ascontiguousarray(V, dtype=np.float64)
    ball_new = _bounding_balls(V[F], F.shape[0])
    ball_old = _bounding_balls(V_old[F[faces]], faces.size)
    # the 62 nearest centroids within reach (the kernel's 63 triangles: the face itself and 62 more)
    k = min(62, F.shape[0])
    reach = float(ball_old[:, 3].max() + ball_new[:, 3].max() + 2.0 * limit)
    _, near = cKDTree(ball_new[:, :3]).query(ball_old[:, :3], k=k, distance_upper_bound=reach)
    near = np.asarray(near, dtype=np.int64).reshape(faces.size, k)
    found = near < F.shape[0]  # query marks the missing neighbours with index F.shape[0]
    nptr = np.zeros(faces.size + 1, dtype=np.int64)
    np.cumsum(found.sum(axis=1), out=nptr[1:])
    nidx = np.ascontiguousarray(near[found])
    return faces_left_behind_nb(V_old, V, F, faces, feet, nptr, nidx, surface.V0, surface.F0, surface.vptr,
                                surface.vidx, float(limit))

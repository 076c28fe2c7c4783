"""Bistellar flips of tetrahedral meshes (2-3, 3-2, 4-4, 2-2), reusable.

Data layout (see also :mod:`.core3d`): ``tets`` (m, 4) int32 positively
oriented tetrahedra (orient3d = +1); ``nbr`` (m, 4) int32 with ``nbr[t, i]``
the tetrahedron across the face opposite vertex slot i, or -1 on the boundary.
``FACE[i]`` gives the other three slots with the face oriented inwards.

The flip functions are purely topological: they rewrite rows of ``tets`` and
``nbr`` (and the back-pointers of the surrounding tetrahedra) and never look
at coordinates, so they work with any vertex ids (the Delaunay code passes its
ghost vertex -1 through them). Every new tetrahedron is an old one with one
vertex replaced, keeping its slot layout, which preserves positive orientation
whenever the flip is geometrically valid. Geometric validity is the caller's
business; :func:`classify_face` decides it with exact predicates for meshes
without ghost vertices.

Flips (e = edge, "ring" = the tetrahedra around an edge):

* :func:`flip23` - two tetrahedra sharing a face -> three around the edge
  joining their apexes (valid when that edge crosses the face's interior).
* :func:`flip32` - the three tetrahedra of a degree-3 edge -> two sharing the
  triangle of the ring vertices (valid when the edge crosses that triangle).
* :func:`flip44` - the four tetrahedra of a degree-4 edge whose ring vertices
  x0, x2 are coplanar with it -> four around the edge x0-x2 (done as a 2-3 flip
  creating a flat tetrahedron followed by a 3-2 flip removing it).
* :func:`flip22` - the two tetrahedra of a boundary edge whose two boundary
  faces are coplanar -> two (a 2-3 flip, then the flat tetrahedron, which has
  two boundary faces, is dropped).

References: B. Joe, "Construction of three-dimensional Delaunay triangulations
using local transformations", CAGD 8(2), 1991 (the flip types and when they
apply); H. Edelsbrunner & N. R. Shah, "Incremental topological flipping works
for regular triangulations", Algorithmica 15, 1996; the thesis Sec. 2.1.2
(figure 2.6: 2-3 and 3-2 flips, 4-4 and 2-2 in degenerate cases).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from ..predicates.kernels import insphere_xyz
from .core3d import DEAD, FACE, orient_pts, slot_not_in

FLIP_NONE = 0  # locally Delaunay, or a boundary face
FLIP_23 = 1
FLIP_32 = 2
FLIP_44 = 3
FLIP_22 = 4
FLIP_STUCK = -1  # not locally Delaunay, but no flip applies now


@kernel
def slot_of(tets, t, v):
    """Slot of vertex v in tetrahedron t, or -1."""
    for s in range(4):
        if tets[t, s] == v:
            return s
    return -1


@kernel
def flip23(tets, nbr, t, i, new):
    """2-3 flip of tetrahedron ``t`` and its neighbour across the face opposite
    slot ``i``.

    With apex a = tets[t, i], shared face F = (A0, A1, A2) (slots FACE[i]) and b
    the apex of u = nbr[t, i], the three new tetrahedra are t with A_k replaced
    by b (k = 0, 1, 2); they are written to rows ``t``, ``u`` and ``new`` (an
    unused row supplied by the caller), in that order. Valid when the segment
    ab crosses the interior of F.
    """
    a = tets[t, i]
    u = nbr[t, i]
    fs0 = FACE[i, 0]
    fs1 = FACE[i, 1]
    fs2 = FACE[i, 2]
    A0 = tets[t, fs0]
    A1 = tets[t, fs1]
    A2 = tets[t, fs2]
    b = tets[u, slot_not_in(tets, u, A0, A1, A2)]
    rows = (np.int64(t), np.int64(u), np.int64(new))
    fs = (fs0, fs1, fs2)
    # outer neighbours and the slots in them that point back (read before writing)
    nt0, bt0, nu0, bu0 = _outer23(tets, nbr, t, u, a, b, fs0, A0, A1, A2)
    nt1, bt1, nu1, bu1 = _outer23(tets, nbr, t, u, a, b, fs1, A1, A2, A0)
    nt2, bt2, nu2, bu2 = _outer23(tets, nbr, t, u, a, b, fs2, A2, A0, A1)
    nt = (nt0, nt1, nt2)
    nu = (nu0, nu1, nu2)
    bt = (bt0, bt1, bt2)
    bu = (bu0, bu1, bu2)
    v0 = tets[t, 0]
    v1 = tets[t, 1]
    v2 = tets[t, 2]
    v3 = tets[t, 3]
    for k in range(3):
        r = rows[k]
        tets[r, 0] = v0
        tets[r, 1] = v1
        tets[r, 2] = v2
        tets[r, 3] = v3
        tets[r, fs[k]] = b
    for k in range(3):
        r = rows[k]
        nbr[r, i] = nu[k]
        nbr[r, fs[k]] = nt[k]
        nbr[r, fs[(k + 1) % 3]] = rows[(k + 1) % 3]
        nbr[r, fs[(k + 2) % 3]] = rows[(k + 2) % 3]
    for k in range(3):
        if nt[k] >= 0:
            nbr[nt[k], bt[k]] = rows[k]
        if nu[k] >= 0:
            nbr[nu[k], bu[k]] = rows[k]


@kernel
def _outer23(tets, nbr, t, u, a, b, fsk, ak, am, al):
    """For the new tetrahedron replacing face vertex ak: the outer neighbours
    across {a, am, al} (from t) and {b, am, al} (from u), with back slots."""
    x = np.int64(nbr[t, fsk])
    y = np.int64(nbr[u, slot_of(tets, u, ak)])
    bx = np.int64(slot_not_in(tets, x, a, am, al)) if x >= 0 else np.int64(-1)
    by = np.int64(slot_not_in(tets, y, b, am, al)) if y >= 0 else np.int64(-1)
    return x, bx, y, by


@kernel
def _link_back(nbr, x, slot, t):
    """Tet ``x`` (if any: -1 is the outside) now has ``t`` across its face ``slot``."""
    if x >= 0:
        nbr[x, slot] = t


@kernel
def flip32(tets, nbr, t, i, j):
    """3-2 flip removing the edge (tets[t, i], tets[t, j]) of degree 3.

    With t = (e0, e1, x, y) and z the third ring vertex, the new tetrahedra are
    t with e1 replaced by z (kept in row ``t``) and t with e0 replaced by z
    (written to the row of the neighbour across t's face opposite x). The third
    row is marked DEAD and returned so the caller can recycle it. Returns -1
    (and changes nothing) if the edge does not have exactly three tetrahedra.
    Valid when the edge crosses the interior of triangle (x, y, z).
    """
    k = 0
    while k == i or k == j:
        k += 1
    l = 6 - i - j - k
    e0 = tets[t, i]
    e1 = tets[t, j]
    x = tets[t, k]
    y = tets[t, l]
    u1 = nbr[t, k]  # face {e0, e1, y}
    u2 = nbr[t, l]  # face {e0, e1, x}
    if u1 < 0 or u2 < 0:
        return -1
    z = tets[u1, slot_not_in(tets, u1, e0, e1, y)]
    if slot_of(tets, u2, z) < 0 or nbr[u1, slot_of(tets, u1, y)] != u2:
        return -1
    na = nbr[t, j]  # {e0, x, y}
    nb = nbr[t, i]  # {e1, x, y}
    c1 = nbr[u1, slot_of(tets, u1, e1)]  # {e0, y, z}
    c2 = nbr[u1, slot_of(tets, u1, e0)]  # {e1, y, z}
    d1 = nbr[u2, slot_of(tets, u2, e1)]  # {e0, x, z}
    d2 = nbr[u2, slot_of(tets, u2, e0)]  # {e1, x, z}
    ba = slot_not_in(tets, na, e0, x, y) if na >= 0 else -1
    bb = slot_not_in(tets, nb, e1, x, y) if nb >= 0 else -1
    bc1 = slot_not_in(tets, c1, e0, y, z) if c1 >= 0 else -1
    bc2 = slot_not_in(tets, c2, e1, y, z) if c2 >= 0 else -1
    bd1 = slot_not_in(tets, d1, e0, x, z) if d1 >= 0 else -1
    bd2 = slot_not_in(tets, d2, e1, x, z) if d2 >= 0 else -1
    # N2 = t with e0 -> z, into row u1
    for s in range(4):
        tets[u1, s] = tets[t, s]
    tets[u1, i] = z
    # N1 = t with e1 -> z, in row t
    tets[t, j] = z
    nbr[t, j] = na
    nbr[t, i] = u1
    nbr[t, k] = c1
    nbr[t, l] = d1
    nbr[u1, i] = nb
    nbr[u1, j] = t
    nbr[u1, k] = c2
    nbr[u1, l] = d2
    _link_back(nbr, na, ba, t)
    _link_back(nbr, nb, bb, u1)
    _link_back(nbr, c1, bc1, t)
    _link_back(nbr, c2, bc2, u1)
    _link_back(nbr, d1, bd1, t)
    _link_back(nbr, d2, bd2, u1)
    for s in range(4):
        tets[u2, s] = DEAD
        nbr[u2, s] = -1
    return u2


@kernel
def edge_ring(tets, nbr, t, i, j, out):
    """Tetrahedra around the edge (tets[t, i], tets[t, j]), starting at t.

    Writes them to ``out`` and returns their number, negated if the walk hits a
    boundary (-1 neighbour) before closing, so a boundary edge returns -count of
    the tetrahedra from t to the boundary in one direction.
    """
    e0 = tets[t, i]
    e1 = tets[t, j]
    k = 0
    while k == i or k == j:
        k += 1
    # leave each tetrahedron through the face opposite the non-edge vertex it
    # shares with the previous one (initially tets[t, k])
    cur = t
    prev_v = tets[t, k]
    count = 0
    while True:
        if count >= out.shape[0]:
            return 0
        out[count] = cur
        count += 1
        # the two non-edge vertices of cur: leave through the face opposite prev_v
        s = slot_of(tets, cur, prev_v)
        nxt = nbr[cur, s]
        if nxt < 0:
            return -count
        # the non-edge vertex of cur other than prev_v is shared with nxt
        for q in range(4):
            v = tets[cur, q]
            if v != e0 and v != e1 and v != prev_v:
                prev_v = v
                break
        if nxt == t:
            return count
        cur = nxt


@kernel
def flip44(tets, nbr, t, i, j, k, spare):
    """4-4 flip of the degree-4 edge (tets[t, i], tets[t, j]).

    The new edge joins x0 = tets[t, k] to the opposite ring vertex; the edge and
    the four ring vertices x0..x3 must be arranged with e, x0, x2 coplanar and
    x0-x2 crossing e. ``spare`` is an unused row. The four new tetrahedra
    occupy the four old rows plus ``spare`` minus one row, which is marked DEAD
    and returned. Returns -1 (no change) if the edge does not have degree 4.
    """
    ring = np.empty(5, dtype=np.int64)
    if edge_ring(tets, nbr, t, i, j, ring) != 4:
        return -1
    l = 6 - i - j - k
    m1 = 0
    while FACE[k, m1] != l:
        m1 += 1
    u = nbr[t, k]
    flip23(tets, nbr, t, k, spare)
    rows = (np.int64(t), np.int64(u), np.int64(spare))
    flat = rows[m1]  # t with x1 replaced by x2: (e0, e1, x0, x2), slots i, j kept
    return flip32(tets, nbr, flat, i, j)


@kernel
def flip22(tets, nbr, t, i, j, k, spare):
    """2-2 flip of the boundary edge (tets[t, i], tets[t, j]) shared by exactly
    two tetrahedra, t = (e0, e1, x0, x1) with x0 = tets[t, k] and
    u = nbr[t, k] = (e0, e1, x1, x2), whose boundary faces (e0, e1, x0) and
    (e0, e1, x2) are coplanar. The new tetrahedra are t with e1 -> x2 and t with
    e0 -> x2 (new boundary faces (x0, x2, e0) and (x0, x2, e1)). ``spare`` is an
    unused row; one row is marked DEAD and returned. Returns -1 (no change) if
    the edge is not a boundary edge of exactly two tetrahedra.
    """
    l = 6 - i - j - k
    if nbr[t, l] >= 0:
        return -1  # face (e0, e1, x0) must be on the boundary
    u = nbr[t, k]
    if u < 0:
        return -1
    if nbr[u, slot_of(tets, u, tets[t, l])] >= 0:
        return -1  # face (e0, e1, x2) must be on the boundary
    m1 = 0
    while FACE[k, m1] != l:
        m1 += 1
    flip23(tets, nbr, t, k, spare)
    rows = (np.int64(t), np.int64(u), np.int64(spare))
    flat = rows[m1]  # (e0, e1, x0, x2) with two boundary faces
    for s in (np.int64(i), np.int64(j)):
        x = nbr[flat, s]
        if x >= 0:
            for q in range(4):
                if nbr[x, q] == flat:
                    nbr[x, q] = -1
    for s in range(4):
        tets[flat, s] = DEAD
        nbr[flat, s] = -1
    return flat


@kernel
def replaced_orientation(points, tets, t, slot, v):
    """orient3d of tetrahedron t with the vertex in ``slot`` replaced by v."""
    w = np.empty(4, dtype=np.int64)
    for s in range(4):
        w[s] = tets[t, s]
    w[slot] = v
    return orient_pts(points, w[0], w[1], w[2], w[3])


@kernel
def crossing_signs(o0, o1, o2):
    """Where the line from the apex a of t to the apex b across face F meets F,
    from the orientations ``o_k`` of t with the k-th vertex of F replaced by b:
    returns (number negative, number zero, last negative k, last zero k); no
    negative and no zero means inside F, one negative beyond an edge, one zero
    on an edge."""
    neg = 0
    zero = 0
    kneg = -1
    kzero = -1
    os = (o0, o1, o2)
    for k in range(3):
        o = os[k]
        if o < 0:
            neg += 1
            kneg = k
        elif o == 0:
            zero += 1
            kzero = k
    return neg, zero, kneg, kzero


@kernel
def is_locally_delaunay_3d(points, tets, nbr, t, i):
    """True if the face opposite slot i of t is a boundary face or the apex of
    the neighbour is not strictly inside the circumsphere of t (exact)."""
    u = nbr[t, i]
    if u < 0:
        return True
    b = tets[u, slot_not_in(tets, u, tets[t, FACE[i, 0]], tets[t, FACE[i, 1]], tets[t, FACE[i, 2]])]
    a0 = tets[t, 0]
    a1 = tets[t, 1]
    a2 = tets[t, 2]
    a3 = tets[t, 3]
    return (
        insphere_xyz(
            points[a0, 0], points[a0, 1], points[a0, 2], points[a1, 0], points[a1, 1], points[a1, 2],
            points[a2, 0], points[a2, 1], points[a2, 2], points[a3, 0], points[a3, 1], points[a3, 2],
            points[b, 0], points[b, 1], points[b, 2],
        )
        <= 0
    )


@kernel
def classify_face(points, tets, nbr, t, i):
    """Which flip makes the face opposite slot ``i`` of ``t`` locally Delaunay.

    For a mesh without ghost vertices (all ids index ``points``). Returns
    ``(kind, s0, s1)``:

    * ``FLIP_NONE``: the face is locally Delaunay or on the boundary;
    * ``FLIP_23``: call ``flip23(tets, nbr, t, i, spare)``;
    * ``FLIP_32``: call ``flip32(tets, nbr, t, s0, s1)`` (edge slots of t);
    * ``FLIP_44``: call ``flip44(tets, nbr, t, s0, s1, i, spare)``;
    * ``FLIP_22``: call ``flip22(tets, nbr, t, s0, s1, i, spare)``;
    * ``FLIP_STUCK``: not locally Delaunay but no flip applies now (Joe's
      "unflippable" case; it may become flippable after other flips).

    Decided with exact orient3d/insphere (Joe 1991): with a the apex of t and b
    that of the neighbour, the line ab meets the plane of the face inside it
    (2-3), beyond exactly one edge (3-2 if that edge has degree 3), or on an
    edge (4-4 if it has degree 4, 2-2 if it is a boundary edge of two
    tetrahedra with coplanar boundary faces).
    """
    if is_locally_delaunay_3d(points, tets, nbr, t, i):
        return FLIP_NONE, -1, -1
    u = nbr[t, i]
    fs0 = FACE[i, 0]
    fs1 = FACE[i, 1]
    fs2 = FACE[i, 2]
    b = tets[u, slot_not_in(tets, u, tets[t, fs0], tets[t, fs1], tets[t, fs2])]
    fs = (fs0, fs1, fs2)
    neg, zero, kneg, kzero = crossing_signs(
        replaced_orientation(points, tets, t, fs0, b),
        replaced_orientation(points, tets, t, fs1, b),
        replaced_orientation(points, tets, t, fs2, b),
    )
    if neg == 0 and zero == 0:
        return FLIP_23, -1, -1
    ring = np.empty(8, dtype=np.int64)
    if neg == 1 and zero == 0:
        s0 = fs[(kneg + 1) % 3]
        s1 = fs[(kneg + 2) % 3]
        if edge_ring(tets, nbr, t, s0, s1, ring) == 3:
            return FLIP_32, s0, s1
        return FLIP_STUCK, -1, -1
    if neg == 0 and zero == 1:
        s0 = fs[(kzero + 1) % 3]
        s1 = fs[(kzero + 2) % 3]
        r = edge_ring(tets, nbr, t, s0, s1, ring)
        if r == 4:
            return FLIP_44, s0, s1
        if r < 0:
            # boundary edge: t and u must be its only two tetrahedra
            l = 6 - s0 - s1 - i
            if nbr[t, l] < 0 and nbr[u, slot_of(tets, u, tets[t, l])] < 0:
                return FLIP_22, s0, s1
        return FLIP_STUCK, -1, -1
    return FLIP_STUCK, -1, -1

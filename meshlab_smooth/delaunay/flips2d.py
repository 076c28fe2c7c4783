"""Edge flip (2-2 flip) on a triangle array with a neighbour array.

Data layout shared by the 2D code of this package:

``tri``  (m, 3) int32: vertex indices of each triangle, counterclockwise.
``nbr``  (m, 3) int32: ``nbr[t, i]`` is the triangle across the edge
         *opposite vertex slot i* of ``t`` (the edge ``tri[t, i+1], tri[t, i+2]``,
         indices mod 3), or -1 on the boundary.

Vertex ids are opaque here (the Delaunay code uses -1 for its ghost vertex), so
the flip works on any triangle mesh in this layout, including meshes with a
boundary. Geometry is not examined: the caller decides that the flip is legal
(the quadrilateral is strictly convex) and wanted (see
:func:`is_locally_delaunay_2d`).

Reference: C. L. Lawson, "Software for C1 surface interpolation", in Mathematical
Software III, 1977 (the flip); the data layout is the usual triangle-neighbour
structure (e.g. Shewchuk's Triangle).
"""

from __future__ import annotations

from meshlab_smooth.jit import kernel

from ..predicates.kernels import incircle_nb, orient2d_nb


@kernel
def slot_towards(nbr, u, t):
    """Slot of triangle u whose neighbour is t (u and t must be adjacent)."""
    j = 0
    while nbr[u, j] != t:
        j += 1
    return j


@kernel
def flip22_2d(tri, nbr, t, i):
    """Flip the edge opposite vertex slot ``i`` of triangle ``t``.

    With ``t = (p, a, b)`` (p in slot i) and ``u = nbr[t, i] = (q, b, a)``, the
    triangles become ``t = (p, a, q)`` and ``u = (p, q, b)`` (vertex slots of
    ``u`` follow those of ``t``: p in slot i). Neighbour entries of ``t``, ``u``
    and of the four surrounding triangles are updated. Requires ``u != -1``.

    Returns ``u``.
    """
    i1 = (i + 1) % 3
    i2 = (i + 2) % 3
    u = nbr[t, i]
    p = tri[t, i]
    a = tri[t, i1]
    b = tri[t, i2]
    j = slot_towards(nbr, u, t)
    j1 = (j + 1) % 3
    j2 = (j + 2) % 3
    q = tri[u, j]
    n_tb = nbr[t, i1]  # across (b, p)
    n_ta = nbr[t, i2]  # across (p, a)
    # u = (q, b, a) in slots (j, j1, j2)
    n_ua = nbr[u, j1]  # across (a, q)
    n_ub = nbr[u, j2]  # across (q, b)
    tri[t, i] = p
    tri[t, i1] = a
    tri[t, i2] = q
    nbr[t, i] = n_ua
    nbr[t, i1] = u
    nbr[t, i2] = n_ta
    tri[u, i] = p
    tri[u, i1] = q
    tri[u, i2] = b
    nbr[u, i] = n_ub
    nbr[u, i1] = n_tb
    nbr[u, i2] = t
    if n_ua >= 0:
        for k in range(3):
            if nbr[n_ua, k] == u:
                nbr[n_ua, k] = t
                break
    if n_tb >= 0:
        for k in range(3):
            if nbr[n_tb, k] == t:
                nbr[n_tb, k] = u
                break
    return u


@kernel
def is_locally_delaunay_2d(points, tri, nbr, t, i):
    """True if the edge opposite slot ``i`` of ``t`` is locally Delaunay (the apex
    of the neighbour is not strictly inside the circumcircle of ``t``), or is a
    boundary edge. Uses the exact incircle predicate; ``points`` is (n, 2)."""
    u = nbr[t, i]
    if u < 0:
        return True
    j = slot_towards(nbr, u, t)
    a = tri[t, 0]
    b = tri[t, 1]
    c = tri[t, 2]
    q = tri[u, j]
    return (
        incircle_nb(
            points[a, 0], points[a, 1], points[b, 0], points[b, 1],
            points[c, 0], points[c, 1], points[q, 0], points[q, 1],
        )
        <= 0
    )


@kernel
def is_flippable_2d(points, tri, nbr, t, i):
    """True if the edge opposite slot ``i`` of ``t`` is interior and its
    quadrilateral is strictly convex, so :func:`flip22_2d` gives two
    counterclockwise triangles (exact orient2d)."""
    u = nbr[t, i]
    if u < 0:
        return False
    j = slot_towards(nbr, u, t)
    p = tri[t, i]
    a = tri[t, (i + 1) % 3]
    b = tri[t, (i + 2) % 3]
    q = tri[u, j]
    o1 = orient2d_nb(points[p, 0], points[p, 1], points[a, 0], points[a, 1], points[q, 0], points[q, 1])
    o2 = orient2d_nb(points[p, 0], points[p, 1], points[q, 0], points[q, 1], points[b, 0], points[b, 1])
    return o1 > 0 and o2 > 0

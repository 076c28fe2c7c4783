"""A boundary that moves on the input's boundary surface (``boundary="surface"``).

With the boundary frozen, the worst tet is bounded by the worst boundary triangles
(:mod:`~meshlab_smooth.tet.improve.bounds`): on spot, bob and blub the pipeline ends within 3%
of that bound. Here the boundary changes within a distance budget, as the surface smoother changes
a triangle mesh:

* **vertex moves**: a boundary vertex moves to raise the worst tet of its star (the nonsmooth
  ascent of :func:`~meshlab_smooth.tet.improve.smoothing.optimize_vertex`, in its tangent plane,
  or along its feature curve), then is projected onto the *input* boundary surface (or onto its
  input curve) by the greedy walk of :mod:`meshlab_smooth.surface.projection`, so the shape cannot
  drift however often it moves; a step that the projection spoils is halved. Corners (curve ends,
  vertices where other than two feature edges meet, non-manifold vertices) stay fixed;
* **boundary edge flips**: a boundary edge (a, b) whose open ring has k >= 2 tets
  (a, b, r_i, r_{i+1}) is replaced, as edge removal does for interior edges
  (:mod:`~meshlab_smooth.tet.improve.edge_removal`), by the best triangulation of the polygon
  r_0 .. r_k joined to a and b: the boundary edge (a, b) becomes (r_0, r_k) (k = 2 is the 2-2 flip
  of the thesis, sec. 2.1, on faces that need not be coplanar). Feature-curve edges never flip;
* **boundary edge splits**: the midpoint of a boundary edge, projected onto the input surface (a
  curve edge's onto its input curve), becomes a vertex, then moves as above (the solid-angle
  paper's NE on the boundary);
* **boundary edge merges**: a surface vertex (or a curve vertex, along its curve) merges into a
  neighbour under the link condition (:func:`collapse_is_manifold`), so the boundary stays a closed
  manifold of the same genus.

* **the shape pass** (:func:`boundary_edge_sweep` with ``refine``, run first by the pipeline):
  a band of long thin boundary triangles (a capsule's cylinder in one ring of triangles) pins
  the worst tets, and shortening them takes a chain of splits none of which lifts the worst tet
  alone; so the boundary edges of the slivers longer than :data:`REFINE_RATIO` times the local
  size (the median input boundary edge at their ends, inherited by the new vertices) are split
  at their projected midpoints, and boundary edges flipped where the triangles' smallest angle
  grows, with every check below but the quality one (the pipeline undoes the pass if it does not
  pay).

Otherwise a change is kept only if the worst tet it touches gets strictly better, every new tet is positive
by the exact ``orient3d``, no boundary triangle turns over (its normal against those of the
triangles it replaces) and every changed boundary triangle stays within ``limit`` of the input
surface both ways (:func:`~meshlab_smooth.surface.projection.face_distance_nb`, two-sided samples).
Stellar (Klingner & Shewchuk, "Aggressive tetrahedral mesh improvement", IMR 2007) smooths
boundary vertices on planar facets and straight segments only; the projection and the budget
carry that to curved boundaries, which is what MMG's ``-hausd`` budget allows its surface
operators.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.geometry import sin_min_angle_nb
from meshlab_smooth.surface.projection import (closest_point_segment, face_distance_nb, walk_to_curve_nb,
                                               walk_to_surface_nb)
from meshlab_smooth.tet.improve._core import (B_CORNER, B_CURVE, B_INTERIOR, B_SURFACE, C_NPTS, MAX_CAVITY,
                                              MAX_STAR, V_FIXED, edge_ring, find_edge_tet, free_capacity,
                                              gather_star, outward_face, replace_cavity)
from meshlab_smooth.tet.improve._kernels import tet_quality
from meshlab_smooth.tet.improve.edge_removal import apply_ring_triangles, ring_triangulation, triangles_from_table
from meshlab_smooth.tet.improve.smoothing import optimize_vertex, star_quality_min

#: most boundary triangles around one vertex that a move checks
MAX_FAN = 128
#: halvings of a step the projection onto the input spoiled
STEP_HALVINGS = 4
#: the shape pass splits a boundary edge of a bad tet longer than this times the size at its ends
#: (the median input boundary edge there: a long thin triangle's short edges set it)
REFINE_RATIO = 2.0
#: the shape pass flips a boundary edge when the smallest angle of its two triangles grows by this
REFINE_MIN_GAIN = math.radians(1.0)
# the six edges of a tet as local index pairs
_EDGE_I = (0, 0, 0, 1, 1, 2)
_EDGE_J = (1, 2, 3, 2, 3, 3)


@kernel(inline="always")
def _normal(P, a, b, c):
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    return uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx


@kernel
def boundary_fan(T, N, v, star, ns, fan):
    """The boundary triangles around vertex v (outward, rows of ``fan``) from its star; returns
    their count (-1 if more than ``fan`` holds)."""
    nf = 0
    for k in range(ns):
        t = star[k]
        for i in range(4):
            if N[t, i] >= 0 or T[t, i] == v:
                continue
            if nf >= fan.shape[0]:
                return -1
            a, b, c = outward_face(T, t, i)
            fan[nf, 0], fan[nf, 1], fan[nf, 2] = a, b, c
            nf += 1
    return nf


@kernel
def _within(P, a, b, c, I, feet, limit):
    """Triangle (a, b, c) (outward) within ``limit`` of the input surface, both ways (no limit: <= 0)."""
    if limit <= 0.0:
        return True
    return face_distance_nb(P, a, b, c, feet[a], feet[b], feet[c], I.V0, I.F0, I.vptr, I.vidx, limit,
                            I.max_steps, I.two_sided) <= limit


@kernel
def _fan_kept(P, fan, nf, old, I, feet, limit):
    """No triangle of the fan turned over against its normal before the move (``old``) and each is
    within ``limit`` of the input."""
    for k in range(nf):
        nx, ny, nz = _normal(P, fan[k, 0], fan[k, 1], fan[k, 2])
        if nx * old[k, 0] + ny * old[k, 1] + nz * old[k, 2] <= 0.0:
            return False
    for k in range(nf):
        if not _within(P, fan[k, 0], fan[k, 1], fan[k, 2], I, feet, limit):
            return False
    return True


@kernel
def _project(px, py, pz, v, kind, I, Bd):
    """Closest point of the input surface (a curve vertex: of its input curve) to p, walking from
    v's foot; returns (x, y, z, foot face, curve segment, settled)."""
    feet, segs = Bd.feet, Bd.segs
    seg = segs[v]
    if kind == B_CURVE:
        px, py, pz, _, seg, ok = walk_to_curve_nb(px, py, pz, seg, I.V0, I.S, I.sptr, I.sidx, I.through,
                                                  8 * I.max_steps)
        if not ok:
            return px, py, pz, feet[v], seg, False
    qx, qy, qz, _, foot, ok = walk_to_surface_nb(px, py, pz, feet[v], I.V0, I.F0, I.vptr, I.vidx, I.max_steps)
    if kind == B_CURVE:
        return px, py, pz, foot, seg, ok  # on the curve; the surface foot is for the distance checks
    return qx, qy, qz, foot, seg, ok


#: most input curve segments between the ends of one curve edge that its check walks
MAX_CHORD_STEPS = 256


@kernel
def curve_edge_within(P, u, v, Bd, I, limit):
    """Curve edge (u, v) (v a curve vertex, u a curve vertex or a corner) within ``limit`` of the
    input curve between them, both ways: the input curve vertices passed walking from v's segment to
    u's are within ``limit`` of the edge (a polyline with the edge's ends is then within it too, and
    the edge within it of the polyline). The face checks cannot see this: the input curve that a
    chord cuts off at a bend lies beside the triangles, not under them."""
    if limit <= 0.0:
        return True
    BK, segs = Bd.BK, Bd.segs
    if BK[v] != B_CURVE:
        u, v = v, u
    sv = segs[v]
    if BK[v] != B_CURVE or sv < 0:
        return False
    target = segs[u] if BK[u] == B_CURVE else -1
    if sv == target:
        return True
    lim2 = limit * limit
    best_steps = MAX_CHORD_STEPS + 1
    best_ok = False
    for k in range(2):  # both ways along the curve; the shorter walk that arrives decides
        s = sv
        end = k
        worst = 0.0
        for step in range(MAX_CHORD_STEPS):
            w = I.S[s, end]
            if w == u and target < 0:
                if step < best_steps:
                    best_steps, best_ok = step, worst <= lim2
                break
            worst = max(worst, closest_point_segment(I.V0[w, 0], I.V0[w, 1], I.V0[w, 2], P, u, v)[3])
            if not I.through[w]:
                break
            ns = -1
            for h in range(I.sptr[w], I.sptr[w + 1]):
                if I.sidx[h] != s:
                    ns = I.sidx[h]
            if ns < 0:
                break
            s = ns
            end = 1 if I.S[s, 0] == w else 0
            if s == target:
                if step < best_steps:
                    best_steps, best_ok = step, worst <= lim2
                break
    return best_ok


@kernel
def _curve_edges_within(P, v, Bd, I, limit):
    """Both curve edges at curve vertex v within ``limit`` of the input curve (:func:`curve_edge_within`)."""
    for j in range(2):
        u = Bd.CV[v, j]
        if u < 0 or not curve_edge_within(P, u, v, Bd, I, limit):
            return False
    return True


@kernel
def move_on_surface(P, T, N, VT, Q, MARK, cnt, v, qm, Bd, I, limit, max_iter, star, qbuf, qsave, fan, old, frame):
    """Move boundary vertex v (``BK`` surface or curve) to raise the worst tet of its star, on the
    input surface or curve; its foot face and curve segment follow. The scratch arrays: ``star``,
    ``qbuf``, ``qsave`` (:data:`MAX_STAR`), ``fan``, ``old`` (:data:`MAX_FAN`, 3), ``frame`` (1, 3).
    Returns True if v moved."""
    BK, feet, segs = Bd.BK, Bd.feet, Bd.segs
    kind = BK[v]
    if VT[v] < 0 or (kind != B_SURFACE and kind != B_CURVE):
        return False
    ns = gather_star(v, T, N, VT, MARK, cnt, star)
    if ns <= 0:
        return False
    nf = boundary_fan(T, N, v, star, ns, fan)
    if nf <= 0:
        return False
    oldmin = np.inf
    for k in range(ns):
        qsave[k] = Q[star[k]]
        oldmin = min(oldmin, qsave[k])
    sx, sy, sz = 0.0, 0.0, 0.0
    for k in range(nf):
        nx, ny, nz = _normal(P, fan[k, 0], fan[k, 1], fan[k, 2])
        old[k, 0], old[k, 1], old[k, 2] = nx, ny, nz
        sx, sy, sz = sx + nx, sy + ny, sz + nz
    code = 2  # in the tangent plane
    if kind == B_CURVE:
        s = segs[v]
        if s < 0:
            return False
        a0, a1 = I.S[s, 0], I.S[s, 1]
        sx, sy, sz = I.V0[a1, 0] - I.V0[a0, 0], I.V0[a1, 1] - I.V0[a0, 1], I.V0[a1, 2] - I.V0[a0, 2]
        code = 1  # along the curve's tangent
    ln = math.sqrt(sx * sx + sy * sy + sz * sz)
    if ln == 0.0:
        return False
    frame[0, 0], frame[0, 1], frame[0, 2] = sx / ln, sy / ln, sz / ln
    x0, y0, z0 = P[v, 0], P[v, 1], P[v, 2]
    if not optimize_vertex(P, T, Q, v, star, ns, qm, code, frame, max_iter, qbuf):
        return False
    dx, dy, dz = P[v, 0] - x0, P[v, 1] - y0, P[v, 2] - z0
    step = 1.0
    for _ in range(STEP_HALVINGS):
        qx, qy, qz, foot, seg, settled = _project(x0 + step * dx, y0 + step * dy, z0 + step * dz, v, kind,
                                                  I, Bd)
        step *= 0.5
        if not settled:
            continue
        P[v, 0], P[v, 1], P[v, 2] = qx, qy, qz
        if not star_quality_min(P, T, star, ns, qm, qbuf) > oldmin:
            continue
        foot0 = feet[v]
        seg0 = segs[v]
        feet[v] = foot
        segs[v] = seg
        if _fan_kept(P, fan, nf, old, I, feet, limit) and (kind != B_CURVE or _curve_edges_within(P, v, Bd, I, limit)):
            for k in range(ns):
                Q[star[k]] = qbuf[k]
            return True
        feet[v] = foot0
        segs[v] = seg0
    P[v, 0], P[v, 1], P[v, 2] = x0, y0, z0
    for k in range(ns):
        Q[star[k]] = qsave[k]
    return False


@kernel
def surface_smooth_sweep(P, T, N, VT, Q, MARK, cnt, verts, qm, Bd, I, limit, max_iter):
    """:func:`move_on_surface` for every vertex of ``verts``; returns the number moved."""
    star = np.empty(MAX_STAR, dtype=np.int64)
    qbuf = np.empty(MAX_STAR)
    qsave = np.empty(MAX_STAR)
    fan = np.empty((MAX_FAN, 3), dtype=np.int64)
    old = np.empty((MAX_FAN, 3))
    frame = np.empty((1, 3))
    moved = 0
    for idx in range(verts.shape[0]):
        if move_on_surface(P, T, N, VT, Q, MARK, cnt, verts[idx], qm, Bd, I, limit, max_iter, star, qbuf, qsave,
                           fan, old, frame):
            moved += 1
    return moved


@kernel
def is_curve_edge(Bd, a, b):
    """True if boundary edge (a, b) lies on a feature curve (or joins two corners: it may)."""
    BK, CV = Bd.BK, Bd.CV
    if BK[a] == B_CORNER and BK[b] == B_CORNER:
        return True
    return ((BK[a] == B_CURVE and (CV[a, 0] == b or CV[a, 1] == b))
            or (BK[b] == B_CURVE and (CV[b, 0] == a or CV[b, 1] == a)))


@kernel
def _relink(Bd, v, old, new):
    """Curve vertex v's neighbour ``old`` is now ``new`` (nothing for other vertices)."""
    if Bd.BK[v] == B_CURVE:
        if Bd.CV[v, 0] == old:
            Bd.CV[v, 0] = new
        elif Bd.CV[v, 1] == old:
            Bd.CV[v, 1] = new


@kernel
def try_boundary_flip(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t0, qm, Bd, I, limit, max_ring, ring_v, ring_t, B, K,
                      tris, newq, slots, buf, refine):
    """Flip boundary edge (a, b) (tet t0 holds it) if the best triangulation of its open ring raises
    the worst quality (``refine``: if it raises the smallest angle of the two boundary triangles by
    :data:`REFINE_MIN_GAIN`, the new tets valid); returns the number of new tets, 0 if refused, -1 if
    the arrays are full."""
    if Bd.BK[a] == B_INTERIOR or Bd.BK[b] == B_INTERIOR or is_curve_edge(Bd, a, b):
        return 0
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n >= 0:
        return 0  # an interior edge, or a ring longer than the buffers
    k = -n
    if k < 2 or k > max_ring:
        return 0
    r0 = ring_v[0]
    rk = ring_v[k]
    if r0 == rk or find_edge_tet(r0, rk, T, N, VT, MARK, cnt, buf) >= 0:
        return 0  # the new edge exists already: the flip would pinch the surface
    # old boundary triangles (a, r0, b) and (a, b, rk); new ones (r0, b, rk) and (r0, rk, a)
    n1x, n1y, n1z = _normal(P, a, r0, b)
    n2x, n2y, n2z = _normal(P, a, b, rk)
    m1x, m1y, m1z = _normal(P, r0, b, rk)
    m2x, m2y, m2z = _normal(P, r0, rk, a)
    if (m1x * n1x + m1y * n1y + m1z * n1z <= 0.0 or m1x * n2x + m1y * n2y + m1z * n2z <= 0.0
            or m2x * n1x + m2y * n1y + m2z * n1z <= 0.0 or m2x * n2x + m2y * n2y + m2z * n2z <= 0.0):
        return 0
    oldmin = np.inf
    for i in range(k):
        oldmin = min(oldmin, Q[ring_t[i]])
    if refine:
        if not (min(_min_angle(P, r0, b, rk), _min_angle(P, r0, rk, a))
                > min(_min_angle(P, a, r0, b), _min_angle(P, a, b, rk)) + REFINE_MIN_GAIN):
            return 0
        oldmin = 0.0  # valid is enough: the pass is undone if the rounds after it do not pay
    if not ring_triangulation(P, a, b, ring_v, k + 1, qm, B, K) > oldmin:
        return 0
    if not (_within(P, r0, b, rk, I, Bd.feet, limit) and _within(P, r0, rk, a, I, Bd.feet, limit)):
        return 0
    nt = triangles_from_table(K, k + 1, tris)
    return apply_ring_triangles(P, T, N, VT, Q, FREE, MARK, cnt, a, b, ring_t, ring_v, k, tris, nt, qm, newq,
                                slots, 0, oldmin, True)


@kernel(inline="always")
def _min_angle(P, a, b, c):
    """Smallest angle (radians) of triangle (a, b, c), from the surfaces' measure of it
    (:func:`~meshlab_smooth.surface.geometry.sin_min_angle_nb`; the angle is at most 60 deg)."""
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    vx, vy, vz = P[c, 0] - P[b, 0], P[c, 1] - P[b, 1], P[c, 2] - P[b, 2]
    return math.asin(sin_min_angle_nb(math.sqrt(cx * cx + cy * cy + cz * cz), math.sqrt(ux * ux + uy * uy + uz * uz),
                                      math.sqrt(wx * wx + wy * wy + wz * wz), math.sqrt(vx * vx + vy * vy + vz * vz)))


@kernel
def _boundary_edges_by_length(P, T, N, t, key, longest):
    """Sort keys of the six edges of tet t: its boundary triangles' edges by length (``longest``
    first or last), the others +inf."""
    for e in range(6):
        i, j = _EDGE_I[e], _EDGE_J[e]
        on = False
        for f in range(4):
            if f != i and f != j and N[t, f] < 0:
                on = True
        if on:
            d2 = ((P[T[t, i], 0] - P[T[t, j], 0]) ** 2 + (P[T[t, i], 1] - P[T[t, j], 1]) ** 2
                  + (P[T[t, i], 2] - P[T[t, j], 2]) ** 2)
            key[e] = -d2 if longest else d2
        else:
            key[e] = np.inf


@kernel
def _new_boundary_point(P, VT, VF, cnt, Bd, x, y, z, kind, foot, seg):
    """A new boundary vertex of ``kind`` at (x, y, z) over input face ``foot`` (curve segment
    ``seg``); -1 if the arrays are full."""
    m = cnt[C_NPTS]
    if m >= P.shape[0] or m >= Bd.BK.shape[0]:
        return -1
    cnt[C_NPTS] += 1
    P[m, 0], P[m, 1], P[m, 2] = x, y, z
    VT[m] = -1
    VF[m] = V_FIXED  # the interior operations keep it, as every boundary vertex
    Bd.BK[m] = kind
    Bd.feet[m] = foot
    Bd.segs[m] = seg
    Bd.CV[m, 0] = -1
    Bd.CV[m, 1] = -1
    return m


@kernel
def _drop_point(VT, cnt, Bd, m):
    VT[m] = -1
    Bd.BK[m] = B_INTERIOR
    if m == cnt[C_NPTS] - 1:
        cnt[C_NPTS] -= 1


@kernel
def try_boundary_split(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, t0, qm, Bd, I, limit, max_iter, ring_v, ring_t,
                       star, qbuf, qsave, fan, old, frame, slots, refine):
    """Split boundary edge (a, b) (tet t0 holds it) at its midpoint projected onto the input
    surface (onto the input curve for a curve edge), then move the new vertex there
    (:func:`move_on_surface`); kept if the worst tet of the ring got better, else undone
    (``refine``: kept where it is if the new tets are valid; its size the smaller of its ends').
    Returns the number of new tets, 0, or -1 (full)."""
    BK, feet = Bd.BK, Bd.feet
    if BK[a] == B_INTERIOR or BK[b] == B_INTERIOR:
        return 0
    curve = is_curve_edge(Bd, a, b)
    c = a if BK[a] == B_CURVE else b  # the end whose curve segment the walk starts from
    if curve and BK[c] != B_CURVE:
        return 0  # between two corners
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n >= 0:
        return 0
    k = -n
    if 2 * k > MAX_CAVITY:
        return 0
    mx, my, mz = 0.5 * (P[a, 0] + P[b, 0]), 0.5 * (P[a, 1] + P[b, 1]), 0.5 * (P[a, 2] + P[b, 2])
    seg = -1
    if curve:
        mx, my, mz, _, seg, ok = walk_to_curve_nb(mx, my, mz, Bd.segs[c], I.V0, I.S, I.sptr, I.sidx, I.through,
                                                  8 * I.max_steps)
        if not ok:
            return 0
    qx, qy, qz, _, foot, ok = walk_to_surface_nb(mx, my, mz, feet[a], I.V0, I.F0, I.vptr, I.vidx, I.max_steps)
    if not ok:
        return 0
    if curve:
        qx, qy, qz = mx, my, mz
    m = _new_boundary_point(P, VT, VF, cnt, Bd, qx, qy, qz, B_CURVE if curve else B_SURFACE, foot, seg)
    if m < 0:
        return -1
    new = np.empty((2 * k, 4), dtype=np.int64)
    newq = np.empty(2 * k)
    oldt = np.empty((k, 4), dtype=np.int64)
    oldq = np.empty(k)
    oldmin = np.inf
    for i in range(k):
        t = ring_t[i]
        oldq[i] = Q[t]
        oldmin = min(oldmin, Q[t])
        for j in range(4):
            oldt[i, j] = T[t, j]
        r0, r1 = ring_v[i], ring_v[i + 1]
        new[2 * i, 0], new[2 * i, 1], new[2 * i, 2], new[2 * i, 3] = a, m, r0, r1
        new[2 * i + 1, 0], new[2 * i + 1, 1], new[2 * i + 1, 2], new[2 * i + 1, 3] = m, b, r0, r1
    for s in range(2 * k):
        newq[s] = tet_quality(P, new[s, 0], new[s, 1], new[s, 2], new[s, 3], qm)
        if newq[s] <= 0.0:
            _drop_point(VT, cnt, Bd, m)
            return 0
    # the two old boundary triangles (a, r0, b), (a, b, rk) become four, none turned over, all near the input
    r0 = ring_v[0]
    rk = ring_v[k]
    n1x, n1y, n1z = _normal(P, a, r0, b)
    n2x, n2y, n2z = _normal(P, a, b, rk)
    for h in range(4):
        if h == 0:
            f0, f1, f2, ox, oy, oz = a, r0, m, n1x, n1y, n1z
        elif h == 1:
            f0, f1, f2, ox, oy, oz = m, r0, b, n1x, n1y, n1z
        elif h == 2:
            f0, f1, f2, ox, oy, oz = a, m, rk, n2x, n2y, n2z
        else:
            f0, f1, f2, ox, oy, oz = m, b, rk, n2x, n2y, n2z
        nx, ny, nz = _normal(P, f0, f1, f2)
        if nx * ox + ny * oy + nz * oz <= 0.0 or not _within(P, f0, f1, f2, I, feet, limit):
            _drop_point(VT, cnt, Bd, m)
            return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, ring_t[:k].copy(), k, new, 2 * k, newq, slots, True)
    if r != 1:
        _drop_point(VT, cnt, Bd, m)
        return -1 if r == 2 else 0
    if curve:
        Bd.CV[m, 0], Bd.CV[m, 1] = a, b
        _relink(Bd, a, b, m)
        _relink(Bd, b, a, m)
    Bd.size[m] = min(Bd.size[a], Bd.size[b])
    if refine and (not curve or _curve_edges_within(P, m, Bd, I, limit)):
        return 2 * k
    if not curve or _curve_edges_within(P, m, Bd, I, limit):
        move_on_surface(P, T, N, VT, Q, MARK, cnt, m, qm, Bd, I, limit, max_iter, star, qbuf, qsave, fan, old,
                        frame)
        ns = gather_star(m, T, N, VT, MARK, cnt, star)
        worst = np.inf
        for s in range(ns):
            worst = min(worst, Q[star[s]])
        if ns == 2 * k and worst > oldmin:
            return 2 * k
    ns = gather_star(m, T, N, VT, MARK, cnt, star)
    # undo: the star of m is the cavity the split filled
    replace_cavity(T, N, VT, Q, FREE, MARK, cnt, star[:ns].copy(), ns, oldt, k, oldq, slots, True)
    if curve:
        _relink(Bd, a, m, b)
        _relink(Bd, b, m, a)
    _drop_point(VT, cnt, Bd, m)
    return 0


@kernel
def boundary_edge_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold, Bd, I, limit, max_ring, max_iter,
                        split, refine):
    """For each tet of ``tets`` below ``threshold`` with a boundary triangle, flip
    (:func:`try_boundary_flip`) or, with ``split``, split (:func:`try_boundary_split`) the edges of
    its boundary triangles, longest first, keeping the first change that helps (``VF`` is not read:
    the arguments start as every sweep's do). ``refine``: the pipeline's shape pass:
    splits of the edges longer than :data:`REFINE_RATIO` times the size at their ends, and flips that
    open the boundary triangles' angles, whatever the tets' quality. Returns (changes, full)."""
    ring_v = np.empty(MAX_CAVITY + 2, np.int64)
    ring_t = np.empty(MAX_CAVITY + 2, np.int64)
    B = np.empty((max_ring + 2, max_ring + 2))
    K = np.zeros((max_ring + 2, max_ring + 2), np.int64)
    tris = np.empty((max_ring, 3), np.int64)
    newq = np.empty(2 * max_ring + 8)
    star = np.empty(MAX_STAR, dtype=np.int64)
    qbuf = np.empty(MAX_STAR)
    qsave = np.empty(MAX_STAR)
    fan = np.empty((MAX_FAN, 3), dtype=np.int64)
    old = np.empty((MAX_FAN, 3))
    frame = np.empty((1, 3))
    slots = np.empty(MAX_STAR, dtype=np.int64)
    key = np.empty(6)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        if split and (cnt[C_NPTS] + 2 > min(P.shape[0], Bd.BK.shape[0])
                      or free_capacity(T, cnt) < 2 * MAX_CAVITY):
            return done, True
        _boundary_edges_by_length(P, T, N, t, key, True)
        order = np.argsort(key)
        for h in range(6):
            e = order[h]
            if key[e] == np.inf:
                break
            a, b = T[t, _EDGE_I[e]], T[t, _EDGE_J[e]]
            if refine and split and not -key[e] > (REFINE_RATIO * min(Bd.size[a], Bd.size[b])) ** 2:
                break  # the edges come longest first
            if split:
                r = try_boundary_split(P, T, N, VT, VF, Q, FREE, MARK, cnt, a, b, t, qm, Bd, I, limit, max_iter, ring_v,
                                       ring_t, star, qbuf, qsave, fan, old, frame, slots, refine)
            else:
                r = try_boundary_flip(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t, qm, Bd, I, limit, max_ring, ring_v,
                                      ring_t, B, K, tris, newq, slots, star, refine)
            if r < 0:
                return done, True
            if r > 0:
                done += 1
                break
    return done, False


@kernel
def _has_triangle(T, star, ns, x, y):
    """True if a tet of ``star[:ns]`` (the star of some vertex v) holds x and y (the triangle (v, x, y))."""
    for k in range(ns):
        t = star[k]
        hx = False
        hy = False
        for i in range(4):
            hx = hx or T[t, i] == x
            hy = hy or T[t, i] == y
        if hx and hy:
            return True
    return False


@kernel
def _in_ring(ring_v, k, x):
    for i in range(k + 1):
        if ring_v[i] == x:
            return i
    return -1


@kernel
def collapse_is_manifold(T, a, b, ring_v, k, star_a, na, star_b, nb, fan_a, nfa, fan_b, nfb):
    """The link condition for merging boundary edge (a, b) (open ring ``ring_v[:k+1]``), the
    boundary closed by a virtual vertex over every boundary triangle: every vertex next to both a
    and b is a ring vertex, every triangle (a, x, y) that (b, x, y) also exists for has (x, y) a
    ring edge, and every vertex on a boundary edge with both is r_0 or r_k (Dey, Edelsbrunner, Guha
    and Nekhayev, "Topology preserving edge contraction", 1999). Otherwise the merge would glue
    faces or edges that are not the ring's and pinch the mesh."""
    for kb in range(nb):
        t = star_b[kb]
        for i in range(4):
            x = T[t, i]
            if x == b or x == a:
                continue
            ix = _in_ring(ring_v, k, x)
            if ix < 0:
                # x is next to b; it must not be next to a
                for ka in range(na):
                    u = star_a[ka]
                    if T[u, 0] == x or T[u, 1] == x or T[u, 2] == x or T[u, 3] == x:
                        return False
            for j in range(i + 1, 4):
                y = T[t, j]
                if y == b or y == a:
                    continue
                iy = _in_ring(ring_v, k, y)
                if ix >= 0 and iy >= 0 and (ix - iy == 1 or iy - ix == 1):
                    continue
                if _has_triangle(T, star_a, na, x, y):
                    return False
    # vertices on a boundary edge with both a and b (the virtual vertex's triangles)
    for fb in range(nfb):
        for i in range(3):
            x = fan_b[fb, i]
            if x == a or x == b or x == ring_v[0] or x == ring_v[k]:
                continue
            for fa in range(nfa):
                if fan_a[fa, 0] == x or fan_a[fa, 1] == x or fan_a[fa, 2] == x:
                    return False
    return True


@kernel
def try_boundary_collapse(P, T, N, VT, Q, FREE, MARK, cnt, b, a, t0, qm, Bd, I, limit, ring_v, ring_t, star_a,
                          star_b, fan_a, fan_b, newq, slots):
    """Merge boundary vertex b into its boundary neighbour a (a stays where it is): the tets around
    (a, b) go, b becomes a in the others. b must be a surface vertex, or a curve vertex and (a, b)
    an edge of its curve. Kept if the link condition holds (:func:`collapse_is_manifold`), the worst
    tet of b's star gets better and the new boundary triangles neither turn over nor leave
    ``limit``. Returns the new tets, 0, or -1 (full)."""
    BK, CV = Bd.BK, Bd.CV
    if BK[a] == B_INTERIOR:
        return 0
    c = -1  # b's other curve neighbour
    if BK[b] == B_CURVE:
        if CV[b, 0] == a:
            c = CV[b, 1]
        elif CV[b, 1] == a:
            c = CV[b, 0]
        else:
            return 0
        if c < 0 or c == a or (BK[a] == B_CURVE and (CV[a, 0] == c or CV[a, 1] == c)):
            return 0  # a curve of three vertices would close
    elif BK[b] != B_SURFACE:
        return 0
    n = edge_ring(a, b, t0, T, N, ring_v, ring_t)
    if n >= 0:
        return 0
    k = -n
    nb = gather_star(b, T, N, VT, MARK, cnt, star_b)
    na = gather_star(a, T, N, VT, MARK, cnt, star_a)
    if nb <= 0 or na <= 0 or nb > MAX_CAVITY:
        return 0
    nfb = boundary_fan(T, N, b, star_b, nb, fan_b)
    nfa = boundary_fan(T, N, a, star_a, na, fan_a)
    if nfb <= 0 or nfa <= 0:
        return 0
    if not collapse_is_manifold(T, a, b, ring_v, k, star_a, na, star_b, nb, fan_a, nfa, fan_b, nfb):
        return 0
    oldmin = np.inf
    for s in range(nb):
        oldmin = min(oldmin, Q[star_b[s]])
    new = np.empty((nb, 4), dtype=np.int64)
    nnew = 0
    for s in range(nb):
        t = star_b[s]
        if T[t, 0] == a or T[t, 1] == a or T[t, 2] == a or T[t, 3] == a:
            continue
        for i in range(4):
            new[nnew, i] = a if T[t, i] == b else T[t, i]
        q = tet_quality(P, new[nnew, 0], new[nnew, 1], new[nnew, 2], new[nnew, 3], qm)
        if not q > oldmin:
            return 0
        newq[nnew] = q
        nnew += 1
    # b's boundary triangles without a, now on a: not turned over, near the input
    for f in range(nfb):
        f0, f1, f2 = fan_b[f, 0], fan_b[f, 1], fan_b[f, 2]
        if f0 == a or f1 == a or f2 == a:
            continue
        ox, oy, oz = _normal(P, f0, f1, f2)
        f0 = a if f0 == b else f0
        f1 = a if f1 == b else f1
        f2 = a if f2 == b else f2
        nx, ny, nz = _normal(P, f0, f1, f2)
        if nx * ox + ny * oy + nz * oz <= 0.0 or not _within(P, f0, f1, f2, I, Bd.feet, limit):
            return 0
    if c >= 0 and not curve_edge_within(P, a, c, Bd, I, limit):
        return 0
    r = replace_cavity(T, N, VT, Q, FREE, MARK, cnt, star_b[:nb].copy(), nb, new, nnew, newq, slots, True)
    if r != 1:
        return -1 if r == 2 else 0
    VT[b] = -1
    BK[b] = B_INTERIOR
    if c >= 0:
        _relink(Bd, a, b, c)
        _relink(Bd, c, b, a)
    return max(nnew, 1)


@kernel
def boundary_collapse_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, tets, qm, threshold, Bd, I, limit):
    """For each tet of ``tets`` below ``threshold`` with a boundary triangle, merge the ends of the
    edges of its boundary triangles, shortest first, either way (:func:`try_boundary_collapse`),
    keeping the first that helps. Returns (collapses, full)."""
    ring_v = np.empty(MAX_CAVITY + 2, np.int64)
    ring_t = np.empty(MAX_CAVITY + 2, np.int64)
    star_a = np.empty(MAX_STAR, dtype=np.int64)
    star_b = np.empty(MAX_STAR, dtype=np.int64)
    fan_a = np.empty((MAX_FAN, 3), dtype=np.int64)
    fan_b = np.empty((MAX_FAN, 3), dtype=np.int64)
    newq = np.empty(MAX_STAR)
    slots = np.empty(MAX_STAR, dtype=np.int64)
    key = np.empty(6)
    done = 0
    for idx in range(tets.shape[0]):
        t = tets[idx]
        if T[t, 0] < 0 or not Q[t] < threshold:
            continue
        _boundary_edges_by_length(P, T, N, t, key, False)
        order = np.argsort(key)
        r = 0
        for h in range(6):
            e = order[h]
            if key[e] == np.inf:
                break
            a = T[t, _EDGE_I[e]]
            b = T[t, _EDGE_J[e]]
            r = try_boundary_collapse(P, T, N, VT, Q, FREE, MARK, cnt, b, a, t, qm, Bd, I, limit, ring_v, ring_t,
                                      star_a, star_b, fan_a, fan_b, newq, slots)
            if r == 0:
                r = try_boundary_collapse(P, T, N, VT, Q, FREE, MARK, cnt, a, b, t, qm, Bd, I, limit, ring_v, ring_t,
                                          star_a, star_b, fan_a, fan_b, newq, slots)
            if r != 0:
                break
        if r < 0:
            return done, True
        if r > 0:
            done += 1
    return done, False

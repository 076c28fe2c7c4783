"""Closest points on the *input* surface and on its curves (boundary and feature lines).

On a curved surface a smoothed vertex moves in its tangent plane and is then
projected onto the input mesh, never onto the current one, so the shape cannot
drift however many iterations run. Each vertex remembers its *foot face* (the
input face its last projection landed on); the next projection is a greedy walk
over the input faces: test every input face around the three corners of the
foot face (exact point-triangle closest point), move to the nearest, repeat
until the foot does not change. A point that moved less than an edge length
needs one or two steps, so the cost is ~15-40 point-triangle tests per vertex
and no search structure is built. Points whose walk does not settle within
``max_steps`` fall back to a k-d tree over the input face centroids (built on
first use). Curve vertices do the same over the input curve segments.

Closest point on a triangle: C. Ericson, "Real-Time Collision Detection"
(2005), sec. 5.1.5.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from meshlab_smooth.hashset import first_time
from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.surface.geometry import face_normals
from meshlab_smooth.surface.topology import vertex_stars_csr


@kernel
def closest_point_triangle(px, py, pz, V, a, b, c):  # pragma: no cover - compiled
    """Closest point to ``p`` on triangle ``(V[a], V[b], V[c])`` and its squared distance."""
    ax, ay, az = V[a, 0], V[a, 1], V[a, 2]
    abx, aby, abz = V[b, 0] - ax, V[b, 1] - ay, V[b, 2] - az
    acx, acy, acz = V[c, 0] - ax, V[c, 1] - ay, V[c, 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        qx, qy, qz = ax, ay, az
    else:
        bpx, bpy, bpz = px - V[b, 0], py - V[b, 1], pz - V[b, 2]
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        vc = d1 * d4 - d3 * d2
        if d3 >= 0.0 and d4 <= d3:
            qx, qy, qz = V[b, 0], V[b, 1], V[b, 2]
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            if d1 <= d3:  # d1 = d3 = 0: a and b coincide, the triangle is a segment
                return closest_point_on_edges(px, py, pz, V, a, b, c)
            t = d1 / (d1 - d3)
            qx, qy, qz = ax + t * abx, ay + t * aby, az + t * abz
        else:
            cpx, cpy, cpz = px - V[c, 0], py - V[c, 1], pz - V[c, 2]
            d5 = abx * cpx + aby * cpy + abz * cpz
            d6 = acx * cpx + acy * cpy + acz * cpz
            vb = d5 * d2 - d1 * d6
            va = d3 * d6 - d5 * d4
            if d6 >= 0.0 and d5 <= d6:
                qx, qy, qz = V[c, 0], V[c, 1], V[c, 2]
            elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
                if d2 <= d6:  # a and c coincide
                    return closest_point_on_edges(px, py, pz, V, a, b, c)
                t = d2 / (d2 - d6)
                qx, qy, qz = ax + t * acx, ay + t * acy, az + t * acz
            elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
                den = (d4 - d3) + (d5 - d6)
                if den <= 0.0:  # b and c coincide
                    return closest_point_on_edges(px, py, pz, V, a, b, c)
                t = (d4 - d3) / den
                qx = V[b, 0] + t * (V[c, 0] - V[b, 0])
                qy = V[b, 1] + t * (V[c, 1] - V[b, 1])
                qz = V[b, 2] + t * (V[c, 2] - V[b, 2])
            else:
                den = va + vb + vc
                if den == 0.0:  # collinear corners: the triangle is its longest edge
                    return closest_point_on_edges(px, py, pz, V, a, b, c)
                v = vb / den
                w = vc / den
                qx = ax + abx * v + acx * w
                qy = ay + aby * v + acy * w
                qz = az + abz * v + acz * w
    dx, dy, dz = px - qx, py - qy, pz - qz
    return qx, qy, qz, dx * dx + dy * dy + dz * dz


@kernel
def closest_point_segment(px, py, pz, V, a, b):  # pragma: no cover - compiled
    """Closest point to ``p`` on segment ``V[a]-V[b]`` and its squared distance."""
    ax, ay, az = V[a, 0], V[a, 1], V[a, 2]
    ux, uy, uz = V[b, 0] - ax, V[b, 1] - ay, V[b, 2] - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0
    if uu > 0.0:
        t = ((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / uu
        t = min(1.0, max(0.0, t))
    qx, qy, qz = ax + t * ux, ay + t * uy, az + t * uz
    dx, dy, dz = px - qx, py - qy, pz - qz
    return qx, qy, qz, dx * dx + dy * dy + dz * dz


@kernel
def closest_point_on_edges(px, py, pz, V, a, b, c):  # pragma: no cover - compiled
    """Closest point to ``p`` on the three edges of triangle ``(V[a], V[b], V[c])`` and its squared
    distance: the closest point of a degenerate (zero-area) triangle."""
    qx, qy, qz, best = closest_point_segment(px, py, pz, V, a, b)
    x, y, z, d2 = closest_point_segment(px, py, pz, V, b, c)
    if d2 < best:
        qx, qy, qz, best = x, y, z, d2
    x, y, z, d2 = closest_point_segment(px, py, pz, V, c, a)
    if d2 < best:
        qx, qy, qz, best = x, y, z, d2
    return qx, qy, qz, best


@kernel
def walk_to_surface_nb(px, py, pz, foot, V0, F0, vptr, vidx, max_steps):  # pragma: no cover - compiled
    """Greedy walk from input face ``foot`` to the closest input face of point ``p``.

    Returns ``(qx, qy, qz, d2, foot, settled)``.
    """
    f = foot
    qx, qy, qz, best = closest_point_triangle(px, py, pz, V0, F0[f, 0], F0[f, 1], F0[f, 2])
    for _ in range(max_steps):
        nf = f
        for k in range(3):
            v = F0[f, k]
            for t in range(vptr[v], vptr[v + 1]):
                g = vidx[t]
                if g == f:
                    continue
                # a face around an earlier corner of f was tested already
                seen = False
                for k2 in range(k):
                    w = F0[f, k2]
                    if F0[g, 0] == w or F0[g, 1] == w or F0[g, 2] == w:
                        seen = True
                        break
                if seen:
                    continue
                x, y, z, d = closest_point_triangle(px, py, pz, V0, F0[g, 0], F0[g, 1], F0[g, 2])
                if d < best:
                    best = d
                    nf = g
                    qx, qy, qz = x, y, z
        if nf == f:
            return qx, qy, qz, best, f, True
        f = nf
    return qx, qy, qz, best, f, False


@kernel
def walk_to_curve_nb(px, py, pz, seg, V0, S, sptr, sidx, through, max_steps):  # pragma: no cover - compiled
    """Greedy walk along input curve segments ``S`` from segment ``seg``; like :func:`walk_to_surface_nb`.

    The walk passes from a segment to the next only through vertices with ``through``
    set (sliding vertices), so it never turns a corner onto another curve.
    """
    s = seg
    qx, qy, qz, best = closest_point_segment(px, py, pz, V0, S[s, 0], S[s, 1])
    for _ in range(max_steps):
        ns = s
        for k in range(2):
            v = S[s, k]
            if not through[v]:
                continue
            for t in range(sptr[v], sptr[v + 1]):
                g = sidx[t]
                if g == s:
                    continue
                x, y, z, d = closest_point_segment(px, py, pz, V0, S[g, 0], S[g, 1])
                if d < best:
                    best = d
                    ns = g
                    qx, qy, qz = x, y, z
        if ns == s:
            return qx, qy, qz, best, s, True
        s = ns
    return qx, qy, qz, best, s, False


@kernel(parallel=True)
def _project_many_nb(P, start, I, curve, max_steps, Q, out, settled, d2):  # pragma: no cover - compiled
    """Walk every point ``P[k]`` from input face ``start[k]`` (from curve segment ``start[k]`` if
    ``curve``) over the input ``I`` (:class:`InputArrays`): closest points into ``Q``, the faces
    (segments) reached into ``out``, whether the walk settled, squared distances into ``d2``
    (independent walks: in parallel)."""
    for k in prange(P.shape[0]):
        if curve:
            x, y, z, d, e, ok = walk_to_curve_nb(P[k, 0], P[k, 1], P[k, 2], start[k], I.V0, I.S, I.sptr, I.sidx,
                                                 I.through, max_steps)
        else:
            x, y, z, d, e, ok = walk_to_surface_nb(P[k, 0], P[k, 1], P[k, 2], start[k], I.V0, I.F0, I.vptr, I.vidx,
                                                   max_steps)
        Q[k, 0] = x
        Q[k, 1] = y
        Q[k, 2] = z
        out[k] = e
        settled[k] = ok
        d2[k] = d


#: barycentric weights of the points where a face's distance to the input is sampled:
#: centroid, edge midpoints, and the midpoints between the centroid and each corner
SAMPLE_WEIGHTS = np.array([[1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5],
                           [2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


#: most input faces one triangle's distance check visits (the faces around the corners of the input
#: faces under its corners, grown over the input vertices and edges under it)
RING_CAPACITY = 512

#: input vertices whose projection is outside a triangle by less than this (in barycentric
#: coordinates) are sampled at the nearest point of the triangle's edge
EDGE_BAND = 0.25

#: a bounded check counts a sample's upper bound (its distance to a nearby input face) without walking
#: to the input only when the bound is within this share of the limit; above it the sample walks for
#: its distance. The value a check returns is what later moves are measured against (a face within
#: ``limit - (its largest corner move)`` needs no check, :mod:`meshlab_smooth.smoothing.framework`):
#: bounds just under the limit left no slack, and nearly every moved face was checked again each sweep
CERTIFY_SHARE = 0.25


@kernel
def face_distance_nb(P, a, b, c, foot, feet_b, feet_c, V0, F0, vptr, vidx, limit, max_steps,
                     two_sided):  # pragma: no cover - compiled
    """Largest distance to the input of the sample points of triangle ``(P[a], P[b], P[c])``.

    Samples: the 7 points of :data:`SAMPLE_WEIGHTS`; then, over the input faces
    around the corners of the input faces ``foot``, ``feet_b``, ``feet_c`` under
    the triangle's corners (-1: none): the feet on the triangle of their
    vertices (or the nearest point of an edge for a vertex just outside it,
    within :data:`EDGE_BAND` in barycentric coordinates), and the points where
    the triangle's edges cross their edges seen along the triangle's normal.
    The input's own creases and corners are where a flat triangle over it is
    farthest from it, and fixed barycentric samples miss them.

    ``two_sided``: an input vertex over the triangle (its foot inside it, or just
    outside it over a ridge, :data:`RIDGE_OFFSET_ANGLE`), an input crease point
    over an edge and a corner of the triangle over an input face (at a fold of the
    input, not over its own foot) count their offset from the triangle, which bounds
    both their distance to the result and that of the triangle's point to the input (input
    faces facing away, the far side of a thin part, are sampled from the triangle's
    side only). The input faces visited start around the corners of the input faces
    under the triangle's corners and grow over the input vertices under it or near it
    (within :data:`EDGE_BAND`) and over the input edges that pass under its edges.
    Without it only the distance of the triangle's points to the input is sampled, and
    the input's bumps under a triangle may be farther from the result
    (by up to ~1.6x on coarse inputs). Walks start at input face ``foot`` (0 is
    returned if ``foot`` < 0).

    With ``limit`` > 0 this is a check, made cheap by upper bounds: a sample
    whose distance to the input faces under the corners (or, for an input
    vertex's foot, to that vertex) is within :data:`CERTIFY_SHARE` of the limit
    needs no walk, and that bound is what is counted; it stops at, and returns,
    the first value over ``limit``. The result is then an upper bound of the
    sampled distance.
    """
    if foot < 0:
        return 0.0
    lim2 = limit * limit
    # upper bounds within acc2 are counted as they are (:data:`CERTIFY_SHARE`)
    acc2 = lim2 * CERTIFY_SHARE * CERTIFY_SHARE
    worst = 0.0
    f = foot
    for s in range(7):
        wa, wb, wc = SAMPLE_WEIGHTS[s, 0], SAMPLE_WEIGHTS[s, 1], SAMPLE_WEIGHTS[s, 2]
        px = wa * P[a, 0] + wb * P[b, 0] + wc * P[c, 0]
        py = wa * P[a, 1] + wb * P[b, 1] + wc * P[c, 1]
        pz = wa * P[a, 2] + wb * P[b, 2] + wc * P[c, 2]
        if limit > 0.0:
            # an upper bound first: the distance to the input faces under the corners
            ub = np.inf
            for g in (foot, feet_b, feet_c):
                if g >= 0:
                    _, _, _, d2 = closest_point_triangle(px, py, pz, V0, F0[g, 0], F0[g, 1], F0[g, 2])
                    if d2 < ub:
                        ub = d2
                        f = g
            if ub <= acc2:
                worst = max(worst, ub)
                continue
        _, _, _, d2, f, _ = walk_to_surface_nb(px, py, pz, f, V0, F0, vptr, vidx, max_steps)
        if limit > 0.0:
            d2 = min(d2, ub)  # the walk ends in a local minimum: never count more than the bound
        worst = max(worst, d2)
        if limit > 0.0 and d2 > lim2:
            return math.sqrt(worst)
    # input vertices under the triangle
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    uu = ux * ux + uy * uy + uz * uz
    uw = ux * wx + uy * wy + uz * wz
    ww = wx * wx + wy * wy + wz * wz
    den = uu * ww - uw * uw
    if den <= 0.0:
        return math.sqrt(worst)
    # the triangle's unit normal: an input crease is crossed where it passes over it along it
    tnx, tny, tnz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    tl = math.sqrt(tnx * tnx + tny * tny + tnz * tnz)
    tnx, tny, tnz = tnx / tl, tny / tl, tnz / tl
    # the input faces around the corners of the input faces under the triangle's corners
    rings = np.empty(RING_CAPACITY, np.int64)
    seen = np.full(_SEEN_SIZE, -1, np.int64)
    # the input vertices (key 2 q + same_side) and edges (2 n + 2 (lo n + hi) + same_side) sampled
    # already: each once from each side
    sampled = np.full(2 * _SEEN_SIZE, -1, np.int64)
    nv0 = V0.shape[0]
    ns = 0
    # barycentric coordinates (alpha, beta, gamma) of the corners of one input face seen along the normal
    bary = np.empty((3, 3))
    nr = 0
    for k in range(3):
        g0 = foot if k == 0 else (feet_b if k == 1 else feet_c)
        if g0 < 0:
            continue
        for j in range(3):
            nr = _add_faces_around(F0[g0, j], vptr, vidx, rings, nr, seen)
    bounded = limit > 0.0
    r = 0
    while r < nr:
        g = rings[r]
        r += 1
        # two-sided: does input face g face the way the triangle does (not the far side of a thin part)?
        g0, g1, g2 = F0[g, 0], F0[g, 1], F0[g, 2]
        gux, guy, guz = V0[g1, 0] - V0[g0, 0], V0[g1, 1] - V0[g0, 1], V0[g1, 2] - V0[g0, 2]
        gwx, gwy, gwz = V0[g2, 0] - V0[g0, 0], V0[g2, 1] - V0[g0, 1], V0[g2, 2] - V0[g0, 2]
        same_side = two_sided and ((guy * gwz - guz * gwy) * tnx + (guz * gwx - gux * gwz) * tny
                                   + (gux * gwy - guy * gwx) * tnz) > 0.0
        for i in range(3):
            q = F0[g, i]
            qx, qy, qz = V0[q, 0] - P[a, 0], V0[q, 1] - P[a, 1], V0[q, 2] - P[a, 2]
            du = qx * ux + qy * uy + qz * uz
            dw = qx * wx + qy * wy + qz * wz
            bary[i, 1] = (ww * du - uw * dw) / den
            bary[i, 2] = (uu * dw - uw * du) / den
            bary[i, 0] = 1.0 - bary[i, 1] - bary[i, 2]
        if same_side:
            # 0. a corner of the triangle over input face g (seen along the normal): with the input
            #    vertices over the triangle and the crossings of the edges below, the corners of the
            #    overlay of g and the triangle, where their offset is largest (at a fold of the input
            #    the corner's own foot is not the input under it)
            d2 = _corners_over_face(P, a, b, c, V0, g0, g1, g2, bary)
            worst = max(worst, d2)
            if bounded and d2 > lim2:
                return math.sqrt(worst)
        for i in range(3):
            q = F0[g, i]
            alpha, beta, gamma = bary[i, 0], bary[i, 1], bary[i, 2]
            # 1. the input vertex q: its foot on the triangle, or the nearest point of
            #    the nearest edge if it lies just outside (creases and corners of the input)
            near = min(alpha, beta, gamma) > -EDGE_BAND
            if near:
                near, ns = first_time(2 * q + (1 if same_side else 0), sampled, ns)
            if near and two_sided:
                # the input under a large triangle reaches past the rings of its corners: grow them
                # (through the vertices under it or near it here, the edges passing under its edges below)
                nr = _add_faces_around(q, vptr, vidx, rings, nr, seen)
            if near:
                inside = True
                if alpha > 0.0 and beta > 0.0 and gamma > 0.0:
                    px = P[a, 0] + beta * ux + gamma * wx
                    py = P[a, 1] + beta * uy + gamma * wy
                    pz = P[a, 2] + beta * uz + gamma * wz
                else:
                    if alpha <= beta and alpha <= gamma:
                        e0, e1 = b, c
                    elif beta <= gamma:
                        e0, e1 = c, a
                    else:
                        e0, e1 = a, b
                    ex, ey, ez = P[e1, 0] - P[e0, 0], P[e1, 1] - P[e0, 1], P[e1, 2] - P[e0, 2]
                    ee = ex * ex + ey * ey + ez * ez
                    tt = -1.0
                    if ee > 0.0:
                        tt = ((V0[q, 0] - P[e0, 0]) * ex + (V0[q, 1] - P[e0, 1]) * ey
                              + (V0[q, 2] - P[e0, 2]) * ez) / ee
                    inside = 0.0 < tt < 1.0
                    px, py, pz = P[e0, 0] + tt * ex, P[e0, 1] + tt * ey, P[e0, 2] + tt * ez
                if inside and same_side and (alpha > 0.0 and beta > 0.0 and gamma > 0.0
                                             or _offset_along_normal(V0[q, 0] - px, V0[q, 1] - py,
                                                                     V0[q, 2] - pz, tnx, tny, tnz)):
                    # both ways at once: |q - p| >= the distance of q to the result and of p to the input
                    d2 = (V0[q, 0] - px) ** 2 + (V0[q, 1] - py) ** 2 + (V0[q, 2] - pz) ** 2
                    worst = max(worst, d2)
                    if bounded and d2 > lim2:
                        return math.sqrt(worst)
                elif inside:
                    d2, f = _sample_distance(px, py, pz, V0[q, 0], V0[q, 1], V0[q, 2], f, g, foot, feet_b,
                                             feet_c, V0, F0, vptr, vidx, acc2, bounded, max_steps)
                    worst = max(worst, d2)
                    if bounded and d2 > lim2:
                        return math.sqrt(worst)
            # 2. where an edge of the triangle passes under or over the input edge q-q2 (an
            #    input crease), seen along the triangle's normal: where the barycentric coordinate
            #    that is zero on that edge changes sign along q-q2; each input edge once from each side
            i2 = (i + 1) % 3
            q2 = F0[g, i2]
            edge_key = 2 * nv0 + 2 * (min(q, q2) * nv0 + max(q, q2)) + (1 if same_side else 0)
            fresh, ns = first_time(edge_key, sampled, ns)
            if not fresh:
                continue
            for e in range(3):
                # triangle edge e runs from corner e to corner e + 1; coordinate e + 2 is zero on it
                j1 = (e + 1) % 3
                z = (e + 2) % 3
                z1, z2 = bary[i, z], bary[i2, z]
                if not ((z1 > 0.0 and z2 < 0.0) or (z1 < 0.0 and z2 > 0.0)):
                    continue
                t = z1 / (z1 - z2)
                s = bary[i, j1] + t * (bary[i2, j1] - bary[i, j1])  # along the triangle's edge
                if s <= 0.0 or s >= 1.0:
                    continue
                if two_sided:
                    # the input passes under the triangle's edge here: what lies under the triangle
                    # beyond it is reached through this edge even where no input vertex is near
                    nr = _add_faces_around(q, vptr, vidx, rings, nr, seen)
                    nr = _add_faces_around(q2, vptr, vidx, rings, nr, seen)
                e0 = a if e == 0 else (b if e == 1 else c)
                e1 = b if e == 0 else (c if e == 1 else a)
                px = P[e0, 0] + s * (P[e1, 0] - P[e0, 0])
                py = P[e0, 1] + s * (P[e1, 1] - P[e0, 1])
                pz = P[e0, 2] + s * (P[e1, 2] - P[e0, 2])
                sx = V0[q, 0] + t * (V0[q2, 0] - V0[q, 0])
                sy = V0[q, 1] + t * (V0[q2, 1] - V0[q, 1])
                sz = V0[q, 2] + t * (V0[q2, 2] - V0[q, 2])
                if same_side:
                    # the input's crease point over the edge: |s - p| bounds both ways
                    d2 = (sx - px) ** 2 + (sy - py) ** 2 + (sz - pz) ** 2
                else:
                    d2, f = _sample_distance(px, py, pz, sx, sy, sz, f, g, foot, feet_b, feet_c, V0, F0, vptr,
                                             vidx, acc2, bounded, max_steps)
                worst = max(worst, d2)
                if bounded and d2 > lim2:
                    return math.sqrt(worst)
    return math.sqrt(worst)


@kernel
def _corners_over_face(P, a, b, c, V0, g0, g1, g2, bary):  # pragma: no cover - compiled
    """Largest squared offset between a corner of triangle ``(P[a], P[b], P[c])`` and the point of
    input face ``(V0[g0], V0[g1], V0[g2])`` under it, seen along the triangle's normal (0 if no
    corner is over the face); ``bary``: the face's corners in the triangle's barycentric
    coordinates (rows alpha, beta, gamma)."""
    # the face's corners in the (beta, gamma) plane, where the triangle's corners are (0, 0), (1, 0), (0, 1)
    x0, y0 = bary[0, 1], bary[0, 2]
    x1, y1 = bary[1, 1] - x0, bary[1, 2] - y0
    x2, y2 = bary[2, 1] - x0, bary[2, 2] - y0
    den = x1 * y2 - x2 * y1
    worst = 0.0
    if den == 0.0:
        return worst
    for k in range(3):
        ox = (1.0 if k == 1 else 0.0) - x0
        oy = (1.0 if k == 2 else 0.0) - y0
        l1 = (ox * y2 - x2 * oy) / den
        l2 = (x1 * oy - ox * y1) / den
        l0 = 1.0 - l1 - l2
        if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
            continue
        v = a if k == 0 else (b if k == 1 else c)
        d2 = 0.0
        for x in range(3):
            e = l0 * V0[g0, x] + l1 * V0[g1, x] + l2 * V0[g2, x] - P[v, x]
            d2 += e * e
        worst = max(worst, d2)
    return worst


#: slots of the hash set of the input faces in a ring (a power of two, twice the capacity: short probes)
_SEEN_SIZE = 2 * RING_CAPACITY


@kernel
def _add_faces_around(u, vptr, vidx, rings, nr, seen):  # pragma: no cover - compiled
    """Append the input faces around vertex ``u`` not yet in ``rings[:nr]`` (up to its capacity);
    returns the new count. ``seen`` is the hash set of ``rings[:nr]`` (:func:`first_time`): a large
    triangle over a fine input meets a thousand input vertices, and a linear scan of the ring for
    each of their faces made the check quadratic."""
    for t in range(vptr[u], vptr[u + 1]):
        if nr >= rings.shape[0]:
            break
        new, count = first_time(vidx[t], seen, nr)
        if new and count > nr:
            rings[nr] = vidx[t]
            nr = count
    return nr


@kernel
def _sample_distance(px, py, pz, sx, sy, sz, f, g, fa, fb, fc, V0, F0, vptr, vidx, acc2, bounded,
                     max_steps):  # pragma: no cover - compiled
    """Squared distance of ``p`` to the input; returns it and the last foot.

    ``bounded``: if an upper bound (``|p - s|^2`` for a point ``s`` of the input,
    or the distance to input face ``g`` or to the faces ``fa, fb, fc`` under the
    triangle's corners) is within ``acc2``, that bound is returned instead; the walk's
    result is never counted above it.
    """
    ub = np.inf
    if bounded:
        ub = (sx - px) ** 2 + (sy - py) ** 2 + (sz - pz) ** 2
        if ub <= acc2:
            return ub, f
        for h in (g, fa, fb, fc):
            if h >= 0:
                _, _, _, d2 = closest_point_triangle(px, py, pz, V0, F0[h, 0], F0[h, 1], F0[h, 2])
                if d2 < ub:
                    ub = d2
                    f = h
        if ub <= acc2:
            return ub, f
    _, _, _, d2, f, _ = walk_to_surface_nb(px, py, pz, f, V0, F0, vptr, vidx, max_steps)
    return min(d2, ub), f


#: an input vertex just outside a triangle (within :data:`EDGE_BAND`) counts its distance to the
#: triangle's edge as its distance to the result when that offset is within this angle of the
#: triangle's normal: it lies over a ridge of the result (no neighbour is under it) rather than
#: beside the triangle in its plane (where the neighbour across the edge covers it)
RIDGE_OFFSET_ANGLE = 35.0
_RIDGE_COS2 = math.cos(math.radians(RIDGE_OFFSET_ANGLE)) ** 2


@kernel
def _offset_along_normal(dx, dy, dz, nx, ny, nz):  # pragma: no cover - compiled
    """True if offset ``d`` is within :data:`RIDGE_OFFSET_ANGLE` of the unit normal ``n`` (either way)."""
    h = dx * nx + dy * ny + dz * nz
    return h * h >= _RIDGE_COS2 * (dx * dx + dy * dy + dz * dz)


@kernel
def face_far_nb(P, a, b, c, fa, fb, fc, V0, F0, vptr, vidx, limit, max_steps, two_sided):  # pragma: no cover
    """True if a sample point of triangle ``(P[a], P[b], P[c])`` (input faces ``fa, fb, fc`` under its
    corners) is farther than ``limit`` from the input (:func:`face_distance_nb`)."""
    return face_distance_nb(P, a, b, c, fa, fb, fc, V0, F0, vptr, vidx, limit, max_steps, two_sided) > limit


@kernel(parallel=True)
def faces_distance_nb(P, F, faces, feet, V0, F0, vptr, vidx, limit, max_steps,
                      two_sided):  # pragma: no cover - compiled
    """(k,) :func:`face_distance_nb` of every face id in ``faces``, walking from the foot of its first corner
    (in parallel)."""
    out = np.zeros(faces.shape[0])
    for t in prange(faces.shape[0]):
        f = faces[t]
        out[t] = face_distance_nb(P, F[f, 0], F[f, 1], F[f, 2], feet[F[f, 0]], feet[F[f, 1]], feet[F[f, 2]],
                                  V0, F0, vptr, vidx, limit, max_steps, two_sided)
    return out


@kernel
def _min_distance_nb(P, best, ptr, idx, V0, F0):  # pragma: no cover - compiled
    """min(best, exact distance to the candidate faces ``idx[ptr[k]:ptr[k+1]]``) for every point."""
    out = best.copy()
    for k in range(P.shape[0]):
        b2 = out[k] * out[k]
        for t in range(ptr[k], ptr[k + 1]):
            f = idx[t]
            _, _, _, d2 = closest_point_triangle(P[k, 0], P[k, 1], P[k, 2], V0, F0[f, 0], F0[f, 1], F0[f, 2])
            if d2 < b2:
                b2 = d2
        out[k] = math.sqrt(b2)
    return out


class InputArrays(NamedTuple):
    """The input surface and its curves as the one-vertex kernels read them (one argument)."""

    V0: np.ndarray  #: (n, 3) input positions
    F0: np.ndarray  #: (m, 3) input faces
    vptr: np.ndarray  #: CSR of the input faces around each input vertex
    vidx: np.ndarray
    S: np.ndarray  #: (k, 2) curve segments
    sptr: np.ndarray  #: CSR of the segments at each input vertex
    sidx: np.ndarray
    through: np.ndarray  #: (n,) bool, vertices a curve walk may pass
    max_steps: int  #: walk steps before giving up
    two_sided: bool  #: distance checks bound both ways (:func:`face_distance_nb`)


class DistanceGuard(NamedTuple):
    """What the flip kernels need to keep new triangles near the input (one argument)."""

    V0: np.ndarray
    F0: np.ndarray
    vptr: np.ndarray
    vidx: np.ndarray
    feet: np.ndarray  #: (n,) the input face under every current vertex
    limit: float  #: largest distance; <= 0: no guard
    max_steps: int
    two_sided: bool


def no_distance_guard(n_vertices: int) -> DistanceGuard:
    """A :class:`DistanceGuard` that never refuses (limit -1) for a mesh of ``n_vertices``."""
    return DistanceGuard(np.zeros((1, 3)), np.zeros((1, 3), dtype=np.int64), np.zeros(2, dtype=np.int64),
                         np.zeros(1, dtype=np.int64), np.full(n_vertices, -1, dtype=np.int64), -1.0, 0, True)


class InputSurface:
    """The input mesh as a projection target (positions and faces are copied).

    Parameters
    ----------
    vertices : (n, 3) array
        Input positions.
    faces : (m, 3) int array
        Input faces.
    curve_edges : (k, 2) int array or None, default None
        Input vertex pairs of the curve segments (boundary / feature edges) that
        sliding vertices are projected onto.
    curve_through : (n,) bool array or None, default None
        Vertices a curve walk may pass through (the sliding ones; default: those on
        exactly two curve segments).
    max_steps : int, default 8
        Walk steps before falling back to the k-d tree.
    two_sided : bool, default True
        Distance checks bound the distance both ways, the input's points under a face to the
        face too (:func:`face_distance_nb`); False: from the face's side only.
    """

    def __init__(self, vertices, faces, curve_edges=None, curve_through=None, max_steps: int = 8,
                 two_sided: bool = True):
        self.V0 = np.ascontiguousarray(vertices, dtype=np.float64).copy()
        self.F0 = np.ascontiguousarray(faces, dtype=np.int64).copy()
        n = self.V0.shape[0]
        self.vptr, self.vidx = vertex_stars_csr(self.F0, n)
        self.max_steps = int(max_steps)
        self.two_sided = bool(two_sided)
        if curve_edges is None:
            curve_edges = np.zeros((0, 2), dtype=np.int64)
        self.S = np.ascontiguousarray(curve_edges, dtype=np.int64).reshape(-1, 2)
        flat = self.S.reshape(-1)
        order = np.argsort(flat, kind="stable")
        self.sptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(flat, minlength=n), out=self.sptr[1:])
        self.sidx = (order // 2).astype(np.int64)
        if curve_through is None:
            curve_through = np.diff(self.sptr) == 2
        self.through = np.ascontiguousarray(curve_through, dtype=np.bool_)
        self._tree = None
        self._face_normals = None
        self._groups = None

    @property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals of the input faces."""
        if self._face_normals is None:
            self._face_normals = face_normals(self.V0, self.F0)
        return self._face_normals

    def guard(self, feet: np.ndarray, max_distance: float | None) -> DistanceGuard:
        """The flip kernels' distance guard: within ``max_distance`` (None: no guard) of this surface,
        with ``feet`` (updated in place by the caller) the input faces under the current vertices."""
        return DistanceGuard(self.V0, self.F0, self.vptr, self.vidx, feet,
                             -1.0 if max_distance is None else float(max_distance), self.max_steps, self.two_sided)

    @property
    def arrays(self) -> InputArrays:
        """This surface and its curves as one argument of the one-vertex kernels."""
        return InputArrays(self.V0, self.F0, self.vptr, self.vidx, self.S, self.sptr, self.sidx, self.through,
                           self.max_steps, self.two_sided)

    def faces_distance(self, P: np.ndarray, F: np.ndarray, faces: np.ndarray, feet: np.ndarray,
                       limit: float = -1.0) -> np.ndarray:
        """(k,) sampled distance to the input of faces ``faces`` of ``(P, F)`` (:func:`face_distance_nb`;
        with ``limit`` > 0 a value over the limit may be the first one found); ``feet`` are the input
        faces under the vertices of ``P``."""
        return faces_distance_nb(np.ascontiguousarray(P), F, np.ascontiguousarray(faces, dtype=np.int64), feet,
                                 self.V0, self.F0, self.vptr, self.vidx, float(limit), self.max_steps,
                                 self.two_sided)

    def initial_feet(self) -> np.ndarray:
        """(n,) one input face incident to every input vertex (-1 if unreferenced)."""
        n = self.V0.shape[0]
        feet = np.full(n, -1, dtype=np.int64)
        has = np.diff(self.vptr) > 0
        feet[has] = self.vidx[self.vptr[:-1][has]]
        return feet

    def initial_segments(self) -> np.ndarray:
        """(n,) one curve segment at every input vertex (-1 if none)."""
        n = self.V0.shape[0]
        segs = np.full(n, -1, dtype=np.int64)
        has = np.diff(self.sptr) > 0
        segs[has] = self.sidx[self.sptr[:-1][has]]
        return segs

    def _tree_query(self, P: np.ndarray, k: int = 12) -> np.ndarray:
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.V0[self.F0].mean(axis=1))
        k = min(k, self.F0.shape[0])
        _, idx = self._tree.query(P, k=k)
        return np.asarray(idx).reshape(len(P), k)

    def project(self, P: np.ndarray, feet: np.ndarray):
        """Closest points on the input surface of points ``P`` (k, 3), walking from input faces ``feet`` (k,).

        Returns ``(Q, new_feet, dist)``.
        """
        P = np.ascontiguousarray(P, dtype=np.float64)
        if P.shape[0] == 0:
            return np.empty((0, 3)), np.empty(0, dtype=np.int64), np.empty(0)
        Q, nf, ok, d2 = self._walk(P, feet, False, self.max_steps)
        bad = np.flatnonzero(~ok)
        if bad.size:
            # restart the walk from the best of the nearest input face centroids
            cand = self._tree_query(P[bad])
            best = cand[:, 0].copy()
            bestd = np.full(bad.size, np.inf)
            for c in range(cand.shape[1]):
                _, _, _, dc = self._walk(P[bad], cand[:, c], False, 0)
                better = dc < bestd
                best[better] = cand[better, c]
                bestd[better] = dc[better]
            Qb, fb, _, db = self._walk(P[bad], best, False, 4 * self.max_steps)
            take = db < d2[bad]
            Q[bad[take]] = Qb[take]
            nf[bad[take]] = fb[take]
            d2[bad[take]] = db[take]
        return Q, nf, np.sqrt(d2)

    def distances(self, P: np.ndarray, starts: int = 4) -> np.ndarray:
        """(k,) exact distance of every point of ``P`` (k, 3) to this surface.

        Each point first walks from the faces around its ``starts`` nearest input vertices (k-d
        tree); the closest result bounds the distance from above. A greedy walk can stop on the
        wrong side of a thin part (a CAD plate's top face seen from the bottom), so every face
        that may still be closer is then tested too: faces are grouped by the radius of their
        bounding sphere (powers of two) and a face is a candidate when its centroid is within
        the bound plus its group's radius.
        """
        from scipy.spatial import cKDTree

        P = np.ascontiguousarray(P, dtype=np.float64)
        if P.shape[0] == 0:
            return np.empty(0)
        k = min(int(starts), self.V0.shape[0])
        _, near = cKDTree(self.V0).query(P, k=k)
        near = np.asarray(near).reshape(len(P), k)
        feet = self.initial_feet()
        best = np.full(len(P), np.inf)
        for c in range(k):
            _, _, d = self.project(P, feet[near[:, c]])
            best = np.minimum(best, d)
        for faces, tree, radius in self._radius_groups():
            for lo in range(0, len(P), 65536):  # chunks bound the candidate lists' memory
                chunk = slice(lo, lo + 65536)
                lists = tree.query_ball_point(P[chunk], best[chunk] + radius)
                counts = np.fromiter((len(x) for x in lists), np.int64, len(lists))
                if counts.sum() == 0:
                    continue
                ptr = np.zeros(len(lists) + 1, np.int64)
                np.cumsum(counts, out=ptr[1:])
                idx = faces[np.fromiter((i for x in lists for i in x), np.int64, int(ptr[-1]))]
                best[chunk] = _min_distance_nb(P[chunk], best[chunk], ptr, idx, self.V0, self.F0)
        return best

    def _radius_groups(self):
        """[(faces, centroid tree, radius bound)] of the input faces grouped by bounding radius."""
        if self._groups is None:
            from scipy.spatial import cKDTree

            cen = self.V0[self.F0].mean(axis=1)
            rad = np.linalg.norm(self.V0[self.F0] - cen[:, None, :], axis=2).max(axis=1)
            exp = np.ceil(np.log2(np.maximum(rad, np.finfo(float).tiny))).astype(np.int64)
            self._groups = []
            for e in np.unique(exp):
                faces = np.flatnonzero(exp == e).astype(np.int64)
                self._groups.append((faces, cKDTree(cen[faces]), float(np.ldexp(1.0, int(e)))))
        return self._groups

    def project_curve(self, P: np.ndarray, segs: np.ndarray):
        """Closest points on the input curves of points ``P``, walking from segments ``segs``.

        Returns ``(Q, new_segs, dist)``. A sliding vertex stays on its own curve.
        """
        Q, ns, _, d2 = self._walk(np.ascontiguousarray(P, dtype=np.float64), segs, True, 8 * self.max_steps)
        return Q, ns, np.sqrt(d2)

    def _walk(self, P: np.ndarray, start: np.ndarray, curve: bool, max_steps: int):
        """``(Q, reached, settled, d2)`` of :func:`_project_many_nb` for the points ``P`` (k, 3)."""
        k = P.shape[0]
        Q = np.empty((k, 3))
        out = np.empty(k, dtype=np.int64)
        settled = np.empty(k, dtype=np.bool_)
        d2 = np.empty(k)
        if k:
            _project_many_nb(P, np.ascontiguousarray(start, dtype=np.int64), self.arrays, bool(curve),
                             int(max_steps), Q, out, settled, d2)
        return Q, out, settled, d2

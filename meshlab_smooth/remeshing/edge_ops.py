"""The split and collapse passes of quality remeshing, over an
:class:`~meshlab_smooth.surface.operators.EditableMesh`.

Every vertex carries how it may move (``kind``: FREE, SLIDE along a boundary or feature curve,
FIXED corner), its target edge length ``h``, the input face under it (``feet``) and, on a curve,
the input curve segment under it (``segs``). Curve edges are the locked half-edges (features) and
the boundary.

* :func:`split_pass_nb` splits every edge longer than ``hi`` times its target length. The new
  point is the edge's midpoint moved to the closest point of the input surface, or of the input
  curve for a curve edge (so curves stay exact); a split whose new faces would be folded,
  inverted or nearly degenerate is skipped.
* :func:`collapse_pass_nb` collapses every edge shorter than ``lo`` times its target length into
  one of its ends, which stays where it is (or, where neither end can stay and both are FREE, at
  the edge's midpoint on the input surface):
  a FREE vertex into any neighbour, a SLIDE vertex only
  along its curve and only while the new curve edge stays within ``curve_tol`` of the input curve;
  FIXED vertices never go. The collapse must keep the surface's topology and every face usable
  (:func:`~meshlab_smooth.surface.operators.collapse_ok_nb`), make no edge longer than ``hi``
  times its target, not lower the smallest angle of the faces it changes, and (with a limit) keep
  every changed face within the limit of the input surface.

After M. Botsch and L. Kobbelt, "A remeshing approach to multiresolution modeling", SGP 2004
(split long edges at 4/3 and collapse short ones at 4/5 of the target length), with H. Hoppe
et al., "Mesh optimization", SIGGRAPH 1993 for the operators.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.features import FIXED, FREE, SLIDE
from meshlab_smooth.surface.geometry import NEAR_DEGENERATE_REL_TOL, sin_min_angle_nb
from meshlab_smooth.surface.operators import MAX_STAR, collapse_edge_nb, split_edge_nb
from meshlab_smooth.surface.projection import face_far_nb, walk_to_curve_nb, walk_to_surface_nb
from meshlab_smooth.surface.topology import find_half_edge_nb, local_index, star_nb


#: a split's new faces keep at least this share of the split face's smallest-angle sine (halving
#: an angle keeps about half of it)
SPLIT_QUALITY_FLOOR = 0.25
#: a collapse may lower the smallest angle of the faces it changes, but not below this sine
#: (about 15 degrees; the smoothing that follows raises it) nor below the smallest there was
COLLAPSE_QUALITY_FLOOR = math.sin(math.radians(15.0))


@kernel
def _len2(V, a, b):  # pragma: no cover - compiled
    dx, dy, dz = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
    return dx * dx + dy * dy + dz * dz


@kernel
def _tri_ok(V, a, b, c, rx, ry, rz, cos_ref):  # pragma: no cover - compiled
    """Face (a, b, c) is not nearly degenerate and within acos(cos_ref) of the unit normal r."""
    ux, uy, uz = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
    wx, wy, wz = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    ta = math.sqrt(cx * cx + cy * cy + cz * cz)
    l2 = max(ux * ux + uy * uy + uz * uz, wx * wx + wy * wy + wz * wz,
             (wx - ux) ** 2 + (wy - uy) ** 2 + (wz - uz) ** 2)
    if ta <= NEAR_DEGENERATE_REL_TOL * l2:
        return False
    return cx * rx + cy * ry + cz * rz >= cos_ref * ta


@kernel
def _sin_min(V, a, b, c):  # pragma: no cover - compiled
    ux, uy, uz = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
    wx, wy, wz = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    ta = math.sqrt(cx * cx + cy * cy + cz * cz)
    l0 = math.sqrt(ux * ux + uy * uy + uz * uz)
    l1 = math.sqrt((wx - ux) ** 2 + (wy - uy) ** 2 + (wz - uz) ** 2)
    l2 = math.sqrt(wx * wx + wy * wy + wz * wz)
    return sin_min_angle_nb(ta, l0, l1, l2)


@kernel
def _curve_point(px, py, pz, a, b, kind, segs, vsrc, I):  # pragma: no cover - compiled
    """Closest point of the input curve under curve edge a-b: ``(x, y, z, d2, seg)``; ``seg`` is -1
    when no curve segment is known there (then nothing else is meaningful)."""
    for v in (a, b):
        if kind[v] == SLIDE and segs[v] >= 0:
            x, y, z, d2, s1, _ = walk_to_curve_nb(px, py, pz, segs[v], I.V0, I.S, I.sptr, I.sidx, I.through,
                                                  8 * I.max_steps)
            return x, y, z, d2, s1
    # two corners (input vertices): walk from every input segment at the first one, keep the
    # closest (a walk never turns a corner onto another curve)
    best_x, best_y, best_z, best_d, best_s = px, py, pz, np.inf, -1
    va = vsrc[a]
    if va < 0:
        return best_x, best_y, best_z, best_d, best_s
    for t in range(I.sptr[va], I.sptr[va + 1]):
        x, y, z, d2, s1, _ = walk_to_curve_nb(px, py, pz, I.sidx[t], I.V0, I.S, I.sptr, I.sidx, I.through,
                                              8 * I.max_steps)
        if d2 < best_d:
            best_x, best_y, best_z, best_d, best_s = x, y, z, d2, s1
    return best_x, best_y, best_z, best_d, best_s


@kernel
def split_pass_nb(M, h, kind, feet, segs, vsrc, I, hi, cos_ref, planar):  # pragma: no cover - compiled
    """Split the edges longer than ``hi`` x their target at the start of the pass, longest first
    (see the module docstring); new vertices get their kind, size, foot and segment. Returns
    (splits, full): full when the spare rows ran out."""
    F, N, locked, RN, cnt = M.F, M.N, M.locked, M.RN, M.cnt
    V = M.V
    splits = 0
    # the edges of the pass's start only, longest first (M.-C. Rivara's longest-edge bisection,
    # which keeps angles bounded): splitting the new spokes of a needle at once would split it
    # again and again without the flips that repair it in between
    m0 = cnt[1]
    ea = np.empty(3 * m0, np.int64)
    eb = np.empty(3 * m0, np.int64)
    excess = np.empty(3 * m0)
    n_long = 0
    for f in range(m0):
        if F[f, 0] < 0:
            continue
        for i in range(3):
            g = N[f, i]
            if g >= 0 and g < f:
                continue  # each interior edge from its lower face
            a, b = F[f, i], F[f, (i + 1) % 3]
            he = 0.5 * (h[a] + h[b])
            l2 = _len2(V, a, b)
            if l2 > (hi * he) ** 2:
                ea[n_long], eb[n_long], excess[n_long] = a, b, l2 / (he * he)
                n_long += 1
    star = np.empty(MAX_STAR, np.int64)
    for e in np.argsort(-excess[:n_long]):
        a, b = ea[e], eb[e]
        f, i = find_half_edge_nb(a, b, F, N, M.vf, star)
        if f < 0:
            continue  # a star too long to walk
        a, b = F[f, i], F[f, (i + 1) % 3]
        g = N[f, i]
        he = 0.5 * (h[a] + h[b])
        if _len2(V, a, b) <= (hi * he) ** 2:
            continue
        px = 0.5 * (V[a, 0] + V[b, 0])
        py = 0.5 * (V[a, 1] + V[b, 1])
        pz = 0.5 * (V[a, 2] + V[b, 2])
        curve = g < 0 or locked[f, i]
        seg = -1
        foot = feet[a]
        if curve:
            x, y, z, _, seg = _curve_point(px, py, pz, a, b, kind, segs, vsrc, I)
            if seg < 0:
                continue
            if not planar:
                _, _, _, _, foot, _ = walk_to_surface_nb(x, y, z, feet[a], I.V0, I.F0, I.vptr, I.vidx,
                                                         I.max_steps)
            px, py, pz = x, y, z
        elif not planar:
            x, y, z, d2, foot, _ = walk_to_surface_nb(px, py, pz, feet[a], I.V0, I.F0, I.vptr, I.vidx,
                                                      I.max_steps)
            x2, y2, z2, d2b, foot_b, _ = walk_to_surface_nb(px, py, pz, feet[b], I.V0, I.F0, I.vptr,
                                                            I.vidx, I.max_steps)
            if d2b < d2:
                x, y, z, foot = x2, y2, z2, foot_b
            px, py, pz = x, y, z
        # the new faces must be usable: check them before splitting
        c = F[f, (i + 2) % 3]
        d = -1
        if g >= 0:
            d = F[g, (local_index(F, g, b) + 2) % 3]
        m = cnt[0]
        if m >= V.shape[0]:
            return splits, True
        V[m, 0], V[m, 1], V[m, 2] = px, py, pz
        ok = (_tri_ok(V, a, m, c, RN[f, 0], RN[f, 1], RN[f, 2], cos_ref)
              and _tri_ok(V, m, b, c, RN[f, 0], RN[f, 1], RN[f, 2], cos_ref))
        if ok and g >= 0:
            ok = (_tri_ok(V, b, m, d, RN[g, 0], RN[g, 1], RN[g, 2], cos_ref)
                  and _tri_ok(V, m, a, d, RN[g, 0], RN[g, 1], RN[g, 2], cos_ref))
        if ok:
            # no new face much worse than the one it splits: a point projected onto a
            # feature line next to a vertex on that line would make a flat triangle
            floor = SPLIT_QUALITY_FLOOR * _sin_min(V, a, b, c)
            ok = _sin_min(V, a, m, c) >= floor and _sin_min(V, m, b, c) >= floor
            if ok and g >= 0:
                floor = SPLIT_QUALITY_FLOOR * _sin_min(V, b, a, d)
                ok = _sin_min(V, b, m, d) >= floor and _sin_min(V, m, a, d) >= floor
        if not ok:
            continue
        m = split_edge_nb(M, f, i, px, py, pz)
        if m < 0:
            return splits, True
        kind[m] = SLIDE if curve else FREE
        h[m] = he
        feet[m] = foot
        segs[m] = seg
        vsrc[m] = -1
        splits += 1
    return splits, False


@kernel
def _curve_other(a, b, F, N, locked, star, count):  # pragma: no cover - compiled
    """The curve neighbour of ``a`` other than ``b`` (-1 if none or more than one)."""
    other = -1
    for t in range(count):
        f = star[t]
        k = local_index(F, f, a)
        # the half-edge leaving a, and the one arriving at it
        for s in (k, (k + 2) % 3):
            if N[f, s] < 0 or locked[f, s]:
                u, w = F[f, s], F[f, (s + 1) % 3]
                x = w if u == a else u
                if x == b:
                    continue
                if other >= 0 and other != x:
                    return -1
                other = x
    return other


@kernel
def _chord_far(V, b, x, I, seg, curve_tol):  # pragma: no cover - compiled
    """True if a sample of chord b-x is farther than ``curve_tol`` from the input curve."""
    for q in range(1, 4):
        t = 0.25 * q
        px = V[b, 0] + t * (V[x, 0] - V[b, 0])
        py = V[b, 1] + t * (V[x, 1] - V[b, 1])
        pz = V[b, 2] + t * (V[x, 2] - V[b, 2])
        _, _, _, d2, _, _ = walk_to_curve_nb(px, py, pz, seg, I.V0, I.S, I.sptr, I.sidx, I.through,
                                             8 * I.max_steps)
        if d2 > curve_tol * curve_tol:
            return True
    return False


@kernel
def _renamed(F, e, gone, kept):  # pragma: no cover - compiled
    """The corners of face ``e`` with ``gone`` renamed ``kept``."""
    return (kept if F[e, 0] == gone else F[e, 0], kept if F[e, 1] == gone else F[e, 1],
            kept if F[e, 2] == gone else F[e, 2])


@kernel
def _renamed_faces_ok(V, F, faces, n, gone, kept, old_min, h, feet, I, hi, limit):  # pragma: no cover - compiled
    """The faces ``faces[:n]`` with ``gone`` renamed ``kept`` (positions as ``V`` has them): none
    degenerate or a third face on an edge (the link condition), no edge at ``kept`` longer than
    ``hi`` x its target, a smallest angle not under ``min(old_min, 15 degrees)``, then (the costly
    test, last) none farther than ``limit`` from the input."""
    new_min = 1.0
    for t in range(n):
        q0, q1, q2 = _renamed(F, faces[t], gone, kept)
        if q0 == q1 or q1 == q2 or q2 == q0:
            return False  # a third face on the edge: the link condition fails
        s_new = _sin_min(V, q0, q1, q2)
        if s_new <= 0.0:
            return False  # a degenerate new face (the operator would refuse it too)
        new_min = min(new_min, s_new)
        for y in (q0, q1, q2):
            if y != kept and _len2(V, kept, y) > (hi * 0.5 * (h[kept] + h[y])) ** 2:
                return False
    if new_min < min(old_min, COLLAPSE_QUALITY_FLOOR):
        return False
    if limit > 0.0:
        for t in range(n):
            q0, q1, q2 = _renamed(F, faces[t], gone, kept)
            if face_far_nb(V, q0, q1, q2, feet[q0], feet[q1], feet[q2], I.V0, I.F0, I.vptr, I.vidx, limit,
                           I.max_steps, I.two_sided):
                return False
    return True


@kernel
def _collapse_allowed(M, f, i, gone, kept, h, kind, feet, segs, I, hi, curve_tol, limit,
                      star):  # pragma: no cover - compiled
    """The remeshing rules for merging ``gone`` into ``kept`` along half-edge (f, i) (the
    operator checks topology and validity itself)."""
    F, N, locked, V, vf = M.F, M.N, M.locked, M.V, M.vf
    if kind[gone] == FIXED:
        return False
    curve = N[f, i] < 0 or locked[f, i]
    count, _ = star_nb(gone, F, N, vf, star)
    if count <= 0:
        return False
    if kind[gone] == SLIDE:
        if not curve:
            return False  # a curve vertex leaves only along its curve
        x = _curve_other(gone, kept, F, N, locked, star, count)
        if x < 0 or segs[gone] < 0 or _chord_far(V, kept, x, I, segs[gone], curve_tol):
            return False
    elif curve:
        return False  # a FREE vertex has no curve edge
    # the faces the collapse changes (the star but the edge's own), kept in ``star``
    g = N[f, i]
    old_min = 1.0
    n = 0
    for t in range(count):
        e = star[t]
        old_min = min(old_min, _sin_min(V, F[e, 0], F[e, 1], F[e, 2]))
        if e != f and e != g:
            star[n] = e
            n += 1
    return _renamed_faces_ok(V, F, star, n, gone, kept, old_min, h, feet, I, hi, limit)


@kernel
def _merged_star_ok(M, f, gone, kept, px, py, pz, fp, h, feet, I, hi, limit, star,
                    star2):  # pragma: no cover - compiled
    """The remeshing rules for merging two FREE vertices ``gone`` and ``kept`` of face ``f`` at the
    point ``p`` of the input surface (over input face ``fp``): every face of both stars but the
    edge's own keeps the smallest angle of the two stars (or 15 degrees), no edge at ``p`` longer
    than ``hi`` x its target, every face within ``limit``. ``V[kept]`` and ``feet[kept]`` are as
    they were on return."""
    F, N, vf, V = M.F, M.N, M.vf, M.V
    nga, _ = star_nb(gone, F, N, vf, star)
    ngb, _ = star_nb(kept, F, N, vf, star2)
    if nga <= 0 or ngb <= 0 or nga + ngb > star.shape[0]:
        return False
    i = local_index(F, f, gone)
    g = N[f, i] if F[f, (i + 1) % 3] == kept else N[f, (i + 2) % 3]
    # both stars in ``star``, the edge's own faces dropped: the faces the merge changes
    old_min = 1.0
    n = 0
    for t in range(nga + ngb):
        e = star[t] if t < nga else star2[t - nga]
        old_min = min(old_min, _sin_min(V, F[e, 0], F[e, 1], F[e, 2]))
        if e != f and e != g:
            star[n] = e
            n += 1
    ox, oy, oz, of = V[kept, 0], V[kept, 1], V[kept, 2], feet[kept]
    V[kept, 0], V[kept, 1], V[kept, 2] = px, py, pz
    feet[kept] = fp
    ok = _renamed_faces_ok(V, F, star, n, gone, kept, old_min, h, feet, I, hi, limit)
    V[kept, 0], V[kept, 1], V[kept, 2] = ox, oy, oz
    feet[kept] = of
    return ok


@kernel
def collapse_pass_nb(M, h, kind, feet, segs, I, lo, hi, cos_ref, curve_tol, limit):  # pragma: no cover - compiled
    """Collapse every edge shorter than ``lo`` x its target that the rules allow (see the module
    docstring); the freer end goes first (FREE before SLIDE). Returns the number of collapses."""
    F = M.F
    V = M.V
    star_a = np.empty(MAX_STAR, np.int64)
    star_b = np.empty(MAX_STAR, np.int64)
    ring_a = np.empty(MAX_STAR, np.int64)
    ring_b = np.empty(MAX_STAR, np.int64)
    done = 0
    for f in range(M.cnt[1]):
        for i in range(3):
            if F[f, 0] < 0:
                break
            a, b = F[f, i], F[f, (i + 1) % 3]
            if _len2(V, a, b) >= (lo * 0.5 * (h[a] + h[b])) ** 2:
                continue
            merged = False
            for attempt in range(2):
                remove_first = (kind[a] <= kind[b]) == (attempt == 0)
                gone, kept = (a, b) if remove_first else (b, a)
                if not _collapse_allowed(M, f, i, gone, kept, h, kind, feet, segs, I, hi, curve_tol, limit,
                                         star_a):
                    continue
                if collapse_edge_nb(M, f, i, remove_first, V[kept, 0], V[kept, 1], V[kept, 2], cos_ref,
                                    star_a, star_b, ring_a, ring_b):
                    done += 1
                    merged = True
                    break
            if not merged and kind[a] == FREE and kind[b] == FREE and feet[b] >= 0:
                # neither end could stay (most often: an edge too long at the far side): two free
                # ends meet halfway, on the input surface, where the new edges are shorter (tried:
                # the midpoint before the ends, new edges up to 0.9 x hi: 8-11% more faces)
                qx, qy, qz, _, fq, _ = walk_to_surface_nb(0.5 * (V[a, 0] + V[b, 0]), 0.5 * (V[a, 1] + V[b, 1]),
                                                          0.5 * (V[a, 2] + V[b, 2]), feet[b], I.V0, I.F0,
                                                          I.vptr, I.vidx, I.max_steps)
                if (_merged_star_ok(M, f, a, b, qx, qy, qz, fq, h, feet, I, hi, limit, star_a, star_b)
                        and collapse_edge_nb(M, f, i, True, qx, qy, qz, cos_ref, star_a, star_b, ring_a, ring_b)):
                    feet[b] = fq
                    done += 1
    return done

"""Final worst-element pass: maximise the smallest angle around the worst triangles.

After smoothing, the vertices of the triangles whose smallest angle is below
``angle`` degrees are revisited one at a time, worst first. For each, a
compass (pattern) search in the tangent plane (along the curve for sliding
vertices) looks for the position that maximises the smallest angle of its star:
from the current point, try ``directions`` points at distance ``h`` (first a
third of the shortest spoke), each projected onto the input surface or curve and
checked like any other move (no face inverts or folds, within ``max_distance``);
move to the best one that improves the star, or halve ``h`` when none does.
The max-min angle objective is not smooth (the minimum switches between faces),
which a compass search handles without gradients. After each move the star is
made Delaunay again by flips. A move never lowers the star's smallest angle, so
the mesh's smallest angle never decreases.

This is the local optimisation-based smoothing of Freitag and Ollivier-Gooch
(max-min angle over the star), restricted to the worst elements, as the
combined Laplacian/optimisation schemes do: L. A. Freitag, C. Ollivier-Gooch,
"Tetrahedral mesh improvement using swapping and smoothing", IJNME 40 (1997);
L. A. Freitag, "On combining Laplacian and optimization-based mesh smoothing
techniques", AMD 220 (1997). Compass search: T. G. Kolda, R. M. Lewis,
V. Torczon, "Optimization by direct search", SIAM Review 45 (2003).
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.smoothing.vertex_ops import (
    DistanceCertificates,
    certify_star_nb,
    chord_nb,
    flip_around_nb,
    movable_star_nb,
    place_nb,
    star_far_slot_nb,
    star_quality_nb,
    star_valid_nb,
)
from meshlab_smooth.surface.features import FIXED, SLIDE
from meshlab_smooth.surface.geometry import sin_min_angle

#: faces with a smallest angle under this many degrees have their vertices polished
DEFAULT_POLISH_ANGLE = 40.0


@kernel
def polish_nb(cands, V, M, R, K, project, I, feet, segs, max_distance, flips, directions, max_iter,
              max_flips, cert_d, cert_F, cert_X):  # pragma: no cover - compiled
    """Compass-search every vertex of ``cands`` in order (arguments as in
    :func:`meshlab_smooth.smoothing.sequential.sweep_nb`; the faces' distance certificates ``cert_*`` as
    in :func:`meshlab_smooth.smoothing.vertex_ops.star_far_slot_nb`, updated). Returns (moved, flips)."""
    F = M.F
    kind = K.kind
    star = np.empty(512, np.int64)
    # distance bounds of the star faces at a trial position, and at the last one kept
    bounds = np.empty(512)
    kept = np.empty(512)
    P2 = V[:, :2]
    # the trial points of one compass step: smallest angle, position, input face, curve segment
    most = max(directions, 2)
    trial_q = np.empty(most)
    trial_y = np.empty((most, 3))
    trial_f = np.empty(most, np.int64)
    trial_s = np.empty(most, np.int64)
    moved = 0
    nflips = 0
    for v in cands:
        count, _, nrm = movable_star_nb(v, V, M, kind, star)
        if count <= 0:
            continue
        # search directions: tangent basis (e1, e2), or the curve tangent
        if kind[v] == SLIDE:
            e0, e1, e2, el = chord_nb(v, V, K.prev, K.nxt)
            if el == 0.0:
                continue
            ax, ay, az = e0 / el, e1 / el, e2 / el
            bx, by, bz = 0.0, 0.0, 0.0
            ndir = 2
        else:
            # any unit vector orthogonal to nrm
            if abs(nrm[0]) < 0.6:
                tx, ty, tz = 1.0, 0.0, 0.0
            else:
                tx, ty, tz = 0.0, 1.0, 0.0
            p = tx * nrm[0] + ty * nrm[1] + tz * nrm[2]
            tx -= p * nrm[0]
            ty -= p * nrm[1]
            tz -= p * nrm[2]
            tl = math.sqrt(tx * tx + ty * ty + tz * tz)
            if tl == 0.0:
                continue
            ax, ay, az = tx / tl, ty / tl, tz / tl
            bx = nrm[1] * az - nrm[2] * ay
            by = nrm[2] * ax - nrm[0] * az
            bz = nrm[0] * ay - nrm[1] * ax
            ndir = directions
        lmin = np.inf
        for t in range(count):
            f = star[t]
            for k in range(3):
                u = F[f, k]
                if u != v:
                    dx = V[u, 0] - V[v, 0]
                    dy = V[u, 1] - V[v, 1]
                    dz = V[u, 2] - V[v, 2]
                    lmin = min(lmin, math.sqrt(dx * dx + dy * dy + dz * dz))
        h = lmin / 3.0
        hmin = lmin * 1e-3
        x0, x1, x2 = V[v, 0], V[v, 1], V[v, 2]
        foot = feet[v]
        seg = segs[v]
        q0 = star_quality_nb(v, x0, x1, x2, V, F, star, count)
        improved = False
        far = np.int64(0)  # the star slot that last left the distance bound: checked first
        for _ in range(max_iter):
            # score every direction first (cheap), then check the best ones until one passes: the
            # validity and distance checks cost far more than the star quality
            nc = 0
            for k in range(ndir):
                if ndir == 2:
                    sgn = 1.0 if k == 0 else -1.0
                    c0, c1, c2 = sgn * ax, sgn * ay, sgn * az
                else:
                    ang = 2.0 * math.pi * k / ndir
                    ca = math.cos(ang)
                    sa = math.sin(ang)
                    c0 = ca * ax + sa * bx
                    c1 = ca * ay + sa * by
                    c2 = ca * az + sa * bz
                y0, y1, y2, yf, ys = place_nb(v, x0 + h * c0, x1 + h * c1, x2 + h * c2, kind, project, I, feet,
                                              segs)
                q = star_quality_nb(v, y0, y1, y2, V, F, star, count)
                if q <= q0 + 1e-12:
                    continue
                trial_q[nc] = q
                trial_y[nc, 0], trial_y[nc, 1], trial_y[nc, 2] = y0, y1, y2
                trial_f[nc] = yf
                trial_s[nc] = ys
                nc += 1
            found = False
            for _k in range(nc):
                j = 0
                for t in range(1, nc):
                    if trial_q[t] > trial_q[j]:
                        j = t
                y0, y1, y2 = trial_y[j, 0], trial_y[j, 1], trial_y[j, 2]
                q = trial_q[j]
                trial_q[j] = -np.inf  # checked: never the best again
                if not star_valid_nb(v, y0, y1, y2, V, F, star, count, M.RN, R.cos_ref):
                    continue
                if max_distance > 0.0:
                    slot = star_far_slot_nb(v, y0, y1, y2, trial_f[j], V, F, star, count, I, feet, max_distance,
                                            far, cert_d, cert_F, cert_X, bounds)
                    if slot >= 0:
                        far = slot
                        continue
                    kept[:count] = bounds[:count]
                x0, x1, x2 = y0, y1, y2
                foot = trial_f[j]
                seg = trial_s[j]
                q0 = q
                found = improved = True
                break
            if not found:
                h *= 0.5
                if h < hmin:
                    break
        if improved:
            V[v, 0] = x0
            V[v, 1] = x1
            V[v, 2] = x2
            feet[v] = foot
            segs[v] = seg
            moved += 1
            if max_distance > 0.0:
                certify_star_nb(v, V, F, star, count, kept, cert_d, cert_F, cert_X)
            if flips:
                nflips += flip_around_nb(star, count, V, P2, M, R, max_flips)
    return moved, nflips


def polish_worst(V, state, surface_input, moves, feet, segs, *, project: bool, max_distance: float | None,
                 allowed=None, angle: float = DEFAULT_POLISH_ANGLE, sweeps: int = 4, delaunay_flips: bool = True,
                 directions: int = 12, max_iter: int = 15, distance_bounds=None) -> dict:
    """Polish the vertices of every face whose smallest angle is under ``angle`` degrees.

    Parameters
    ----------
    V : (n, 3) array
        Positions, moved in place.
    state : :class:`~meshlab_smooth.flips.surface_flip.FlipState`
        Connectivity and flip rules, changed in place by the flips.
    surface_input : :class:`~meshlab_smooth.surface.projection.InputSurface`
        The surface the vertices stay on.
    moves : :class:`~meshlab_smooth.surface.features.VertexMoves`
        How every vertex may move.
    feet, segs : (n,) int arrays
        Input faces and curve segments under the vertices, updated in place.
    project : bool
        Project moved vertices onto ``surface_input`` (curved meshes).
    max_distance : float or None
        Sampled distance limit to the input (None: none).
    allowed : (n,) bool array or None, default None
        Only edges with an allowed endpoint flip; None: all.
    angle : float, default 40
        Degrees; faces under it are polished.
    sweeps : int, default 4
        Largest number of passes; a pass stops the loop when it moves nothing.
    delaunay_flips : bool, default True
        Flip around each moved vertex.
    directions : int, default 12
        Compass directions in the tangent plane.
    max_iter : int, default 15
        Largest number of compass steps per vertex (40 polished no better on the shared organic
        meshes, in p1 or min angle, and took 10-25% longer).
    distance_bounds : (m,) array or None, default None
        Upper bounds of the faces' distances to the input at the current positions (the vectorized
        schedule keeps them): a trial that moves a face's corners by less than its slack needs no distance
        check. Updated in place to the bounds after the polish (flipped faces: ``max_distance``).
        None: every trial is checked.

    Returns ``{"sweeps", "moved", "flips"}``.
    """
    st = state
    n = V.shape[0]
    allowed = np.ones(n, dtype=bool) if allowed is None else allowed
    limit = math.sin(math.radians(angle))
    total_moved = 0
    total_flips = 0
    done = 0
    # vertices tried in an earlier sweep that did not move, and whose star has not changed since: the
    # search is deterministic in the star, so trying them again would find the same nothing
    settled = np.zeros(n, dtype=bool)
    certified = max_distance is not None and distance_bounds is not None
    cert = DistanceCertificates.from_bounds(distance_bounds, V, st.F) if certified else DistanceCertificates.none()
    for _ in range(sweeps):
        q = sin_min_angle(V, st.F)
        bad = np.flatnonzero(q < limit)
        if bad.size == 0:
            break
        bad = bad[np.argsort(q[bad], kind="stable")]
        verts = st.F[bad].reshape(-1)
        _, first = np.unique(verts, return_index=True)
        cands = verts[np.sort(first)]  # vertices of the worst faces first
        cands = cands[(moves.kind[cands] != FIXED) & ~settled[cands]]
        if cands.size == 0:
            break
        V_before, F_before = V.copy(), st.F.copy()
        moved, nflips = polish_nb(
            np.ascontiguousarray(cands, dtype=np.int64), V, st.mesh, st.rules(allowed), moves,
            project, surface_input.arrays, feet, segs, -1.0 if max_distance is None else max_distance,
            bool(delaunay_flips), int(directions), int(max_iter), 50 * max(n, 1), cert.d, cert.F, cert.X)
        done += 1
        total_moved += int(moved)
        total_flips += int(nflips)
        if moved == 0:
            break
        # a star changes when a vertex of it moves or a flip changes one of its faces
        shifted = np.any(V != V_before, axis=1)
        flipped = np.any(st.F != F_before, axis=1)
        changed = np.zeros(n, dtype=bool)
        changed[st.F[flipped | shifted[st.F].any(axis=1)].reshape(-1)] = True
        changed[F_before[flipped].reshape(-1)] = True
        settled[cands] = True
        settled &= ~changed
    if certified:
        distance_bounds[:] = cert.bounds(V, st.F, max_distance)
    return {"sweeps": done, "moved": total_moved, "flips": total_flips}

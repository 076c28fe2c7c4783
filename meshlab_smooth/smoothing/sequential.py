"""The sequential schedule: the thesis's Algorithm 1 exactly, one vertex at a time (numba).

::

    while i <= iterations:
        for every movable vertex v:
            v* <- smoothing(v, star(v))            # target of the method, in the tangent plane,
                                                   # projected onto the input surface / curve
            if flipflag:
                if no face of the star inverts or folds with v at v*:
                    v <- v*;  makeDelaunay(v)      # Lawson queue over the star's edges
            else:
                if worstQuality(v*) >= worstQuality(v) and nothing inverts:
                    v <- v*

(T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D and
3D", Algorithms 1 and 2.) Sliding (curve) vertices and the ``smart_laplacian``
method always use the no-worse rule; ``max_distance`` refuses moves that take
the star too far from the input. There is no backtracking: a refused vertex
stays where it is for this sweep.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.smoothing.angle_based import angle_based_target_nb
from meshlab_smooth.smoothing.aspect_ratio import aspect_ratio_target_nb
from meshlab_smooth.smoothing.cvt import average_circumcenter_target_nb, cvt_target_nb
from meshlab_smooth.smoothing.laplace import laplacian_target_nb
from meshlab_smooth.smoothing.methods import (CODE_ASPECT_RATIO, CODE_AVERAGE_CIRCUMCENTER, CODE_CVT, CODE_LAPLACIAN,
                                             CODE_ODT, CODES, SMART)
from meshlab_smooth.smoothing.odt import odt_target_nb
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
from meshlab_smooth.surface.features import FIXED, FREE, SLIDE


@kernel
def target_nb(code, v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Target of method ``code`` (see :data:`meshlab_smooth.smoothing.methods.CODES`) for vertex ``v``."""
    if code == CODE_LAPLACIAN:
        return laplacian_target_nb(v, V, F, star, count, is_open, nrm)
    if code == CODE_ODT:
        return odt_target_nb(v, V, F, star, count, is_open, nrm)
    if code == CODE_CVT:
        return cvt_target_nb(v, V, F, star, count, is_open, nrm)
    if code == CODE_AVERAGE_CIRCUMCENTER:
        return average_circumcenter_target_nb(v, V, F, star, count, is_open, nrm)
    if code == CODE_ASPECT_RATIO:
        return aspect_ratio_target_nb(v, V, F, star, count, is_open, nrm)
    return angle_based_target_nb(v, V, F, star, count, is_open, nrm)  # CODE_ANGLE_BASED


@kernel
def sweep_nb(order, code, smart, flips, V, M, R, K, project, I, feet, segs, max_distance,
             max_flips, cert_d, cert_F, cert_X):  # pragma: no cover - compiled
    """One sweep of Algorithm 1 over ``order``: the mesh ``M`` and flip rules ``R``
    (:mod:`meshlab_smooth.flips.surface_flip`), the vertex moves ``K``
    (:class:`~meshlab_smooth.surface.features.VertexMoves`), the input ``I``
    (:class:`~meshlab_smooth.surface.projection.InputArrays`); the faces' distance certificates
    ``cert_*`` (:class:`~meshlab_smooth.smoothing.vertex_ops.DistanceCertificates`, empty: none) spare
    the distance check of a face that moves by less than its slack, and are updated. Returns (moved,
    rejected, flips, largest move)."""
    F = M.F
    kind = K.kind
    star = np.empty(512, np.int64)
    bounds = np.empty(512)  # the distance check's scratch
    P2 = V[:, :2]
    moved = 0
    rejected = 0
    nflips = 0
    big = 0.0
    for v in order:
        count, is_open, nrm = movable_star_nb(v, V, M, kind, star)
        if count <= 0:
            continue
        t0, t1, t2 = target_nb(code, v, V, F, star, count, is_open, nrm)
        d0 = t0 - V[v, 0]
        d1 = t1 - V[v, 1]
        d2 = t2 - V[v, 2]
        if kind[v] == SLIDE:
            e0, e1, e2, el = chord_nb(v, V, K.prev, K.nxt)
            if el > 0.0:
                e0 /= el
                e1 /= el
                e2 /= el
            p = d0 * e0 + d1 * e1 + d2 * e2
            d0, d1, d2 = p * e0, p * e1, p * e2
        else:
            p = d0 * nrm[0] + d1 * nrm[1] + d2 * nrm[2]
            d0 -= p * nrm[0]
            d1 -= p * nrm[1]
            d2 -= p * nrm[2]
        if not (math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2)):
            continue
        if d0 == 0.0 and d1 == 0.0 and d2 == 0.0:
            continue
        x0, x1, x2, foot, seg = place_nb(v, V[v, 0] + d0, V[v, 1] + d1, V[v, 2] + d2, kind, project, I, feet,
                                         segs)
        ok = star_valid_nb(v, x0, x1, x2, V, F, star, count, M.RN, R.cos_ref)
        if ok and (smart or not flips or kind[v] == SLIDE):
            q_old = star_quality_nb(v, V[v, 0], V[v, 1], V[v, 2], V, F, star, count)
            q_new = star_quality_nb(v, x0, x1, x2, V, F, star, count)
            ok = q_new >= q_old
        if ok and max_distance > 0.0:
            ok = star_far_slot_nb(v, x0, x1, x2, foot, V, F, star, count, I, feet, max_distance, np.int64(0),
                                  cert_d, cert_F, cert_X, bounds) < 0
        if not ok:
            rejected += 1
            continue
        m0 = x0 - V[v, 0]
        m1 = x1 - V[v, 1]
        m2 = x2 - V[v, 2]
        big = max(big, math.sqrt(m0 * m0 + m1 * m1 + m2 * m2))
        V[v, 0] = x0
        V[v, 1] = x1
        V[v, 2] = x2
        feet[v] = foot
        segs[v] = seg
        moved += 1
        if max_distance > 0.0:
            certify_star_nb(v, V, F, star, count, bounds, cert_d, cert_F, cert_X)
        if flips:
            nflips += flip_around_nb(star, count, V, P2, M, R, max_flips)
    return moved, rejected, nflips, big


def run_sequential(run, iterations, tolerance, delaunay_flips, seed, progress, stats, stall=None,
                   no_worse=False) -> None:
    """Run Algorithm 1 for up to ``iterations`` sweeps on the state of ``run`` (a framework ``_Run``);
    ``stall`` (a :class:`~meshlab_smooth.smoothing.stopping.StallRule` or None) may stop it earlier;
    ``no_worse``: every move under the no-worse rule, whatever the method."""
    st = run.state
    inp = run.input
    n = run.V.shape[0]
    allowed = np.ones(n, dtype=bool) if run.allowed is None else run.allowed
    rng = None if seed is None else np.random.default_rng(seed)
    movable = np.flatnonzero(run.kind != FIXED)
    it = range(iterations)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"{run.method} smoothing (sequential)", unit="sweep")
    smart = run.method in SMART or no_worse
    bounded = run.max_distance is not None
    cert = DistanceCertificates.from_bounds(run.dev_ub, run.V, st.F) if bounded else DistanceCertificates.none()
    for _ in it:
        order = movable if rng is None else rng.permutation(movable)
        moved, rejected, nflips, big = sweep_nb(
            np.ascontiguousarray(order, dtype=np.int64), CODES[run.method], smart, bool(delaunay_flips), run.V,
            st.mesh, st.rules(allowed), run.cons.moves, run.project, inp.arrays, run.feet, run.segs,
            -1.0 if run.max_distance is None else run.max_distance, 50 * max(n, 1), cert.d, cert.F, cert.X)
        rel = big / run.mean_edge if run.mean_edge > 0 else 0.0
        stats["iterations"] += 1
        stats["moved"].append(int(moved))
        stats["rejected"].append(int(rejected))
        stats["flips"].append(int(nflips))
        stats["max_move"].append(float(rel))
        if rel < tolerance and nflips == 0:
            stats["converged"] = True
            break
        if stall is not None and stall.stalled(run.V, st.F):
            stats["converged"] = stats["stalled"] = True
            break
    if bounded:
        # the bounds the polish measures its moves from
        run.dev_ub[:] = cert.bounds(run.V, st.F, run.max_distance)


__all__ = ["run_sequential", "sweep_nb", "target_nb", "FREE"]

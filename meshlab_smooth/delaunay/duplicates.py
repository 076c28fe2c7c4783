"""Detection of duplicate and near-duplicate input points.

A point is *skipped* when it lies closer than ``tolerance * diag`` (``diag`` =
diagonal of the bounding box of all the points) to an earlier point that was
kept, or coincides exactly with one. Points are processed in input order, so the
result is independent of the insertion order used later, and every pair of kept
points is at least the tolerance apart. This is the rule of the thesis (Sec. 3,
"Tolerance value of 10^-8 is employed to distinguish between two points"),
applied to all the points up front rather than to the vertices around the
insertion point, which makes it independent of the triangulation.

Near neighbours are found by sorting the points along a fixed oblique direction
and scanning the window of points whose projections differ by at most the
tolerance (plus the rounding error of the projection), which costs
O(n log n) for all but adversarial inputs; the close pairs are then resolved
greedily in input order.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel


@kernel
def _close_pairs(raw, points, sproj, order, tol, slack):
    """Pairs (i, k), i < k, closer than tol in the scaled ``points`` or with equal
    ``raw`` coordinates, found by scanning the points sorted by projection;
    returns (pairs, squared scaled distances)."""
    n = points.shape[0]
    dim = points.shape[1]
    tol2 = tol * tol
    win = tol + slack
    cap = 16
    pairs = np.empty((cap, 2), dtype=np.int64)
    d2s = np.empty(cap)
    m = 0
    for a in range(n):
        b = a + 1
        while b < n and sproj[b] - sproj[a] <= win:
            i = order[a]
            k = order[b]
            d2 = 0.0
            same = True
            for c in range(dim):
                t = points[i, c] - points[k, c]
                d2 += t * t
                same = same and raw[i, c] == raw[k, c]
            if (d2 < tol2 and tol2 > 0.0) or same:
                if m == cap:
                    cap *= 2
                    p2 = np.empty((cap, 2), dtype=np.int64)
                    p2[:m] = pairs[:m]
                    pairs = p2
                    e2 = np.empty(cap)
                    e2[:m] = d2s[:m]
                    d2s = e2
                pairs[m, 0] = min(i, k)
                pairs[m, 1] = max(i, k)
                d2s[m] = d2
                m += 1
            b += 1
    return pairs[:m], d2s[:m]


@kernel
def _greedy(pairs, d2s, keep, dup_of):
    """Skip, in increasing index order, every point with a kept earlier point in
    its close pairs (the nearest such one is recorded)."""
    m = pairs.shape[0]
    j = 0
    while j < m:
        k = pairs[j, 1]
        best = -1
        bestd = np.inf
        while j < m and pairs[j, 1] == k:
            i = pairs[j, 0]
            if keep[i] and d2s[j] < bestd:
                bestd = d2s[j]
                best = i
            j += 1
        if best >= 0:
            keep[k] = False
            dup_of[k] = best


def find_duplicates(points, tolerance=1e-8):
    """Mark near-duplicate points.

    Parameters
    ----------
    points : ndarray, shape (n, d), float64, finite
    tolerance : float, default 1e-8
        Relative to the bounding-box diagonal; 0 skips exact duplicates only.

    Returns
    -------
    keep : ndarray of bool, shape (n,)
    duplicate_of : ndarray of int64, shape (n,)
        For skipped points the index of the nearest earlier kept point within
        the tolerance; -1 for kept points.
    """
    raw = np.ascontiguousarray(points, dtype=np.float64)
    n, dim = raw.shape
    keep = np.ones(n, dtype=np.bool_)
    dup_of = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return keep, dup_of
    # Work in coordinates scaled by a power of two to |x| < 1, so that squared
    # distances cannot overflow for huge input; exact coincidence is still
    # checked on the raw coordinates.
    big = float(np.abs(raw).max())
    pts = np.ldexp(raw, -int(np.frexp(big)[1])) if big > 0 else raw
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    tol = float(tolerance) * diag
    # A fixed oblique direction avoids the many ties an axis would give on grids.
    u = np.array([0.7548776662466927, 0.5698402909980532, 0.3242718253053543][:dim])
    u = u / np.linalg.norm(u)
    proj = pts @ u
    order = np.argsort(proj)
    slack = 8.0 * dim * np.finfo(float).eps
    pairs, d2s = _close_pairs(raw, pts, proj[order], order, tol, slack)
    if len(pairs):
        srt = np.lexsort((pairs[:, 0], pairs[:, 1]))
        _greedy(pairs[srt], d2s[srt], keep, dup_of)
    return keep, dup_of

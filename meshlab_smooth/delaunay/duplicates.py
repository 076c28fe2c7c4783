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
O(n log n) for all but adversarial inputs.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _scan(points, proj, order, pos, tol, slack, keep, dup_of):
    n = points.shape[0]
    dim = points.shape[1]
    tol2 = tol * tol
    win = tol + slack
    for k in range(n):
        best = -1
        bestd = np.inf
        pk = pos[k]
        # look both ways along the sorted projections
        for direction in (-1, 1):
            j = pk + direction
            while 0 <= j < n:
                i = order[j]
                if abs(proj[i] - proj[k]) > win:
                    break
                if i < k and keep[i]:
                    d2 = 0.0
                    for c in range(dim):
                        t = points[i, c] - points[k, c]
                        d2 += t * t
                    if (d2 < tol2 or d2 == 0.0) and d2 < bestd:
                        bestd = d2
                        best = i
                j += direction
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
    pts = np.ascontiguousarray(points, dtype=np.float64)
    n, dim = pts.shape
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) if n else 0.0
    tol = float(tolerance) * diag
    # A fixed oblique direction avoids the many ties an axis would give on grids.
    u = np.array([0.7548776662466927, 0.5698402909980532, 0.3242718253053543][:dim])
    u = u / np.linalg.norm(u)
    proj = pts @ u
    order = np.argsort(proj, kind="stable")
    pos = np.empty(n, dtype=np.int64)
    pos[order] = np.arange(n)
    scale = float(np.abs(pts).max()) if n else 0.0
    slack = 8.0 * dim * np.finfo(float).eps * scale
    keep = np.ones(n, dtype=np.bool_)
    dup_of = np.full(n, -1, dtype=np.int64)
    if n:
        _scan(pts, proj, order, pos, tol, slack, keep, dup_of)
    return keep, dup_of

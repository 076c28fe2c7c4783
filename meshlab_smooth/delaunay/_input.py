"""Validation and preparation of Delaunay input points (shared by 2D and 3D)."""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError
from .duplicates import find_duplicates
from .spatial_sort import insertion_order


def as_points(points, dim, what):
    """Return ``points`` as a C-contiguous (n, dim) float64 array or raise
    GeometryError naming the problem."""
    try:
        pts = np.array(points, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{what}: points are not numeric: {exc}") from None
    if pts.ndim != 2 or pts.shape[1] != dim:
        raise GeometryError(f"{what}: points must have shape (n, {dim}), got {pts.shape}")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        first = int(np.nonzero(bad)[0][0])
        raise GeometryError(
            f"{what}: {int(bad.sum())} point(s) have NaN or infinite coordinates "
            f"(first: point {first} = {pts[first].tolist()})"
        )
    return np.ascontiguousarray(pts)


def prepare(points, dim, tolerance, order, seed, what):
    """Deduplicate and order the points for insertion.

    Returns (pts_internal, ids, rank, skipped, duplicate_of) where internal
    vertex v is input point ``ids[v]``, ``pts_internal = points[ids]`` is in
    insertion order, and ``rank`` is the lexicographic rank used as symbolic
    perturbation priority.
    """
    if not np.isfinite(tolerance) or tolerance < 0:
        raise GeometryError(f"{what}: tolerance must be a finite number >= 0, got {tolerance!r}")
    keep, dup_of = find_duplicates(points, tolerance)
    kept = np.nonzero(keep)[0]
    need = dim + 1
    if len(kept) < need:
        raise GeometryError(
            f"{what}: need at least {need} distinct points, got {len(kept)} "
            f"({len(points)} given, {len(points) - len(kept)} duplicate within tolerance {tolerance:g})"
        )
    perm = insertion_order(points[kept], order=order, seed=seed)
    ids = kept[perm]
    pts = np.ascontiguousarray(points[ids])
    lex = np.lexsort(pts.T[::-1])  # x first, then y (then z)
    rank = np.empty(len(ids), dtype=np.int64)
    rank[lex] = np.arange(len(ids))
    skipped = np.nonzero(~keep)[0].astype(np.int64)
    return pts, ids.astype(np.int64), rank, skipped, dup_of[skipped].astype(np.int64)

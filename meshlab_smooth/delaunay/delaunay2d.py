"""Planar Delaunay triangulation (optionally constrained): the entry point.

:func:`delaunay_2d` removes duplicate and near-duplicate points (see
:mod:`.duplicates`), orders the rest for insertion (BRIO + Hilbert curve, see
:mod:`.spatial_sort`), builds the Delaunay triangulation incrementally with the
chosen method (:mod:`.bowyer_watson_2d` or :mod:`.lawson_2d`), and, if segments
are given, recovers them by edge flips and restores the constrained Delaunay
property (:mod:`.constrained_2d`). All topological decisions use the exact
predicates of :mod:`meshlab_smooth.predicates`, and cocircular ties are broken
by symbolic perturbation with the points' lexicographic rank as priority, so
the result for degenerate input is a valid Delaunay triangulation that does
not depend on the insertion order.

Reference: the thesis (Ch. 2.1 and 3, "Delaunay triangulation" and the
Tessellation2D structure: "Lawson's flip algorithm ... on given points and
boundary edges. Each vertex is inserted in an incremental manner followed by
edge recovery using only flips").
"""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError
from ..predicates import orient2d
from ._input import as_points, prepare
from .bowyer_watson_2d import triangulate_bw_2d
from .constrained_2d import recover_segments
from .core2d import extract_real
from .lawson_2d import triangulate_lawson_2d
from .results import Delaunay2DResult

METHODS_2D = ("bowyer_watson", "lawson")


def _first_triangle(pts):
    """Vertices 0, 1 and the first vertex not collinear with them."""
    o = orient2d(pts[0], pts[1], pts[2:])
    nz = np.nonzero(o != 0)[0]
    if nz.size == 0:
        raise GeometryError("delaunay_2d: all distinct points are collinear; no triangulation exists")
    return int(nz[0]) + 2


def delaunay_2d(points, segments=None, method="bowyer_watson", tolerance=1e-8, order="brio", seed=0):
    """Delaunay triangulation of planar points, optionally with constrained segments.

    Parameters
    ----------
    points : array_like (n, 2)
        Finite coordinates.
    segments : array_like (s, 2) of int, optional
        Pairs of point indices that must be edges of the result (constrained
        Delaunay triangulation). Default None (plain Delaunay).
    method : {"bowyer_watson", "lawson"}, default "bowyer_watson"
        Cavity insertion or insertion by 1-3 split and edge flips.
    tolerance : float, default 1e-8
        Points closer than ``tolerance`` times the bounding-box diagonal to an
        earlier kept point are skipped (reported in ``skipped`` and
        ``duplicate_of``); 0 skips exact duplicates only.
    order : {"brio", "hilbert", "input"}, default "brio"
        Insertion order.
    seed : int, default 0
        Seed of the BRIO shuffle and the stochastic walk.

    Returns
    -------
    Delaunay2DResult

    Raises
    ------
    GeometryError
        Wrong shape, NaN/inf coordinates, fewer than 3 distinct points, all
        points collinear, invalid or crossing segments, unknown method.
    """
    if method not in METHODS_2D:
        raise GeometryError(f"delaunay_2d: unknown method {method!r}; use one of {METHODS_2D}")
    raw = as_points(points, 2, "delaunay_2d")
    if len(raw) < 3:
        raise GeometryError(f"delaunay_2d: need at least 3 points, got {len(raw)}")
    pts, ids, rank, skipped, dup_of = prepare(raw, 2, tolerance, order, seed, "delaunay_2d")
    third = _first_triangle(pts)
    first = np.array([0, 1, third], dtype=np.int64)
    rest = np.concatenate([np.arange(2, third), np.arange(third + 1, len(pts))]).astype(np.int64)
    stats = {"inserted": int(len(pts)), "skipped": int(len(skipped))}
    if method == "bowyer_watson":
        tri, nbr, nrows = triangulate_bw_2d(pts, rank, first, rest, seed)
    else:
        tri, nbr, nrows, nflips = triangulate_lawson_2d(pts, rank, first, rest, seed)
        stats["flips"] = int(nflips)
    seg_out = np.empty((0, 2), dtype=np.int64)
    if segments is not None:
        seg_internal, nflip_c = recover_segments(pts, rank, tri, nbr, nrows, segments, raw, ids, skipped, dup_of)
        if len(seg_internal):
            seg_out = np.unique(np.sort(ids[seg_internal], axis=1), axis=0)
        stats["constraint_flips"] = int(nflip_c)
    triangles = ids[extract_real(tri, nrows)]
    return Delaunay2DResult(
        points=raw,
        triangles=triangles,
        skipped=skipped,
        duplicate_of=dup_of,
        segments=seg_out,
        method=method,
        stats=stats,
    )

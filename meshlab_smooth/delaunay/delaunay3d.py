"""Delaunay tetrahedralization of 3D points: the entry point.

:func:`delaunay_3d` removes duplicate and near-duplicate points (see
:mod:`.duplicates`), orders the rest (BRIO + Hilbert curve, :mod:`.spatial_sort`)
and inserts them one by one with Bowyer-Watson cavities
(:mod:`.bowyer_watson_3d`) or with 1-4 splits followed by 2-3, 3-2 and 4-4
flips (:mod:`.flip_insertion_3d`). All topological decisions use the exact
predicates of :mod:`meshlab_smooth.predicates`; cospherical ties are broken by
symbolic perturbation with the lexicographic rank of the points as priority,
so degenerate input (grids, points on a sphere) gives a valid Delaunay
tetrahedralization independent of the insertion order.

Reference: the thesis, Ch. 2.1 (Bowyer-Watson, Lawson flips "and its 3D
counterpart") and Ch. 3 (robust predicates, the 10^-8 duplicate tolerance).
"""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError
from ..predicates import orient2d, orient3d
from ._input import as_points, prepare
from .bowyer_watson_3d import triangulate_bw_3d
from .core3d import extract_real
from .flip_insertion_3d import triangulate_flips_3d
from .results import Delaunay3DResult

METHODS_3D = ("bowyer_watson", "flips")


def _first_tetrahedron(pts):
    """Vertices 0, 1, the first vertex not collinear with them and the first
    not coplanar with those three."""
    a, b = pts[0], pts[1]
    rest = pts[2:]
    # collinear in 3D iff all three coordinate projections are collinear
    col = (
        (orient2d(a[[0, 1]], b[[0, 1]], rest[:, [0, 1]]) == 0)
        & (orient2d(a[[1, 2]], b[[1, 2]], rest[:, [1, 2]]) == 0)
        & (orient2d(a[[0, 2]], b[[0, 2]], rest[:, [0, 2]]) == 0)
    )
    nz = np.nonzero(~col)[0]
    if nz.size == 0:
        raise GeometryError("delaunay_3d: all distinct points are collinear; no tetrahedralization exists")
    c = int(nz[0]) + 2
    o = orient3d(a, b, pts[c], pts[c + 1 :])
    nz = np.nonzero(o != 0)[0]
    if nz.size == 0:
        raise GeometryError("delaunay_3d: all distinct points are coplanar; no tetrahedralization exists")
    return c, int(nz[0]) + c + 1


def delaunay_3d(points, method="bowyer_watson", tolerance=1e-8, order="brio", seed=0):
    """Delaunay tetrahedralization of 3D points.

    Parameters
    ----------
    points : array_like (n, 3)
        Finite coordinates.
    method : {"bowyer_watson", "flips"}, default "bowyer_watson"
        Cavity insertion, or insertion by 1-4 split (2-6 / n-2n when the point
        lies on a face / an edge) and 2-3, 3-2, 4-4 flips.
    tolerance : float, default 1e-8
        Points closer than ``tolerance`` times the bounding-box diagonal to an
        earlier kept point are skipped and reported; 0 skips exact duplicates
        only.
    order : {"brio", "hilbert", "input"}, default "brio"
        Insertion order.
    seed : int, default 0
        Seed of the BRIO shuffle and of the stochastic walk.

    Returns
    -------
    Delaunay3DResult
        ``tets`` positively oriented (orient3d = +1), indices into ``points``.

    Raises
    ------
    GeometryError
        Wrong shape, NaN/inf coordinates, fewer than 4 distinct points, all
        points coplanar (or collinear), unknown method.
    """
    if method not in METHODS_3D:
        raise GeometryError(f"delaunay_3d: unknown method {method!r}; use one of {METHODS_3D}")
    raw = as_points(points, 3, "delaunay_3d")
    if len(raw) < 4:
        raise GeometryError(f"delaunay_3d: need at least 4 points, got {len(raw)}")
    pts, ids, rank, skipped, dup_of = prepare(raw, 3, tolerance, order, seed, "delaunay_3d")
    c, d = _first_tetrahedron(pts)
    first = np.array([0, 1, c, d], dtype=np.int64)
    mask = np.ones(len(pts), dtype=bool)
    mask[first] = False
    rest = np.nonzero(mask)[0].astype(np.int64)
    stats = {"inserted": int(len(pts)), "skipped": int(len(skipped))}
    if method == "bowyer_watson":
        tets, nbr, nrows = triangulate_bw_3d(pts, rank, first, rest, seed)
    else:
        tets, nbr, nrows, counters = triangulate_flips_3d(pts, rank, first, rest, seed)
        stats.update(
            flips23=int(counters[0]), flips32=int(counters[1]), flips44=int(counters[2]),
            cavity_repairs=int(counters[3]),
        )
    out = ids[extract_real(tets, nrows)]
    return Delaunay3DResult(points=raw, tets=out, skipped=skipped, duplicate_of=dup_of, method=method, stats=stats)

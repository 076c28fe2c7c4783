"""Result objects of the Delaunay constructions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Delaunay2DResult:
    """A planar (constrained) Delaunay triangulation.

    Attributes
    ----------
    points : ndarray (n, 2) float64
        The input points (all of them, including skipped ones).
    triangles : ndarray (m, 3) int64
        Counterclockwise triangles, indices into ``points``.
    skipped : ndarray (k,) int64
        Input points not inserted because they duplicate (within the
        tolerance) an earlier kept point, in increasing order.
    duplicate_of : ndarray (k,) int64
        For each skipped point, the kept point it duplicates.
    segments : ndarray (s, 2) int64
        Constrained edges present in the triangulation (input segments mapped
        through ``duplicate_of`` and split at vertices lying on them); empty
        when no segments were given.
    method : str
        "bowyer_watson" or "lawson".
    stats : dict
        Counters of the construction (flips, ...).
    """

    points: np.ndarray
    triangles: np.ndarray
    skipped: np.ndarray
    duplicate_of: np.ndarray
    segments: np.ndarray
    method: str
    stats: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Delaunay3DResult:
    """A Delaunay tetrahedralization.

    Attributes
    ----------
    points : ndarray (n, 3) float64
        The input points (all of them).
    tets : ndarray (m, 4) int64
        Positively oriented tetrahedra (``orient3d = +1``, i.e.
        det[b-a, c-a, d-a] > 0), indices into ``points``.
    skipped, duplicate_of : ndarray (k,) int64
        As in :class:`Delaunay2DResult`.
    method : str
        "bowyer_watson" or "flips".
    stats : dict
        Counters of the construction (flips by kind, cavity repairs, ...).
    """

    points: np.ndarray
    tets: np.ndarray
    skipped: np.ndarray
    duplicate_of: np.ndarray
    method: str
    stats: dict = field(default_factory=dict)

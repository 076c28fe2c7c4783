"""Delaunay triangulations (2D, optionally constrained) and tetrahedralizations (3D).

Entry points: :func:`delaunay_2d` and :func:`delaunay_3d`, returning
:class:`Delaunay2DResult` / :class:`Delaunay3DResult`. Reusable flip routines
over tet/neighbour arrays for other algorithms live in
:mod:`meshlab_smooth.delaunay.flips3d` (2-3, 3-2, 4-4, 2-2) and
:mod:`meshlab_smooth.delaunay.flips2d` (2-2 edge flip).
"""

from .delaunay2d import delaunay_2d
from .delaunay3d import delaunay_3d
from .results import Delaunay2DResult, Delaunay3DResult

__all__ = ["delaunay_2d", "delaunay_3d", "Delaunay2DResult", "Delaunay3DResult"]

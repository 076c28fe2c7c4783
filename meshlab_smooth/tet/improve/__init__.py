"""Tetrahedral mesh improvement: smoothing, flips, edge removal, node operators
and the combined pipeline.

Public functions (each returns ``(TetMesh, stats)`` and leaves its input alone):

* :func:`smooth_tet_mesh` -- laplacian, smart_laplacian, odt, cvt, aspect_ratio,
  optimize; with and without flipping (thesis Algorithm 1);
* :func:`flip_tet_mesh` -- Delaunay (exact insphere; naive or guarded) or quality flips;
* :func:`remove_edges` -- the solid-angle paper's ES as general edge removal (rings up to 32);
* :func:`improve_tet_mesh` -- the combined pipeline (with or without node insertion:
  the solid-angle paper's NE / NF / NI and Stellar's cavity insertion,
  :mod:`~meshlab_smooth.tet.improve.cavity_insertion`).
"""

from meshlab_smooth.tet.improve.edge_removal import remove_edges
from meshlab_smooth.tet.improve.flips import flip_tet_mesh
from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh
from meshlab_smooth.tet.improve.smoothing import METHODS, smooth_tet_mesh

__all__ = ["METHODS", "flip_tet_mesh", "improve_tet_mesh", "remove_edges", "smooth_tet_mesh"]


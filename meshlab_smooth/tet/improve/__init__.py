"""Tetrahedral mesh improvement: smoothing, flips, edge removal, node operators
and the combined pipeline.

Public functions (each returns ``(TetMesh, stats)`` and leaves its input alone):

* :func:`smooth_tet_mesh` -- laplacian, smart_laplacian, odt, cvt, aspect_ratio,
  optimize; with and without flipping (thesis Algorithm 1);
* :func:`flip_tet_mesh` -- Delaunay (exact insphere; naive or guarded) or quality flips;
* :func:`remove_edges` -- the solid-angle paper's ES as general edge removal (rings up to 32);
* :func:`remove_faces` -- its inverse, multi-face removal with the best set of faces (Shewchuk 2002);
* :func:`improve_tet_mesh` -- the combined pipeline (with or without node insertion:
  the solid-angle paper's NE / NF / NI and Stellar's cavity insertion,
  :mod:`~meshlab_smooth.tet.improve.cavity_insertion`).

Its kernels have explicit numba signatures, so they compile when their module is imported
(about 40 s on a machine without the cache): this package imports them on first use of a
name, and the layers above import them inside the functions that run them.
"""

from importlib import import_module

from meshlab_smooth.tet.improve.methods import METHODS

_HOMES = {"remove_edges": "edge_removal", "remove_faces": "multiface_removal", "flip_tet_mesh": "flips",
          "improve_tet_mesh": "pipeline", "smooth_tet_mesh": "smoothing"}

__all__ = ["METHODS", "flip_tet_mesh", "improve_tet_mesh", "remove_edges", "remove_faces", "smooth_tet_mesh"]


def __getattr__(name):
    if name in _HOMES:
        return getattr(import_module(f"meshlab_smooth.tet.improve.{_HOMES[name]}"), name)
    raise AttributeError(f"module 'meshlab_smooth.tet.improve' has no attribute {name!r}")


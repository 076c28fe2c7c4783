"""The surface layer: :class:`SurfaceMesh` and its geometry, topology, features and projection."""

from meshlab_smooth.surface.convert import from_pymeshlab, from_trimesh, to_pymeshlab, to_trimesh
from meshlab_smooth.surface.merge import merge_close_vertices
from meshlab_smooth.surface.mesh import CSR, SurfaceMesh

__all__ = [
    "CSR",
    "SurfaceMesh",
    "from_pymeshlab",
    "to_pymeshlab",
    "from_trimesh",
    "to_trimesh",
    "merge_close_vertices",
]

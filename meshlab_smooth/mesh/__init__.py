"""Surface triangle mesh core: :class:`SurfaceMesh`, conversion and file I/O."""

from meshlab_smooth.mesh.surface import CSR, SurfaceMesh
from meshlab_smooth.mesh.pymeshlab_convert import from_pymeshlab, from_trimesh, to_pymeshlab, to_trimesh
from meshlab_smooth.mesh.cleanup import merge_close_vertices
from meshlab_smooth.mesh.io import load_surface, save_surface

__all__ = [
    "CSR",
    "SurfaceMesh",
    "from_pymeshlab",
    "to_pymeshlab",
    "from_trimesh",
    "to_trimesh",
    "merge_close_vertices",
    "load_surface",
    "save_surface",
]

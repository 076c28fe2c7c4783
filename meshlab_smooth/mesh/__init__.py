"""Surface triangle mesh core: :class:`SurfaceMesh`, conversion and file I/O."""

from meshlab_smooth.mesh.surface import CSR, SurfaceMesh
from meshlab_smooth.mesh.pymeshlab_convert import from_pymeshlab, from_trimesh, to_pymeshlab, to_trimesh

__all__ = ["CSR", "SurfaceMesh", "from_pymeshlab", "to_pymeshlab", "from_trimesh", "to_trimesh"]

"""Surface remeshing: split, collapse, flip and smooth until the worst triangles are gone
(:func:`remesh_surface`)."""

from meshlab_smooth.remeshing.quality_remeshing import remesh_surface

__all__ = ["remesh_surface"]

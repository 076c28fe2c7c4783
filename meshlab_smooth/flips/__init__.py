"""Edge flips on triangle surfaces (tetrahedral flips live in ``tet_*`` modules of this package).

* :mod:`.adjacency`: the mutable face adjacency (faces, neighbours, one face per
  vertex, locked edges) that numba kernels update in place, and star walks;
* :mod:`.surface_flip`: Delaunay flips (Lawson's queue) with the exact planar
  predicates and the surface rules; :func:`~.surface_flip.flip_to_delaunay`;
* :mod:`.nbgeom`: small numba vector helpers.
"""

"""Edge flips on triangle surfaces.

* :mod:`.surface_flip`: Delaunay flips (Lawson's queue) with the exact planar predicates and
  the surface rules (features, texture seams, normal deviation); :func:`~.surface_flip.flip_to_delaunay`.

The face adjacency they update lives in :mod:`meshlab_smooth.surface.topology`; planar
Delaunay flips are in :mod:`meshlab_smooth.delaunay.flips2d`, tetrahedral flips (2-3, 3-2,
4-4, edge removal) in :mod:`meshlab_smooth.delaunay.flips3d` and
:mod:`meshlab_smooth.tet.improve.flips`.
"""

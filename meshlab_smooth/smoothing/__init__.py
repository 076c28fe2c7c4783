"""Surface smoothing with immediate Delaunay flipping (the reference thesis's framework on surfaces).

Entry point: :func:`smooth_surface` (``method`` names one of :data:`METHODS`).
Modules: one per family of targets (:mod:`.laplace`, :mod:`.odt`, :mod:`.cvt`,
:mod:`.aspect_ratio`, :mod:`.angle_based`), the framework (:mod:`.framework`,
Algorithm 1 vectorized; :mod:`.sequential`, Algorithm 1 vertex by vertex), the
vertex operations of both (:mod:`.vertex_ops`) and the worst-element pass
(:mod:`.polish`). Projection onto the input and the vertex constraints are the
surface layer's (:mod:`meshlab_smooth.surface.projection`,
:mod:`meshlab_smooth.surface.features`).
"""

from meshlab_smooth.smoothing.framework import DEFAULT_MAX_DISTANCE, SCHEDULES, check_input, smooth_surface
from meshlab_smooth.smoothing.methods import METHODS, TARGETS, method_name

__all__ = ["METHODS", "TARGETS", "method_name", "SCHEDULES", "DEFAULT_MAX_DISTANCE", "check_input", "smooth_surface"]

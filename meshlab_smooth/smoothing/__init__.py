"""Surface smoothing with immediate Delaunay flipping (the reference thesis's framework on surfaces).

Entry point: :func:`smooth_surface` (``method`` names one of :data:`METHODS`).
Modules: one per family of targets (:mod:`.laplace`, :mod:`.odt`, :mod:`.cvt`,
:mod:`.aspect_ratio`, :mod:`.angle_based`), the framework (:mod:`.framework`,
Algorithm 1 vectorized; :mod:`.sequential`, Algorithm 1 vertex by vertex),
projection onto the input (:mod:`.projection`), vertex constraints
(:mod:`.constraints`) and the worst-element pass (:mod:`.polish`).
"""

from meshlab_smooth.smoothing.methods import METHODS, TARGETS, method_name

_FRAMEWORK = ("SCHEDULES", "check_input", "smooth_surface")


def __getattr__(name):
    # the framework imports the flips, which import this package's projection
    # kernels: load it on first use to keep the import graph acyclic
    if name in _FRAMEWORK:
        from meshlab_smooth.smoothing import framework

        return getattr(framework, name)
    raise AttributeError(f"module 'meshlab_smooth.smoothing' has no attribute {name!r}")


__all__ = ["METHODS", "TARGETS", "method_name", *_FRAMEWORK]

"""First use of the surface smoothing kernels: say once that they are being compiled.

numba compiles a kernel the first time it runs and caches it on disk (:mod:`meshlab_smooth.jit`);
the first smoothing filter after an install therefore waits for the compiler. This module tells
the user so, once, unless the kernels are cached already (``meshlab-smooth warmup``,
:mod:`meshlab_smooth.warmup`, compiles them ahead).
"""

from __future__ import annotations

import sys

from meshlab_smooth.flips.surface_flip import lawson_nb
from meshlab_smooth.smoothing.polish import polish_nb
from meshlab_smooth.surface.projection import face_distance_nb, walk_to_surface_nb

_NOTICE_GIVEN = False


def smoothing_kernels_cached() -> bool:
    """True when the kernels of a surface smoothing run are already in numba's disk cache."""

    for d in (lawson_nb, polish_nb, face_distance_nb, walk_to_surface_nb):
        cache = getattr(d, "_cache", None)
        try:
            if not cache._cache_file._load_index():  # empty or stale index (the source changed)
                return False
        except Exception:  # numba internals moved: assume cached, say nothing
            return True
    return True


def announce_compilation(quiet: bool = False) -> None:
    """Before a smoothing filter: if its kernels are not compiled yet, say so once (on stderr,
    unless ``quiet``)."""
    global _NOTICE_GIVEN
    if _NOTICE_GIVEN or quiet or smoothing_kernels_cached():
        return
    _NOTICE_GIVEN = True
    print("meshlab-smooth: compiling kernels, first run only (about two minutes; 'meshlab-smooth warmup' "
          "does it ahead)", file=sys.stderr, flush=True)

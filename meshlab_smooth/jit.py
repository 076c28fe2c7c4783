"""The package's one numba decorator: every kernel is compiled once per argument types and cached.

``kernel`` is ``numba.njit`` with ``cache=True``: compiled code is kept on disk
(next to the sources, or in ``NUMBA_CACHE_DIR``), so only the first run after an
install compiles (see :mod:`meshlab_smooth.warmup`).
"""

from __future__ import annotations

import os

import numba

if "NUMBA_THREADING_LAYER" not in os.environ:
    # parallel kernels: OpenMP, else numba's own workqueue; not TBB, whose detection warns
    # when an older TBB is installed
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]


def kernel(*args, **options):
    """``numba.njit(*args, **options)`` with ``cache=True`` by default."""
    options.setdefault("cache", True)
    return numba.njit(*args, **options)

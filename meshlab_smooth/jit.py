"""The package's one numba decorator: every kernel is compiled once per argument types and cached.

``kernel`` is ``numba.njit`` with ``cache=True``: compiled code is kept on disk
(next to the sources, or in ``NUMBA_CACHE_DIR``), so only the first run after an
install compiles (see :mod:`meshlab_smooth.warmup`).
"""

from __future__ import annotations

import numba

# No kernel runs in parallel (prange loops run in order): the threading layers numba finds without
# TBB are not safe both with fork() (OpenMP: forked children crash) and with threads (workqueue:
# concurrent kernels abort), and the package's users do both (multiprocessing, Dask).


def kernel(*args, **options):
    """``numba.njit(*args, **options)`` with ``cache=True`` by default."""
    options.setdefault("cache", True)
    return numba.njit(*args, **options)

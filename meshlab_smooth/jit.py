"""The package's one numba decorator: every kernel is compiled once per argument types and cached.

``kernel`` is ``numba.njit`` with ``cache=True``: compiled code is kept on disk
(next to the sources, or in ``NUMBA_CACHE_DIR``), so only the first run after an
install compiles (see :mod:`meshlab_smooth.warmup`).

numba checks a cached kernel against its own source file only, not against the files of
the kernels it calls, so after an edit of a callee (an editable install) a caller's cache
would run the old callee. :func:`drop_stale_caches` therefore drops every cached kernel of
the package when any of its sources changed since the caches were written.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

# No kernel runs in parallel (prange loops run in order): the threading layers numba finds without
# TBB are not safe both with fork() (OpenMP: forked children crash) and with threads (workqueue:
# concurrent kernels abort), and the package's users do both (multiprocessing, Dask).

PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = "kernel_sources.stamp"


def sources_stamp(root: Path = PACKAGE_DIR) -> str:
    """Digest of the path, size and modification time of every source file under ``root``."""
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root)}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _cache_dirs(root: Path) -> list[Path]:
    dirs = list(root.rglob("__pycache__"))
    custom = os.environ.get("NUMBA_CACHE_DIR")
    if custom and Path(custom).is_dir():
        dirs += [d for d in Path(custom).rglob("*") if d.is_dir() and "meshlab_smooth" in d.name]
    return dirs


def drop_stale_caches(root: Path = PACKAGE_DIR) -> int:
    """Delete the package's cached kernels if its sources changed since they were written.

    Returns the number of cache files deleted (0 when the stamp matches or the folder is
    read-only, as in an installed wheel, whose sources never change in place).
    """
    stamp_file = root / "__pycache__" / STAMP_NAME
    stamp = sources_stamp(root)
    try:
        if stamp_file.read_text() == stamp:
            return 0
    except OSError:
        pass
    dropped = 0
    for d in _cache_dirs(root):
        for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
            try:
                f.unlink()
                dropped += 1
            except OSError:
                pass
    try:
        stamp_file.parent.mkdir(exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:
        pass
    return dropped


drop_stale_caches()


def kernel(*args, **options):
    """``numba.njit(*args, **options)`` with ``cache=True`` by default."""
    options.setdefault("cache", True)
    return numba.njit(*args, **options)

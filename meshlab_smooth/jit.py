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

import ctypes
import hashlib
import importlib.metadata
import os
import sys
from pathlib import Path

import numba

#: the loop of the parallel kernels (a plain range where they are compiled serial)
prange = numba.prange
#: environment variable: the number of threads of the parallel kernels (1: serial)
THREADS_ENV = "MESHLAB_SMOOTH_THREADS"


def _load_tbb() -> bool:
    """Start numba's TBB threading layer; True if it runs.

    Kernels run in parallel only on TBB: the other layers numba finds are not safe both with
    fork() (OpenMP: forked children crash) and with threads (workqueue: concurrent kernels
    abort), and the package's users do both (multiprocessing, Dask). The ``tbb`` wheel puts
    libtbb in ``<prefix>/lib``, outside the loader's path, so it is loaded here, before
    pymeshlab loads the older libtbb it bundles (which numba refuses, and which pymeshlab runs
    on the newer one just as well). When pymeshlab was imported first, or there is no ``tbb``
    wheel, the kernels run serially.
    """
    import warnings

    try:
        files = importlib.metadata.distribution("tbb").files or []
    except importlib.metadata.PackageNotFoundError:
        files = []
    for f in files:
        if f.name in ("libtbb.so.12", "libtbb.12.dylib", "tbb12.dll"):
            try:
                ctypes.CDLL(str(f.locate()), mode=getattr(ctypes, "RTLD_GLOBAL", 0))
            except OSError:
                pass
            break
    previous = numba.config.THREADING_LAYER
    numba.config.THREADING_LAYER = "tbb"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            numba.get_num_threads()  # starts the layer, or raises
        return True
    except (ValueError, ImportError, OSError):
        numba.config.THREADING_LAYER = previous
        if files and "pymeshlab" in sys.modules:
            warnings.warn("meshlab_smooth runs its kernels on one thread: pymeshlab was imported first and "
                          "loaded its older libtbb; import meshlab_smooth before pymeshlab to use every core",
                          stacklevel=3)
        return False


#: True when the kernels declared ``parallel=True`` run on several threads (TBB running)
PARALLEL = _load_tbb()
if PARALLEL and os.environ.get(THREADS_ENV, "").strip().isdigit() and int(os.environ[THREADS_ENV]) >= 1:
    numba.set_num_threads(min(int(os.environ[THREADS_ENV]), numba.config.NUMBA_NUM_THREADS))

PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = "kernel_sources.stamp"
#: serial builds of the parallel kernels are cached apart (numba's cache index does not tell
#: them from the parallel ones), in this folder of the package's __pycache__
SERIAL_CACHE = "serial"
if not PARALLEL and "NUMBA_CACHE_DIR" not in os.environ:
    numba.config.CACHE_DIR = str(PACKAGE_DIR / "__pycache__" / SERIAL_CACHE if os.access(PACKAGE_DIR, os.W_OK)
                                 else Path.home() / ".cache" / "meshlab_smooth" / SERIAL_CACHE)


def sources_stamp(root: Path = PACKAGE_DIR) -> str:
    """Digest of the path, size and modification time of every source file under ``root``."""
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root)}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _cache_dirs(root: Path) -> list[Path]:
    dirs = list(root.rglob("__pycache__"))
    serial = root / "__pycache__" / SERIAL_CACHE
    if serial.is_dir():
        dirs += [d for d in serial.rglob("*") if d.is_dir()]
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
    """``numba.njit(*args, **options)`` with ``cache=True`` by default; ``parallel=True`` only
    where TBB is found (:data:`PARALLEL`; elsewhere ``prange`` loops run in order)."""
    options.setdefault("cache", True)
    if options.get("parallel") and not PARALLEL:
        options["parallel"] = False
    return numba.njit(*args, **options)


def threads() -> int:
    """Number of threads the parallel kernels use now (1 without TBB)."""
    return numba.get_num_threads() if PARALLEL else 1

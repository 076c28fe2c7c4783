"""Compile the numba kernels ahead, on every core: ``meshlab-smooth warmup``.

The kernels are compiled the first time they run and cached on disk (numba's
``cache=True``: next to the sources, or in ``NUMBA_CACHE_DIR``), so only the
first run after an install pays for the compilation: about two minutes for
the surface smoothers with flips and the distance checks, in one process (the
README's first command on 2 cores: 130 s, then 8 s once compiled).

* :func:`warmup` compiles the groups asked for (default: all) on ``jobs``
  processes at once and returns the seconds each took;
* a first smoothing filter calls :func:`meshlab_smooth.smoothing.first_run.announce_compilation`:
  when the smoothing kernels are not cached yet, it says so, once ("compiling kernels, first run
  only").

Each group runs the real code on a small mesh the package makes itself, so the
kernels are compiled for exactly the argument types the filters use.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .delaunay import delaunay_2d, delaunay_3d
from .errors import FilterError
from .flips.surface_flip import flip_to_delaunay
from .quality.summary import triangle_quality_summary
from .remeshing import remesh_surface
from .samples.generators import bumpy_torus_isosurface, square_delaunay
from .smoothing import smooth_surface
from .smoothing.methods import METHODS
from .tet.generate import generate_tet_mesh
from .tet import improve as tet_improve

#: the groups, in the order ``warmup`` lists them
GROUPS = ("surface-setup", "surface-flips", "surface-methods", "sequential", "planar", "remeshing", "tet",
          "delaunay")



def _tiny_surface():
    return bumpy_torus_isosurface(voxel_size=0.45)


def _compile_group(name: str) -> float:
    """Run group ``name`` (see :data:`GROUPS`); return its seconds."""
    t0 = time.perf_counter()

    if name == "surface-setup":
        # topology, targets, projection, the per-vertex checks, the distance guard's sampling
        s = _tiny_surface()
        smooth_surface(s, method="odt", iterations=2, delaunay_flips=False, polish=False)
        smooth_surface(s, method="odt", iterations=1, delaunay_flips=False, polish=False,
                       max_distance=1e-3 * s.bounding_box_diagonal)

        triangle_quality_summary(s)
    elif name == "surface-flips":
        # no sweeps: straight to the polish, which compiles the flips (and their guard)
        s = _tiny_surface()
        smooth_surface(s, method="odt", iterations=0, polish=True,
                       max_distance=1e-3 * s.bounding_box_diagonal)

        flip_to_delaunay(s, max_distance=1e-3 * s.bounding_box_diagonal)
    elif name == "surface-methods":
        s = _tiny_surface()
        for method in METHODS:
            smooth_surface(s, method=method, iterations=1, delaunay_flips=False, polish=False)
    elif name == "sequential":
        smooth_surface(_tiny_surface(), method="odt", iterations=1, schedule="sequential", polish=False)
    elif name == "planar":
        smooth_surface(square_delaunay(n_interior=30, n_per_side=4), method="odt", iterations=2)
    elif name == "remeshing":
        remesh_surface(_tiny_surface(), iterations=1, final_sweeps=1)
    elif name == "tet":
        import trimesh


        ball = trimesh.creation.icosphere(subdivisions=2)
        tet_improve.improve_tet_mesh(generate_tet_mesh(ball.vertices, ball.faces), max_rounds=2, time_limit=30.0)
    elif name == "delaunay":
        rng = np.random.default_rng(0)
        delaunay_2d(rng.random((200, 2)))
        delaunay_3d(rng.random((200, 3)))
    else:
        raise ValueError(f"unknown warmup group {name!r} (groups: {', '.join(GROUPS)})")
    return time.perf_counter() - t0


def warmup(groups=None, jobs: int | None = None) -> dict[str, float]:
    """Compile the kernels of ``groups`` (default: all of :data:`GROUPS`) on ``jobs`` processes
    (default: the number of cores); return the seconds of each group."""
    names = list(GROUPS if groups is None else groups)
    for n in names:
        if n not in GROUPS:
            raise FilterError(f"unknown warmup group {n!r} (groups: {', '.join(GROUPS)})")
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(names)))
    if jobs == 1:
        return {n: _compile_group(n) for n in names}
    import multiprocessing

    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        return dict(zip(names, pool.map(_compile_group, names)))

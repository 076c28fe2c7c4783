"""Run one smoother on one study input and read its speed from the stats it returns.

Both runners follow the thesis's Algorithm 1 ("A Comparative Study of Mesh
Smoothing Methods with Flipping in 2D and 3D", sec. 3.1): sweeps over the movable
vertices, each move followed by Delaunay flips (``flipflag``) or, without flips,
accepted only if the worst quality of the star does not drop.

* Triangle meshes: :func:`meshlab_smooth.smoothing.framework.smooth_surface` with
  the ``"sequential"`` schedule (Algorithm 1 exactly, vertex order shuffled from
  the study seed), no final worst-element polish (not in the thesis), boundary
  vertices fixed (the thesis smooths interior vertices only, ch. 4).
* Tet meshes: :func:`meshlab_smooth.tet.improve.smooth_tet_mesh`, boundary frozen,
  one sweep per call so that convergence can be detected (the tet smoother runs a
  fixed number of sweeps). Flip modes: ``"none"``, ``"naive"`` (the thesis's
  immediate flipping) and ``"guarded"`` (the package default, which refuses moves
  and flips that add slivers).

Convergence: a run stops when no vertex moved in a sweep, or the largest vertex
displacement of a sweep is below ``tolerance`` times the input's mean edge length
(and, for triangles, no edge flipped) -- the rule of ``smooth_surface``.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import FilterError
from meshlab_smooth.samples import jittered_patch, square_delaunay
from meshlab_smooth.smoothing.framework import smooth_surface
from meshlab_smooth.smoothing.methods import METHODS as SURFACE_METHODS
from meshlab_smooth.study.grading import element_edges
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet import improve as tet_improve  # its kernels compile on first use
from meshlab_smooth.tet.improve.methods import METHODS as TET_METHODS

#: flip modes per input kind, in report order
FLIP_MODES = {"planar": ("none", "flips"), "surface": ("none", "flips"), "tet": ("none", "naive", "guarded")}
#: default convergence tolerance (largest move / mean edge length), as smooth_surface's default
TOLERANCE = 1e-3
#: default sweep budgets
DEFAULT_ITERATIONS = {"planar": 50, "surface": 50, "tet": 10}


def surface_methods() -> tuple[str, ...]:
    """Smoothing methods of the triangle-mesh engine, in its order."""
    return tuple(SURFACE_METHODS)


def tet_methods() -> tuple[str, ...]:
    """Smoothing methods of the tet engine, in its order."""
    return tuple(TET_METHODS)


def methods_for(kind: str) -> tuple[str, ...]:
    """Methods available for an input kind."""
    return tet_methods() if kind == "tet" else surface_methods()


def run_surface(surface, method: str, flip_mode: str, iterations: int, tolerance: float, seed: int, name: str):
    """Smooth a triangle mesh; returns ``(smoothed SurfaceMesh, speed dict)``.

    Parameters
    ----------
    surface : SurfaceMesh
        Input (not modified).
    method : str
        A name of :func:`surface_methods`.
    flip_mode : {"none", "flips"}
        Without or with immediate Delaunay flips.
    iterations : int
        Sweep budget.
    tolerance : float
        Convergence tolerance (module docstring).
    seed : int
        Seed of the vertex visiting order.
    name : str
        Named in error messages.
    """
    if flip_mode not in FLIP_MODES["surface"]:
        raise FilterError(f"triangle meshes have flip modes {FLIP_MODES['surface']}, got {flip_mode!r}")
    out, st = smooth_surface(surface, method=method, iterations=iterations, tolerance=tolerance,
                             delaunay_flips=flip_mode == "flips", schedule="sequential", seed=seed,
                             polish=False, boundary="fixed", name=name)
    speed = {
        "seconds": float(st["seconds"]),
        "iterations": int(st["iterations"]),
        "converged": bool(st["converged"]),
        "moves": int(sum(st["moved"])),
        "flips": int(st.get("total_flips", sum(st["flips"]))),
    }
    return out, speed


def run_tet(tet, method: str, flip_mode: str, iterations: int, tolerance: float):
    """Smooth a tet mesh sweep by sweep; returns ``(smoothed TetMesh, speed dict)``.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified).
    method : str
        A name of :func:`tet_methods`.
    flip_mode : {"none", "naive", "guarded"}
        No flips, the thesis's immediate flipping, or sliver-guarded flipping.
    iterations : int
        Sweep budget.
    tolerance : float
        Convergence tolerance (module docstring).

    ``seconds`` is the sum of the smoother's own sweep times (without the per-call
    conversion to its work mesh, which a single multi-sweep call would do once).
    """

    if flip_mode not in FLIP_MODES["tet"]:
        raise FilterError(f"tet meshes have flip modes {FLIP_MODES['tet']}, got {flip_mode!r}")
    e = element_edges(tet.tets)
    h = float(np.linalg.norm(tet.points[e[:, 1]] - tet.points[e[:, 0]], axis=1).mean())
    cur = tet
    speed = {"seconds": 0.0, "iterations": 0, "converged": False, "moves": 0, "flips": 0}
    for _ in range(iterations):
        new, st = tet_improve.smooth_tet_mesh(cur, method=method, iterations=1, flip=flip_mode != "none",
                                  flip_mode="naive" if flip_mode == "naive" else "guarded",
                                  boundary="frozen")
        speed["seconds"] += float(st["seconds"])
        speed["iterations"] += 1
        speed["moves"] += int(st["moved"])
        speed["flips"] += int(st["flips"])
        if new.n_points != cur.n_points:
            raise FilterError(f"tet smoother {method!r} changed the vertex count ({cur.n_points} -> {new.n_points}); "
                              "the study compares vertices one by one")
        move = float(np.linalg.norm(new.points - cur.points, axis=1).max()) if new.n_points else 0.0
        cur = new
        if st["moved"] == 0 or move < tolerance * h:
            speed["converged"] = True
            break
    return cur, speed


def warm_up(plan) -> None:
    """Run every (kind, method, flip mode) of ``plan`` once on a tiny mesh.

    The smoothers' numba kernels compile on first use (tens of seconds without a
    warm cache); doing that here keeps compile time out of the measured seconds.

    Parameters
    ----------
    plan : iterable of (StudyInput, method, flip_mode)
    """
    tiny = {}
    for inp, method, mode in plan:
        key = (inp.kind, method, mode)
        if key in tiny:
            continue
        if inp.kind not in tiny:
            tiny[inp.kind] = _tiny_mesh(inp.kind, square_delaunay, jittered_patch)
        tiny[key] = True
        if inp.kind == "tet":
            run_tet(tiny["tet"], method, mode, 1, TOLERANCE)
        else:
            run_surface(tiny[inp.kind], method, mode, 1, TOLERANCE, 0, "warm-up mesh")


def _tiny_mesh(kind, square_delaunay, jittered_patch):
    if kind == "planar":
        return square_delaunay(n_interior=20, n_per_side=4)
    if kind == "surface":
        return jittered_patch(n=4)

    # an octahedron-like closed surface: a tet mesh with a few interior points
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=1)
    return generate_tet_mesh(ico.vertices, ico.faces, mode="thesis", name="warm-up sphere")

"""Combined tetrahedral mesh improvement: smoothing, flips, edge removal and node
operators driven by a queue of bad tets.

The schedule follows Klingner & Shewchuk's Stellar ("Aggressive tetrahedral mesh
improvement", IMR 2007) in spirit: every round collects the tets whose quality is
below a threshold, worst first, and for each tries the cheapest local change that
raises the worst quality of the tets it touches: 2-3 / 3-2 / 4-4 flips, edge
removal with the best ring triangulation (the solid-angle paper's ES generalised), then
optimization-based smoothing of their vertices, then (with ``insert_nodes``)
edge contraction, the solid-angle paper's node operators NE / NF / NI, and Stellar's vertex
insertion with a quality-maximising cavity
(:mod:`~meshlab_smooth.tet.improve.cavity_insertion`), which frees the tets that
hang on frozen boundary vertices. Rounds run in stages of rising threshold
(:data:`STAGES`, then ``threshold``: the slivers first, then the wide queue); a
stage ends after ``patience`` rounds without progress: a better worst tet or,
once the worst tet owns a frozen boundary triangle on which no better tet exists
(its quality cannot rise), 1% fewer tets below the threshold. Every accepted change
strictly raises the local minimum, so the worst quality of the mesh never drops,
no tet is ever inverted or flat (exact ``orient3d``), and with the boundary frozen
the boundary triangles and the volume are exactly those of the input.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.improve._core import C_NPTS, V_FIXED, WorkMesh
from meshlab_smooth.tet.improve.bounds import MEASURE_CODES, best_apex_quality
from meshlab_smooth.tet.improve.cavity_insertion import cavity_insertion_sweep
from meshlab_smooth.tet.improve.edge_removal import edge_removal_sweep
from meshlab_smooth.tet.improve.flips import quality_flip_sweep
from meshlab_smooth.tet.improve.node_operators import EDGE_LE, EDGE_LE_LT, contraction_sweep, insertion_sweep
from meshlab_smooth.tet.improve.smoothing import ACCEPT_IMPROVE, M_OPTIMIZE, smooth_sweep
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.untangle import untangle_tet_mesh

#: Default quality below which a tet is worked on (combined measure: about 35 deg
#: of dihedral / 0.29 of normalized solid angle). On the benchmark inputs a queue
#: this narrow reaches a better worst quality, sooner, than a wider one (0.6).
DEFAULT_THRESHOLD = 0.5
#: Thresholds of earlier stages (those below ``threshold`` are used first). A first
#: stage on the slivers alone (0.15: about a 10 deg dihedral or a radius ratio of 8)
#: removes them before the wide queue spends its time on fair tets: on blub it ends
#: with 0 slivers in 17 s where the single 0.5 stage left 125 after 100 s.
STAGES: tuple = (0.15,)
#: Cavity insertion settings (see :func:`~meshlab_smooth.tet.improve.cavity_insertion.insert_at`):
#: search depth (face hops), tries per tet (best scored candidates), passes per try,
#: neighbour relaxation rounds and the share of the old worst a smoothed star must
#: reach before its neighbours are relaxed. Tuned on the benchmark torus: these reach
#: its 30 deg / 0.25 target in about a third of the time of wider settings.
CAVITY_DEPTH = 6
CAVITY_TRIES = 2
CAVITY_PASSES = 2
CAVITY_RELAX = 2
CAVITY_RELAX_FROM = 0.9
#: Node insertion stops once the mesh has this many times the input's tets. On the benchmark
#: inputs the pipeline ends at 1.03-1.3x; where a frozen boundary of near-degenerate
#: triangles (a raw marching-cubes surface) pins the worst tets, insertion would otherwise go
#: on for minutes (105k -> 464k tets in 8 min on the bundled torus) without lifting them.
MAX_GROWTH = 2.0


def _bad_mask(wm: WorkMesh, threshold: float) -> np.ndarray:
    high = wm.high
    return (wm.Q[:high] < threshold) & (wm.T[:high, 0] >= 0)


def _bad(wm: WorkMesh, threshold: float) -> np.ndarray:
    """Live tets below ``threshold``, worst first."""
    ids = np.flatnonzero(_bad_mask(wm, threshold))
    return ids[np.argsort(wm.Q[ids], kind="stable")]


def _at_boundary_bound(wm: WorkMesh, cache: dict) -> bool:
    """True if the worst tet owns a boundary face on which no tet is better
    (:func:`~meshlab_smooth.tet.improve.bounds.best_apex_quality`): with the
    boundary frozen that face keeps a tet, so the worst quality cannot rise."""
    if wm.boundary != "frozen" or wm.quality not in MEASURE_CODES:
        return False
    high = wm.high
    q = np.where(wm.T[:high, 0] >= 0, wm.Q[:high], np.inf)
    t = int(np.argmin(q))
    for i in range(4):
        if wm.N[t, i] >= 0:
            continue
        face = tuple(sorted(int(wm.T[t, j]) for j in range(4) if j != i))
        if face not in cache:
            cache[face] = best_apex_quality(wm.P[list(face)], wm.quality)[0]
        if q[t] >= cache[face] * (1.0 - 1e-3):  # the optimizer's tolerance
            return True
    return False


#: Bad tets handed to a sweep kernel at once: between chunks the time limit is checked.
CHUNK = 2048


def _run(wm: WorkMesh, sweep, tets, *args, deadline: float | None = None):
    """Run a sweep kernel over ``tets`` in chunks of :data:`CHUNK`, growing the arrays and
    retrying a chunk while the kernel reports full; no new chunk starts after ``deadline``
    (``time.perf_counter()`` seconds). Every chunk leaves a valid mesh."""
    total = 0
    for start in range(0, len(tets), CHUNK):
        if deadline is not None and start > 0 and time.perf_counter() > deadline:
            break
        chunk = tets[start:start + CHUNK]
        for _ in range(20):
            done, full = sweep(*wm.arrays, chunk, *args)
            total += done
            if not full:
                break
            wm.ensure(max(len(wm.T) // 2, 1024), max(len(wm.P) // 2, 256))
    return total


def improve_work_mesh(wm: WorkMesh, *, insert_nodes: bool = True, max_rounds: int = 30,
                      time_limit: float | None = None, threshold: float = DEFAULT_THRESHOLD,
                      max_ring: int = 20, edge_choice: str = "LE", smooth_iter: int = 8,
                      contract: bool = True, patience: int = 3, band: float = np.inf,
                      cavity: bool = True, max_growth: float = MAX_GROWTH, progress=None) -> dict:
    """:func:`improve_tet_mesh` on a :class:`WorkMesh`, in place; returns statistics."""
    if edge_choice not in ("LE", "LT"):
        raise MeshInputError(f"edge_choice must be 'LE' or 'LT', got {edge_choice!r}")
    ec = EDGE_LE if edge_choice == "LE" else EDGE_LE_LT
    t0 = time.perf_counter()
    stats = {"rounds": 0, "flips": 0, "edge_removals": 0, "smoothed": 0, "insertions": 0,
             "contractions": 0, "cavity_insertions": 0, "initial_min_quality": wm.min_quality(),
             "stopped_at_boundary_bound": False}
    bound_cache: dict = {}
    stall = 0
    best = stats["initial_min_quality"]
    # stages of rising thresholds: the worst tets first get all the effort, then a
    # wider queue polishes what the first stage could not reach
    stages = [t for t in STAGES if t < threshold] + [threshold]
    stage = 0
    deadline = None if time_limit is None else t0 + time_limit

    tet_cap = max_growth * wm.n_tets

    def over_time() -> bool:
        return deadline is not None and time.perf_counter() > deadline

    rnd = 0
    stage_rounds = 0
    n_bad_best = None
    while True:
        threshold = min(stages[stage], wm.min_quality() + band)
        bad = _bad(wm, threshold)
        if len(bad) == 0:
            if stage + 1 == len(stages):
                break
            stage, stage_rounds, stall, n_bad_best = stage + 1, 0, 0, None
            continue
        # a round on a large queue can take long: the time limit is also checked
        # between its sweeps and between chunks of a sweep (each leaves a valid mesh)
        n = _run(wm, quality_flip_sweep, bad, wm.qm, threshold, wm.boundary == "slide", deadline=deadline)
        stats["flips"] += n
        n = _run(wm, edge_removal_sweep, _bad(wm, threshold), wm.qm, max_ring, threshold, deadline=deadline)
        stats["edge_removals"] += n
        bad = _bad(wm, threshold)
        verts = np.unique(wm.T[bad].ravel())
        verts = verts[wm.VF[verts] != V_FIXED]
        moved = 0
        if not over_time():
            moved = smooth_sweep(*wm.arrays, verts, M_OPTIMIZE, wm.qm, ACCEPT_IMPROVE, False, False,
                                 smooth_iter)[0]
        stats["smoothed"] += moved
        if contract and not over_time():
            n = _run(wm, contraction_sweep, _bad(wm, threshold), wm.qm, threshold, deadline=deadline)
            stats["contractions"] += n
        inserting = insert_nodes and wm.n_tets < tet_cap
        if inserting and not over_time():
            wm.ensure(4096, 1024)
            n = _run(wm, insertion_sweep, _bad(wm, threshold), wm.qm, threshold, ec, True, True, True,
                     smooth_iter, deadline=deadline)
            stats["insertions"] += n
        if inserting and cavity and not over_time():
            n = _run(wm, cavity_insertion_sweep, _bad(wm, threshold), wm.qm, threshold, CAVITY_DEPTH,
                     smooth_iter, threshold, CAVITY_PASSES, CAVITY_TRIES, CAVITY_RELAX, CAVITY_RELAX_FROM,
                     deadline=deadline)
            stats["cavity_insertions"] += n
        rnd += 1
        stage_rounds += 1
        stats["rounds"] = rnd
        q = wm.min_quality()
        n_bad = int(np.count_nonzero(_bad_mask(wm, threshold)))
        if progress is not None:
            progress(rnd, q, n_bad, time.perf_counter() - t0)
        # progress: a better worst tet, or (once the worst is pinned by a frozen
        # boundary triangle) clearly fewer tets below the stage's threshold
        at_bound = _at_boundary_bound(wm, bound_cache)
        stats["stopped_at_boundary_bound"] = at_bound
        if q > best + 1e-9 or (at_bound and n_bad_best is not None and n_bad < 0.99 * n_bad_best):
            best = max(best, q)
            stall = 0
        else:
            stall += 1
        n_bad_best = n_bad if n_bad_best is None else min(n_bad_best, n_bad)
        if stall >= patience or stage_rounds >= max_rounds:
            if stage + 1 == len(stages):
                break
            stage, stage_rounds, stall, n_bad_best = stage + 1, 0, 0, None
        if over_time():
            break
    stats["final_min_quality"] = wm.min_quality()
    stats["seconds"] = time.perf_counter() - t0
    stats["n_points"] = int(wm.cnt[C_NPTS])
    stats["n_tets"] = wm.n_tets
    return stats


def improve_tet_mesh(tet: TetMesh, *, quality: str = "combined", insert_nodes: bool = True,
                     boundary: str = "frozen", max_rounds: int = 30, time_limit: float | None = None,
                     threshold: float = DEFAULT_THRESHOLD, max_ring: int = 20, edge_choice: str = "LE",
                     contract: bool = True, cavity: bool = True, feature_angle: float = 30.0,
                     verbose: bool = False):
    """Improve a tet mesh with the combined pipeline.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified).
    quality : {"combined", "min_dihedral", "solid_angle"}, default "combined"
        Measure whose worst value is raised (see :mod:`~meshlab_smooth.tet.improve._kernels`).
    insert_nodes : bool, default True
        Also use the solid-angle paper's node operators NE / NF / NI (vertex set changes).
        False keeps the vertex set fixed (smoothing and flips only; ``contract``
        is then ignored too).
    boundary : {"frozen", "slide"}, default "frozen"
        Boundary triangles unchanged, or boundary vertices sliding on planar fans
        and straight feature curves (2-2 flips on coplanar boundary faces).
    max_rounds : int, default 30
        Rounds over the queue of bad tets, per stage.
    time_limit : float, optional
        Seconds after which no new round starts; default none.
    threshold : float, default 0.5
        Quality below which a tet is queued (1 is the regular tet).
    max_ring : int, default 20
        Largest edge ring considered by edge removal.
    edge_choice : {"LE", "LT"}, default "LE"
        Seed 0's choice of the edge NE splits first: the longest edge, or the
        longest edge of the largest triangle.
    contract : bool, default True
        Try edge contraction (node removal) on bad tets (only with ``insert_nodes``).
    cavity : bool, default True
        Also insert vertices with a quality-maximising cavity (Stellar; only with
        ``insert_nodes``), see :mod:`~meshlab_smooth.tet.improve.cavity_insertion`.
        (``improve_work_mesh`` also takes ``patience``, default 3: rounds without a
        better worst quality before stopping, ``band``, default inf: work only on
        tets within this much of the current worst, and ``max_growth``, default 2:
        no node insertion once the mesh has this many times the input's tets.)
    feature_angle : float, default 30.0
        Feature edge angle (degrees) for ``boundary="slide"``.
    verbose : bool, default False
        Print one progress line per round.

    A tangled input (tets inverted by their positions, ``TetMesh.inverted_tets``) is first
    untangled by moving interior vertices (:mod:`meshlab_smooth.tet.untangle`,
    ``stats["untangle"]``); if some tets stay inverted, the pipeline does not run, the
    untangled-as-far-as-possible mesh is returned with ``stats["inverted_tets"]`` and a warning.

    Returns
    -------
    (TetMesh, dict)
        The improved mesh and statistics (operation counts, rounds, seconds,
        initial and final worst quality, and ``stopped_at_boundary_bound``: the
        rounds ended because the worst tet sits on a boundary triangle that allows
        no better tet, see :mod:`~meshlab_smooth.tet.improve.bounds`).
    """
    untangled = None
    if (tet.orientation() < 0).any():
        # a tangled mesh: interior vertices move until no tet is inverted, then the pipeline runs
        tet, untangled = untangle_tet_mesh(tet, verbose=verbose)
        if untangled["inverted_after"]:
            warnings.warn(f"{tet.name}: {untangled['inverted_after']} tets stay inverted after untangling (tet ids "
                          f"{untangled['remaining_tets'][:10]}): the quality pipeline did not run", stacklevel=2)
            return tet, {"untangle": untangled, "rounds": 0, "inverted_tets": untangled["inverted_after"]}
    wm = WorkMesh(tet, quality=quality, boundary=boundary, feature_angle=feature_angle,
                  spare=0.5 if insert_nodes else 0.2)
    progress = None
    if verbose:
        def progress(rnd, q, nbad, sec):
            print(f"round {rnd}: worst {quality} quality {q:.4f}, {nbad} bad tets, {sec:.1f} s", flush=True)
    stats = improve_work_mesh(wm, insert_nodes=insert_nodes, max_rounds=max_rounds, time_limit=time_limit,
                              threshold=threshold, max_ring=max_ring, edge_choice=edge_choice,
                              contract=contract and insert_nodes, cavity=cavity, progress=progress)
    if untangled is not None:
        stats["untangle"] = untangled
    stats["inverted_tets"] = 0
    return wm.to_tetmesh(), stats

"""Combined tetrahedral mesh improvement: smoothing, flips, edge removal and node
operators driven by a queue of bad tets.

The schedule follows Klingner & Shewchuk's Stellar ("Aggressive tetrahedral mesh
improvement", IMR 2007) in spirit: every round collects the tets whose quality is
below a threshold, worst first, and for each tries the cheapest local change that
raises the worst quality of the tets it touches: 2-3 / 3-2 / 4-4 flips, edge
removal with the best ring triangulation (the solid-angle paper's ES generalised), its inverse
multi-face removal (:mod:`~meshlab_smooth.tet.improve.multiface_removal`), then
optimization-based smoothing of their vertices, then (with ``insert_nodes``)
edge contraction, the solid-angle paper's node operators NE / NF / NI, and Stellar's vertex
insertion with a quality-maximising cavity
(:mod:`~meshlab_smooth.tet.improve.cavity_insertion`), which frees the tets that
hang on frozen boundary vertices. Rounds run in stages of rising threshold
(:data:`STAGES`, then ``threshold``: the slivers first, then the wide queue; the run ends
when no tet is below ``threshold``, the quality target); a stage ends after ``patience`` rounds
without progress: a better worst tet or, once the worst tet owns a frozen boundary triangle on
which no better tet exists (its quality cannot rise), 1% fewer tets below the threshold. With node insertion, a first
phase runs the stages with the vertex set fixed (flips, edge removal, smoothing: cheap, and they
lift most of the mesh), then the node operators join. The run has a time budget by default
(:func:`default_time_limit`, growing with the tets and the slivers of the input), and node
insertion stops at ``max_growth`` times the input's tets, or GROWTH_FLOOR more tets where that is
more (checked between small chunks of the insertion sweeps, so that it holds). A stage that stalls
with a few tets below its threshold also works on the tets around them as the last stage would
(a local round). Every accepted change
strictly raises the local minimum (but the surface mode's shape pass, undone where it does not
pay), so the worst quality of the mesh never drops,
no tet is ever inverted or flat (exact ``orient3d``), and with the boundary frozen
the boundary triangles and the volume are exactly those of the input. ``boundary="remesh"``
first rebuilds the mesh from its remeshed boundary (:mod:`~meshlab_smooth.tet.improve.rebuild`),
then runs the surface mode on it.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.smoothing.framework import resolve_max_distance
from meshlab_smooth.tet.improve._core import (
    B_CURVE,
    B_SURFACE,
    C_NPTS,
    IMPROVE_BOUNDARY_MODES,
    V_FIXED,
    WorkMesh,
    check_boundary_mode,
)
from meshlab_smooth.tet.improve.boundary_surface import boundary_collapse_sweep, boundary_edge_sweep, surface_smooth_sweep
from meshlab_smooth.tet.improve.bounds import MEASURE_CODES, best_apex_quality
from meshlab_smooth.tet.improve.budget import DEFAULT_THRESHOLD, default_time_limit
from meshlab_smooth.tet.improve.cavity_insertion import cavity_insertion_sweep
from meshlab_smooth.tet.improve.edge_removal import edge_removal_sweep
from meshlab_smooth.tet.improve.flips import quality_flip_sweep
from meshlab_smooth.tet.improve.multiface_removal import MAX_FACES, multiface_removal_sweep, removal_scratch
from meshlab_smooth.tet.improve.node_operators import EDGE_LE, EDGE_LE_LT, contraction_sweep, insertion_sweep
from meshlab_smooth.tet.improve.rebuild import rebuild_tet_mesh
from meshlab_smooth.tet.improve.regions import keeps_cell_data
from meshlab_smooth.tet.improve.smoothing import ACCEPT_IMPROVE, M_OPTIMIZE, smooth_sweep
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.untangle import untangle_tet_mesh

#: Thresholds of earlier stages (those below ``threshold`` are used first). A first
#: stage on the slivers alone (0.15: about a 10 deg dihedral or a radius ratio of 8)
#: removes them before the wide queue spends its time on fair tets: on blub it ends
#: with 0 slivers in 17 s where the single 0.5 stage left 125 after 100 s.
STAGES: tuple = (0.15,)
#: The stages of ``boundary="surface"``, whose vertex-fixed phase runs the first one only. With the
#: boundary's splits and merges the worst tets move for longer, and a queue that widens in steps
#: keeps the effort on them: spot 19.2 -> 23.8 deg, capsule 4.3 -> 4.7, bob 34.9 -> 33.0, blub
#: 11.6 -> 11.6 within the default budget (the single 0.5 stage after 0.15, and the full
#: vertex-fixed phase, against these).
SURFACE_STAGES: tuple = (0.15, 0.25, 0.35)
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
#: ... but a small mesh may always grow by this many tets: a 249-tet box whose worst tets have two
#: boundary faces at an edge of the box needs about 4x its tets to lift them (combined quality
#: 0.109 at the 2x cap, 0.167 with the floor, no time limit; a few thousand tets cost little time)
GROWTH_FLOOR = 1000
#: A stage that stalls with at most this many tets below its threshold gets a local round: the
#: tets around them (sharing a vertex) are worked on as the last stage would (its threshold),
#: which a stuck tet often needs first (its neighbours smoothed and split), without the last
#: stage's queue over the whole mesh (the 249-tet box: 0.109 -> 0.16 within its default budget)
LOCAL_MAX = 64


def growth_cap(n_tets: int, max_growth: float, growth_floor: int = GROWTH_FLOOR) -> float:
    """Tets after which node insertion stops: ``max_growth`` times ``n_tets``, and at least
    ``n_tets + growth_floor``."""
    return max(max_growth * n_tets, n_tets + growth_floor)


#: A round counts as progress when it lifts the worst quality by this share (or, at the frozen
#: boundary's bound, removes 1% of the bad tets): ``patience`` rounds without it end a stage. Any
#: gain at all let the wide stage crawl on (a 756-tet annulus: 10 rounds, 7 s, for 6% of its worst).
MIN_GAIN = 0.005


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


#: Most bad tets handed to a sweep kernel at once: between chunks the time limit is checked.
CHUNK = 2048


def _run(wm: WorkMesh, sweep, tets, *args, deadline: float | None = None, tet_cap: float | None = None):
    """Run a sweep kernel over ``tets`` in chunks, growing the arrays and retrying a chunk while
    the kernel reports full; no new chunk starts after ``deadline`` (``time.perf_counter()``
    seconds) or once the mesh has ``tet_cap`` tets. Every chunk leaves a valid mesh, and the
    kernel visits the tets in the same order whatever the chunks (the same result).

    Chunks start small and grow to :data:`CHUNK`; with a deadline, a chunk is sized from the
    seconds per tet of the one before so that it ends well before the deadline (the insertion
    sweeps took about 0.4 ms per queued tet on a small annulus: a full chunk, about a second)."""
    total = 0
    start = 0
    size = FIRST_CHUNK
    while start < len(tets):
        if deadline is not None and start > 0 and time.perf_counter() > deadline:
            break
        n = size
        if tet_cap is not None:
            room = tet_cap - wm.n_tets
            if room <= 0:
                break
            # an operation adds at most a ring's worth of tets: a chunk cannot overshoot the cap much
            n = int(min(n, max(1, room // GROWTH_PER_OPERATION)))
        chunk = tets[start:start + n]
        start += n
        t0 = time.perf_counter()
        for _ in range(20):
            done, full = sweep(*wm.arrays, chunk, *args)
            total += done
            if not full:
                break
            wm.ensure(max(len(wm.T) // 2, 1024), max(len(wm.P) // 2, 256))
        size = min(2 * size, CHUNK)
        if deadline is not None:
            per_tet = (time.perf_counter() - t0) / len(chunk)
            left = deadline - time.perf_counter()
            if per_tet > 0:
                size = int(min(size, max(FIRST_CHUNK // 4, 0.5 * left / per_tet)))
    return total


#: The first chunk of a sweep (:func:`_run`), tets.
FIRST_CHUNK = 64


#: Most tets one node operator or cavity insertion adds (an edge split of a ring of 20 tets:
#: 20; a cavity is re-filled with about twice its tets): the chunk size that keeps ``max_growth``.
GROWTH_PER_OPERATION = 32


def _move_boundary(wm: WorkMesh, stats: dict, threshold: float, max_ring: int, smooth_iter: int,
                   deadline: float | None, split: bool, tet_cap: float) -> None:
    """Surface mode: flip the boundary edges of the bad tets, split them (``split``: in the node
    phase, below ``tet_cap`` tets), then move their boundary vertices on the input surface
    (:mod:`~meshlab_smooth.tet.improve.boundary_surface`)."""
    t0 = time.perf_counter()
    limit = -1.0 if wm.max_distance is None else wm.max_distance

    # the sweeps read the arrays afresh at every chunk: _run may grow them between chunks
    def flips(*arrays_and_tets):
        return boundary_edge_sweep(*arrays_and_tets, wm.qm, threshold, wm.boundary_arrays, wm.surface.arrays, limit,
                                   max_ring, smooth_iter, False, False)

    def collapses(*arrays_and_tets):
        return boundary_collapse_sweep(*arrays_and_tets, wm.qm, threshold, wm.boundary_arrays, wm.surface.arrays,
                                       limit)

    def splits(*arrays_and_tets):
        return boundary_edge_sweep(*arrays_and_tets, wm.qm, threshold, wm.boundary_arrays, wm.surface.arrays, limit,
                                   max_ring, smooth_iter, True, False)

    stats["boundary_flips"] += _run(wm, flips, wm.bad_sorted(threshold), deadline=deadline)
    if split:
        stats["boundary_collapses"] += _run(wm, collapses, wm.bad_sorted(threshold), deadline=deadline)
    if split and wm.n_tets < tet_cap:
        stats["boundary_splits"] += _run(wm, splits, wm.bad_sorted(threshold), deadline=deadline, tet_cap=tet_cap)
    verts = np.unique(wm.T[wm.bad_sorted(threshold)].ravel())
    verts = verts[(wm.BK[verts] == B_SURFACE) | (wm.BK[verts] == B_CURVE)]
    if len(verts) and (deadline is None or time.perf_counter() < deadline):
        stats["boundary_moved"] += surface_smooth_sweep(wm.P, wm.T, wm.N, wm.VT, wm.Q, wm.MARK, wm.cnt, verts, wm.qm,
                                                        wm.boundary_arrays, wm.surface.arrays, limit, smooth_iter)
    stats["boundary_seconds"] += time.perf_counter() - t0


#: Most passes of the boundary's shape pass (:func:`_refine_boundary`)
REFINE_PASSES = 8


def _refine_boundary(wm: WorkMesh, stats: dict, threshold: float, max_ring: int, smooth_iter: int,
                     deadline: float | None) -> None:
    """Surface mode, before the quality rounds: the boundary triangles of the tets below
    ``threshold`` are reshaped whatever the tets' quality, which no single quality-driven change
    can do for a band of long thin triangles (each split there leaves the worst tet as bad):
    their edges longer than twice the local size are split, their edges flipped where the
    triangles' smallest angle grows, pass after pass (``refine`` of
    :func:`~meshlab_smooth.tet.improve.boundary_surface.boundary_edge_sweep`, at most
    :data:`REFINE_PASSES`), within the distance budget and the time limit (not the growth cap:
    the size field bounds it); the rounds then lift the tets (:func:`improve_work_mesh` undoes
    the pass if they cannot)."""
    t0 = time.perf_counter()
    limit = -1.0 if wm.max_distance is None else wm.max_distance

    def sweep(split):
        def run(*arrays_and_tets):
            return boundary_edge_sweep(*arrays_and_tets, wm.qm, threshold, wm.boundary_arrays, wm.surface.arrays,
                                       limit, max_ring, smooth_iter, split, True)
        return run

    for _ in range(REFINE_PASSES):
        if deadline is not None and time.perf_counter() > deadline:
            break
        n = _run(wm, sweep(True), wm.bad_sorted(threshold), deadline=deadline)
        f = _run(wm, sweep(False), wm.bad_sorted(threshold), deadline=deadline)
        stats["refine_splits"] += n
        stats["refine_flips"] += f
        if n == 0 and f == 0:
            break
    stats["boundary_seconds"] += time.perf_counter() - t0


def _insert(wm: WorkMesh, stats: dict, queue, threshold: float, ec: int, smooth_iter: int, cavity: bool,
            deadline: float | None, tet_cap: float) -> None:
    """The node operators (NE / NF / NI, then cavity insertion) over the tets ``queue()`` gives
    (worst first; asked again before each sweep), below ``tet_cap`` tets."""
    if wm.n_tets >= tet_cap or (deadline is not None and time.perf_counter() > deadline):
        return
    wm.ensure(4096, 1024)
    stats["insertions"] += _run(wm, insertion_sweep, queue(), wm.qm, threshold, ec, True, True, True, smooth_iter,
                                deadline=deadline, tet_cap=tet_cap)
    if cavity and wm.n_tets < tet_cap and (deadline is None or time.perf_counter() <= deadline):
        stats["cavity_insertions"] += _run(wm, cavity_insertion_sweep, queue(), wm.qm, threshold, CAVITY_DEPTH,
                                           smooth_iter, threshold, CAVITY_PASSES, CAVITY_TRIES, CAVITY_RELAX,
                                           CAVITY_RELAX_FROM, deadline=deadline, tet_cap=tet_cap)


def _smooth_tets(wm: WorkMesh, tets: np.ndarray, smooth_iter: int) -> int:
    """Optimization-based smoothing of the vertices of ``tets`` that may move; returns how many moved."""
    verts = np.unique(wm.T[tets].ravel())
    verts = verts[wm.VF[verts] != V_FIXED]
    return int(smooth_sweep(*wm.arrays, verts, M_OPTIMIZE, wm.qm, ACCEPT_IMPROVE, False, False, smooth_iter)[0])


def _local_round(wm: WorkMesh, stats: dict, threshold: float, wide: float, ec: int, smooth_iter: int,
                 cavity: bool, deadline: float | None, tet_cap: float) -> None:
    """The tets sharing a vertex with the few tets below ``threshold`` (at most LOCAL_MAX), as the
    last stage would treat them (queue below ``wide``): smoothing, then the node operators."""
    bad = wm.bad_sorted(threshold)
    if not 0 < len(bad) <= LOCAL_MAX:
        return
    stuck = np.unique(wm.T[bad].ravel())

    def near() -> np.ndarray:  # the tets below ``wide`` with a vertex of the stuck ones, worst first
        return wm.bad_sorted(wide, touching=stuck)

    stats["smoothed"] += _smooth_tets(wm, near(), smooth_iter)
    _insert(wm, stats, near, wide, ec, smooth_iter, cavity, deadline, tet_cap)
    stats["local_rounds"] += 1


def _rounds(wm: WorkMesh, stats: dict, *, insert_nodes: bool, contract: bool, cavity: bool, max_rounds: int,
            threshold: float, max_ring: int, ec: int, smooth_iter: int, patience: int, band: float,
            tet_cap: float, deadline: float | None, t0: float, phase: str, progress) -> None:
    """Rounds over the queue of bad tets, stage after stage, until the last stage stalls."""
    bound_cache: dict = {}
    face_scratch = removal_scratch(MAX_FACES)
    stall = 0
    best = wm.min_quality()
    # stages of rising thresholds: the worst tets first get all the effort, then a
    # wider queue polishes what the first stage could not reach
    stages = [t for t in (SURFACE_STAGES if wm.boundary == "surface" else STAGES) if t < threshold] + [threshold]
    stage = 0

    def over_time() -> bool:
        return deadline is not None and time.perf_counter() > deadline

    stage_rounds = 0
    n_bad_best = None
    while not over_time():
        threshold = min(stages[stage], wm.min_quality() + band)
        bad = wm.bad_sorted(threshold)
        if len(bad) == 0:
            if stage + 1 == len(stages):
                break
            stage, stage_rounds, stall, n_bad_best = stage + 1, 0, 0, None
            continue
        # a round on a large queue can take long: the time limit is also checked
        # between its sweeps and between chunks of a sweep (each leaves a valid mesh)
        n = _run(wm, quality_flip_sweep, bad, wm.qm, threshold, wm.boundary == "slide", deadline=deadline)
        stats["flips"] += n
        n = _run(wm, edge_removal_sweep, wm.bad_sorted(threshold), wm.qm, max_ring, threshold, deadline=deadline)
        stats["edge_removals"] += n
        n = _run(wm, multiface_removal_sweep, wm.bad_sorted(threshold), wm.qm, MAX_FACES, threshold, face_scratch,
                 deadline=deadline)
        stats["face_removals"] += n
        if not over_time():
            stats["smoothed"] += _smooth_tets(wm, wm.bad_sorted(threshold), smooth_iter)
        if wm.boundary == "surface" and not over_time():
            _move_boundary(wm, stats, threshold, max_ring, smooth_iter, deadline, insert_nodes, tet_cap)
        if contract and not over_time():
            n = _run(wm, contraction_sweep, wm.bad_sorted(threshold), wm.qm, threshold, deadline=deadline)
            stats["contractions"] += n
        if insert_nodes:
            _insert(wm, stats, lambda: wm.bad_sorted(threshold), threshold, ec, smooth_iter, cavity, deadline,
                    tet_cap)
        stage_rounds += 1
        stats["rounds"] += 1
        q = wm.min_quality()
        n_bad = int(np.count_nonzero(wm.bad_mask(threshold)))
        if progress is not None:
            progress(stats["rounds"], f"{phase}, queue < {threshold:.2f}", q, n_bad, wm.n_tets,
                     time.perf_counter() - t0)
        # progress: a worst tet better by MIN_GAIN, or (once the worst is pinned by a frozen
        # boundary triangle) clearly fewer tets below the stage's threshold
        at_bound = _at_boundary_bound(wm, bound_cache)
        stats["stopped_at_boundary_bound"] = at_bound
        if q > best * (1.0 + MIN_GAIN) + 1e-9 or (at_bound and n_bad_best is not None
                                                  and n_bad < 0.99 * n_bad_best):
            best = max(best, q)
            stall = 0
        else:
            stall += 1
        n_bad_best = n_bad if n_bad_best is None else min(n_bad_best, n_bad)
        if stall and insert_nodes and stage + 1 < len(stages) and not over_time():
            _local_round(wm, stats, threshold, stages[-1], ec, smooth_iter, cavity, deadline, tet_cap)
        if stall >= patience or stage_rounds >= max_rounds:
            if stage + 1 == len(stages):
                break
            stage, stage_rounds, stall, n_bad_best = stage + 1, 0, 0, None


def improve_work_mesh(wm: WorkMesh, *, insert_nodes: bool = True, max_rounds: int = 30,
                      time_limit: float | None = None, threshold: float = DEFAULT_THRESHOLD,
                      max_ring: int = 20, edge_choice: str = "LE", smooth_iter: int = 8,
                      contract: bool = True, patience: int = 3, band: float = np.inf,
                      cavity: bool = True, max_growth: float = MAX_GROWTH, growth_floor: int = GROWTH_FLOOR,
                      progress=None, default_budget: bool = False) -> dict:
    """:func:`improve_tet_mesh` on a :class:`WorkMesh`, in place; returns statistics.

    ``time_limit`` None or inf: no limit. ``progress(round, stage, worst, bad, tets, seconds)`` is
    called after every round. ``default_budget``: ``time_limit`` is the default budget of the
    input (:func:`default_time_limit`): where the boundary's shape pass (surface mode) is kept, the
    refined mesh's budget applies after its trial, and where it is undone the input's budget
    starts afresh (``stats["time_limit"]``: the seconds allowed in all)."""
    if edge_choice not in ("LE", "LT"):
        raise MeshInputError(f"edge_choice must be 'LE' or 'LT', got {edge_choice!r}")
    ec = EDGE_LE if edge_choice == "LE" else EDGE_LE_LT
    t0 = time.perf_counter()
    stats = {"rounds": 0, "flips": 0, "edge_removals": 0, "face_removals": 0, "smoothed": 0, "boundary_flips": 0,
             "boundary_splits": 0, "boundary_collapses": 0, "boundary_moved": 0, "boundary_seconds": 0.0,
             "refine_splits": 0, "refine_flips": 0, "refine_undone": False, "insertions": 0,
             "contractions": 0, "cavity_insertions": 0, "local_rounds": 0, "initial_min_quality": wm.min_quality(),
             "stopped_at_boundary_bound": False, "input_tets": wm.n_tets}
    deadline = None if time_limit is None or not np.isfinite(time_limit) else t0 + time_limit
    common = dict(cavity=cavity, max_rounds=max_rounds, threshold=threshold, max_ring=max_ring, ec=ec,
                  smooth_iter=smooth_iter, patience=patience, band=band,
                  tet_cap=growth_cap(wm.n_tets, max_growth, growth_floor), deadline=deadline, t0=t0,
                  progress=progress)
    trial = None  # surface mode: the mesh before the shape pass, until the pass has paid
    if wm.boundary == "surface" and insert_nodes:
        state, worst_before = wm.state(), wm.min_quality()
        left = None if deadline is None else deadline - time.perf_counter()
        # bounded by its size field and passes, not by the growth cap, which then counts from the
        # refined mesh (a 120-tet cylinder of 3-unit-long boundary triangles needs 20x)
        _refine_boundary(wm, stats, min(SURFACE_STAGES[0], threshold), max_ring, smooth_iter, deadline)
        if stats["refine_splits"] or stats["refine_flips"]:
            before, again = dict(common), None
            if default_budget and stats["refine_splits"]:
                # the shape pass made the work the budget is for: the refined mesh's budget, once the
                # pass has paid; until then the input's (what was left of it)
                again = default_time_limit(wm.n_tets, int(np.count_nonzero(wm.bad_mask(STAGES[0]))))
                common["deadline"] = time.perf_counter() + left
            trial = (state, worst_before, before, left, again)
            common["tet_cap"] = growth_cap(wm.n_tets, max_growth, growth_floor)
        del state
    if insert_nodes:
        # flips, edge removal and smoothing first, to their stall: they are cheap and lift most
        # of the mesh, so a run stopped by its time limit has spent it where it pays (on a capsule
        # of long thin boundary triangles the node operators alone left 334 slivers after
        # 3x MMG's time, this phase alone 42 in the same time)
        fixed = dict(common)
        if wm.boundary == "surface":
            # the worst tets of a moving boundary wait for its splits and merges (node phase): here
            # the slivers only
            fixed["threshold"] = min(SURFACE_STAGES[0], threshold)
        _rounds(wm, stats, insert_nodes=False, contract=False, phase="vertices fixed", **fixed)
        if trial is not None:
            state, worst_before, before, left, again = trial
            trial = None  # the copy of the arrays goes with it
            if wm.min_quality() < worst_before:
                # the shape pass left tets worse than the input's worst that the vertex-fixed rounds
                # could not lift (a cylinder with no interior vertex): undone, and the run goes on
                # from the input with what it had left of its default budget (a given time limit
                # holds as it is)
                wm.restore(state)
                common = before
                if default_budget:
                    common["deadline"] = time.perf_counter() + left
                stats["refine_undone"] = True
                _rounds(wm, stats, insert_nodes=False, contract=False, phase="vertices fixed",
                        **dict(fixed, deadline=common["deadline"], tet_cap=common["tet_cap"]))
            elif again is not None:
                common["deadline"] = max(common["deadline"], time.perf_counter() + again)
            del state
        deadline = common["deadline"]
        stats["fixed_phase_min_quality"] = wm.min_quality()
        stats["fixed_phase_seconds"] = time.perf_counter() - t0
    _rounds(wm, stats, insert_nodes=insert_nodes, contract=contract and insert_nodes,
            phase="node operators" if insert_nodes else "vertices fixed", **common)
    stats["final_min_quality"] = wm.min_quality()
    stats["seconds"] = time.perf_counter() - t0
    stats["time_limit"] = np.inf if deadline is None else deadline - t0
    stats["timed_out"] = deadline is not None and time.perf_counter() > deadline
    stats["n_points"] = int(wm.cnt[C_NPTS])
    stats["n_tets"] = wm.n_tets
    return stats


_kernels_ready = False


def _load_kernels() -> float:
    """Compile or load every kernel of the pipeline once per process, on a small TetGen ball, so
    that a time budget is spent on the user's mesh and not on numba; returns the seconds."""
    global _kernels_ready
    if _kernels_ready:
        return 0.0
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    t0 = time.perf_counter()
    s = trimesh.creation.icosphere(subdivisions=1)
    # surface mode runs the kernels of the other modes and those that move the boundary
    wm = WorkMesh(generate_tet_mesh(s.vertices, s.faces), spare=0.5, boundary="surface", max_distance=0.01)
    # every tet below the threshold: one round of each phase calls every sweep kernel (with the
    # default threshold the fixed-vertex phase fixes this ball and no node kernel would compile)
    improve_work_mesh(wm, max_rounds=1, threshold=1.01)
    wm.to_tetmesh()
    _kernels_ready = True
    return time.perf_counter() - t0


@keeps_cell_data
def improve_tet_mesh(tet: TetMesh, *, quality: str = "combined", insert_nodes: bool = True,
                     boundary: str = "frozen", max_rounds: int = 30, time_limit: float | None = None,
                     threshold: float = DEFAULT_THRESHOLD, max_ring: int = 20, edge_choice: str = "LE",
                     contract: bool = True, cavity: bool = True, feature_angle: float = 30.0,
                     max_distance: float | None = None, verbose: bool = False):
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
    boundary : {"frozen", "slide", "surface", "remesh"}, default "frozen"
        Boundary triangles unchanged; boundary vertices sliding on planar fans
        and straight feature curves (2-2 flips on coplanar boundary faces); or boundary
        vertices moving on the input boundary surface and along its feature curves, and
        boundary edges flipping, splitting and merging, within ``max_distance`` of the input
        boundary (:mod:`~meshlab_smooth.tet.improve.boundary_surface`; corners fixed). In this
        mode (with ``insert_nodes``) a shape pass first splits the long boundary edges of the slivers (longer than
        twice the median input edge at their ends) and flips their boundary edges where the
        triangles' smallest angle grows, whatever the tets' quality (long thin boundary
        triangles: no single quality-driven change shortens them); ``max_growth`` counts from
        the refined mesh, and the pass is undone when the vertex-fixed rounds after it (within
        what is left of the input's default budget) leave a tet worse than the input's worst:
        the run then goes on from the input with that budget afresh; kept, the rest of the run
        has the refined mesh's default budget (``stats["refine_splits"]``, ``["refine_flips"]``,
        ``["refine_undone"]``). "remesh": the boundary is remeshed for triangle quality within half of
        ``max_distance`` (feature curves at ``feature_angle`` kept) and the inside tetrahedralized again
        by TetGen, then this runs in the surface mode on the new mesh with the other half
        (:mod:`~meshlab_smooth.tet.improve.rebuild`; every tet is new, ``stats["rebuild"]``; the
        time limit is the improvement's, after the rebuild): for boundaries of long thin triangles,
        which no local change repairs.
    max_rounds : int, default 30
        Rounds over the queue of bad tets, per stage.
    time_limit : float, optional
        Seconds after which no new round, sweep or chunk of a sweep starts. Default (None): the
        budget :func:`default_time_limit` gives the input (0.5 s + 0.035 ms per tet + 2 ms per
        tet below the first stage's threshold, about a 10 deg dihedral); ``math.inf``:
        no limit. ``stats["time_limit"]`` says what was used, ``stats["timed_out"]`` whether it
        ended the run.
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
        tets within this much of the current worst, ``max_growth``, default 2:
        no node insertion once the mesh has this many times the input's tets, and
        ``growth_floor``, default GROWTH_FLOOR: but always up to this many more, see
        :func:`growth_cap`.)
    feature_angle : float, default 30.0
        Feature edge angle (degrees) for ``boundary="slide"``, ``"surface"`` and ``"remesh"``.
    max_distance : float, optional
        ``boundary="surface"`` or ``"remesh"``: the largest distance between the result's boundary and the
        input's, both ways (absolute; sampled on every changed boundary triangle). Default
        (None): :data:`~meshlab_smooth.smoothing.framework.DEFAULT_MAX_DISTANCE` of the
        bounding-box diagonal, as the surface smoothers; ``math.inf``: no bound.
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
    check_boundary_mode(boundary, modes=IMPROVE_BOUNDARY_MODES)
    untangled = None
    if boundary != "remesh" and (tet.orientation() < 0).any():
        # a tangled mesh: interior vertices move until no tet is inverted, then the pipeline runs
        tet, untangled = untangle_tet_mesh(tet, verbose=verbose)
        if untangled["inverted_after"]:
            warnings.warn(f"{tet.name}: {untangled['inverted_after']} tets stay inverted after untangling (tet ids "
                          f"{untangled['remaining_tets'][:10]}): the quality pipeline did not run", stacklevel=2)
            return tet, {"untangle": untangled, "rounds": 0, "inverted_tets": untangled["inverted_after"]}
    if time_limit is not None and not time_limit > 0:
        raise MeshInputError(f"time_limit must be positive, None (the default budget) or inf, got {time_limit}")
    if max_distance is not None and not max_distance > 0:
        raise MeshInputError(f"max_distance must be positive, None (the default) or inf, got {max_distance}")
    if boundary == "remesh":
        return _improve_rebuilt(tet, max_distance, time_limit, feature_angle, verbose,
                                dict(quality=quality, insert_nodes=insert_nodes, max_rounds=max_rounds,
                                     threshold=threshold, max_ring=max_ring, edge_choice=edge_choice,
                                     contract=contract, cavity=cavity))
    compile_seconds = _load_kernels()
    t_start = time.perf_counter()
    limit = None
    if boundary == "surface":
        limit = resolve_max_distance(max_distance, float(np.linalg.norm(np.ptp(tet.points, axis=0))))
    wm = WorkMesh(tet, quality=quality, boundary=boundary, feature_angle=feature_angle,
                  spare=0.5 if insert_nodes else 0.2, max_distance=limit)
    default_budget = time_limit is None
    if default_budget:
        time_limit = default_time_limit(wm.n_tets, int(np.count_nonzero(wm.bad_mask(STAGES[0]))))
    progress = None
    if verbose:
        def progress(rnd, stage, q, nbad, ntets, sec):
            print(f"round {rnd} ({stage}): worst {quality} quality {q:.4f}, {nbad} bad tets left, {ntets} tets, "
                  f"{sec:.1f} of {time_limit:.0f} s", flush=True)
    # the budget covers building the work mesh too
    remaining = max(time_limit - (time.perf_counter() - t_start), 1e-9)
    stats = improve_work_mesh(wm, insert_nodes=insert_nodes, max_rounds=max_rounds, time_limit=remaining,
                              threshold=threshold, max_ring=max_ring, edge_choice=edge_choice,
                              contract=contract and insert_nodes, cavity=cavity, progress=progress,
                              default_budget=default_budget)
    if np.isfinite(time_limit):  # the seconds allowed in all (the refined mesh's budget added)
        stats["time_limit"] = float(time_limit - remaining + stats["time_limit"])
    else:
        stats["time_limit"] = float(time_limit)
    stats["max_distance"] = limit
    stats["compile_seconds"] = compile_seconds  # outside the budget
    if untangled is not None:
        stats["untangle"] = untangled
    stats["inverted_tets"] = 0
    return wm.to_tetmesh(release=True), stats


def _improve_rebuilt(tet: TetMesh, max_distance, time_limit, feature_angle: float, verbose: bool, options: dict):
    """``improve_tet_mesh(boundary="remesh")``: :func:`~meshlab_smooth.tet.improve.rebuild.rebuild_tet_mesh`,
    then the surface mode on the new mesh with what is left of the distance budget, within the
    time limit (the default: the new mesh's default budget). The rebuild is outside the limit, as the
    kernels' compilation is: its first run compiles the remesher's kernels (a minute on a new machine),
    which would leave nothing of a limit of seconds to the improvement."""
    t0 = time.perf_counter()
    limit = resolve_max_distance(max_distance, float(np.linalg.norm(np.ptp(tet.points, axis=0))))
    if not np.isfinite(limit):
        raise MeshInputError(f"{tet.name}: boundary='remesh' needs a finite max_distance (the remeshing's bound)")
    rebuilt, info = rebuild_tet_mesh(tet, max_distance=limit, feature_angle=feature_angle, verbose=verbose)
    info["seconds"] = time.perf_counter() - t0
    out, stats = improve_tet_mesh(rebuilt, boundary="surface", max_distance=limit - info["distance"],
                                  time_limit=time_limit, feature_angle=feature_angle, verbose=verbose, **options)
    stats["rebuild"] = info
    stats["input_tets"] = tet.n_tets
    stats["max_distance"] = limit
    stats["seconds"] += info["seconds"]
    return out, stats

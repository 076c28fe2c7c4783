"""Surface smoothing with immediate Delaunay flipping: the thesis's Algorithms 1 and 2 on surfaces.

:func:`smooth_surface` relocates vertices to the target of a smoothing method
(:mod:`meshlab_smooth.smoothing.methods`) and, with ``delaunay_flips``, restores
the Delaunay property by edge flips after the moves (Shinde, "A comparative
study of mesh smoothing methods with flipping in 2D and 3D", ch. 3.1):

* **with flips** a vertex moves to ``v*`` unless that inverts or folds a face of
  its star; then Lawson's queue flips the non-Delaunay edges
  (:mod:`meshlab_smooth.flips.surface_flip`);
* **without flips** a vertex moves only if the worst quality (smallest angle)
  of its star does not get worse.

Beyond the thesis (which smooths interior vertices of planar meshes only):

* on a curved surface a vertex moves in its tangent plane and is then projected
  onto the **input** surface (:mod:`meshlab_smooth.smoothing.projection`), so
  the shape cannot drift; planar meshes are handled exactly in their plane;
* boundary vertices are fixed or slide along their boundary curve, vertices on
  feature edges (dihedral angle over ``feature_angle``) slide along the feature
  curve, corners stay (:mod:`meshlab_smooth.smoothing.constraints`); sliding
  vertices always obey the no-worse rule, as their faces cannot be repaired by
  flips across the curve;
* a move is also refused if it takes a sampled point of the star (face
  centroids and edge midpoints) farther than ``max_distance`` from the input;
* ``selected`` restricts moves (and flips) to the selected vertices;
* a final worst-element pass (:mod:`meshlab_smooth.smoothing.polish`) locally
  maximises the smallest angle around the worst triangles.

Schedules
---------
``"sequential"`` is Algorithm 1 exactly: one vertex at a time, each move
followed by makeDelaunay over its star (numba, :mod:`meshlab_smooth.smoothing.sequential`).
``"vectorized"`` (default) computes every target at once with numpy, moves all
vertices together, rejects per vertex the moves that invert or fold a face (or
worsen the star, where that rule applies), retries rejected vertices with half
and a quarter of the step, and then runs one Lawson flip pass over the whole
mesh. ``benchmarks/bench_surface_smoothing.py`` compares the two.

Input requirements: a manifold, consistently oriented mesh with finite
coordinates and no zero-area faces; otherwise :class:`MeshInputError` says
what is wrong and where (run the shipped cleanup script ``filters/surface_cleanup.mlx``
to repair duplicate vertices and null faces first).
"""

from __future__ import annotations

import math
import time

import numpy as np

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.flips.adjacency import vertex_stars_csr
from meshlab_smooth.flips.surface_flip import DEFAULT_DIHEDRAL_ANGLE, DEFAULT_MAX_NORMAL_ANGLE, FlipState
from meshlab_smooth.mesh.surface import SurfaceMesh
from meshlab_smooth.smoothing.constraints import FIXED, FREE, SLIDE, BOUNDARY_MODES, vertex_constraints
from meshlab_smooth.smoothing.methods import SMART, TARGETS, method_name
from meshlab_smooth.smoothing.projection import InputSurface
from meshlab_smooth.smoothing.stars import face_frames, vertex_normals

SCHEDULES = ("vectorized", "sequential")

#: twice a face's area must exceed this times its longest edge squared
_DEGENERATE = 1e-12


def check_input(surface: SurfaceMesh, name: str = "mesh") -> None:
    """Raise :class:`MeshInputError` unless ``surface`` can be smoothed (see module docstring).

    Parameters
    ----------
    surface : SurfaceMesh
        The mesh to check.
    name : str, default "mesh"
        How the mesh is called in the message.
    """
    surface.validate(require_manifold=True, name=name)
    if not surface.is_consistently_oriented:
        raise MeshInputError(
            f"{name}: faces are not consistently oriented; re-orient them first "
            "(MeshLab: meshing_re_orient_faces_coherently)")
    from meshlab_smooth.mesh.geometry import degenerate_face_mask

    deg = np.flatnonzero(degenerate_face_mask(surface.vertices, surface.faces))
    if deg.size:
        ids = ", ".join(str(int(i)) for i in deg[:5]) + (", ..." if deg.size > 5 else "")
        raise MeshInputError(
            f"{name}: {deg.size} zero-area faces (first face ids: {ids}); remove them first "
            "(MeshLab: meshing_remove_null_faces, or the shipped filters/surface_cleanup.mlx)")


def _sin_min_angle(P: np.ndarray, F: np.ndarray) -> np.ndarray:
    """sin of the smallest angle of every face (monotone in the angle, which is <= 60 degrees)."""
    p0, p1, p2 = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    l0 = np.linalg.norm(p1 - p0, axis=1)
    l1 = np.linalg.norm(p2 - p1, axis=1)
    l2 = np.linalg.norm(p0 - p2, axis=1)
    ta = np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)
    lmin = np.minimum(np.minimum(l0, l1), l2)
    prod = l0 * l1 * l2
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(prod > 0, ta * lmin / prod, 0.0)  # 2A / (L_mid L_max)
    return np.clip(s, 0.0, 1.0)


class _Run:
    """Everything one smoothing run keeps between iterations (working coordinates)."""

    def __init__(self, surface, method, boundary, feature_angle, max_distance, selected, dihedral_angle,
                 max_normal_angle, project, name):
        self.method = method
        n = surface.n_vertices
        self.frame = surface.planar_frame()
        self.planar = self.frame is not None
        if self.planar:
            origin, _, u, v = self.frame
            D = surface.vertices - origin
            W = np.zeros((n, 3))
            W[:, 0] = D @ u
            W[:, 1] = D @ v
            work = SurfaceMesh(W, surface.faces)
            work.__dict__.update(surface._cache_items())
        else:
            work = surface
        self.cons = vertex_constraints(surface, boundary=boundary, feature_angle=feature_angle,
                                       selected=selected)
        self.V = np.array(work.vertices, dtype=np.float64, copy=True)
        self.max_distance = None if (max_distance is None or self.planar) else float(max_distance)
        self.project = bool(project) and not self.planar
        self.input = InputSurface(work.vertices, work.faces, self.cons.curve_edges,
                                  curve_through=self.cons.kind == SLIDE)
        self.feet = self.input.initial_feet()
        self.segs = self.input.initial_segments()
        self.state = FlipState(work, planar=self.planar, locked_edges=self.cons.feature,
                               dihedral_angle=dihedral_angle, max_normal_angle=max_normal_angle,
                               guard=self.input.guard(self.feet, self.max_distance), name=name)
        self.cos_ref = math.cos(math.radians(max_normal_angle))
        self.mean_edge = work.mean_edge_length
        self.allowed = None if selected is None else np.asarray(selected, dtype=bool)
        self.kind = self.cons.kind
        #: upper bound of every face's sampled distance to the input (the input faces: 0)
        self.dev_ub = np.zeros(surface.n_faces)
        self.open_star = np.array(surface.boundary_vertices, copy=True)

    # -- one vectorized iteration -------------------------------------------------
    def targets(self) -> np.ndarray:
        F, N = self.state.F, self.state.N
        cross = face_frames(self.V, F)[0]
        normals = vertex_normals(self.V, F, cross)
        T = TARGETS[self.method](self.V, F, N=N, normals=normals, open_star=self.open_star)
        D = T - self.V
        free = self.kind == FREE
        D[free] -= np.einsum("ij,ij->i", D[free], normals[free])[:, None] * normals[free]
        slide = np.flatnonzero(self.kind == SLIDE)
        if slide.size:
            t = self.V[self.cons.curve_next[slide]] - self.V[self.cons.curve_prev[slide]]
            ln = np.linalg.norm(t, axis=1)
            t /= np.where(ln > 0, ln, 1.0)[:, None]
            D[slide] = np.einsum("ij,ij->i", D[slide], t)[:, None] * t
        D[self.kind == FIXED] = 0.0
        D[~np.all(np.isfinite(D), axis=1)] = 0.0
        return D

    def place(self, idx: np.ndarray, X: np.ndarray):
        """Project tentative positions ``X`` of vertices ``idx``; returns (positions, feet, segs)."""
        X = X.copy()
        feet = self.feet[idx].copy()
        segs = self.segs[idx].copy()
        slide = self.kind[idx] == SLIDE
        if slide.any():
            Q, s, _ = self.input.project_curve(X[slide], segs[slide])
            X[slide] = Q
            segs[slide] = s
        if self.project:
            free = ~slide
            Q, f, _ = self.input.project(X[free], feet[free])
            X[free] = Q
            feet[free] = f
        return X, feet, segs

    def accept(self, idx: np.ndarray, X: np.ndarray, feet: np.ndarray, smart: np.ndarray,
               vptr: np.ndarray, vidx: np.ndarray, q_old_face: np.ndarray) -> np.ndarray:
        """Boolean mask over ``idx``: the tentative moves kept after the per-vertex checks.

        All tentative moves are applied together; every vertex of a face that
        inverts, folds, degenerates or leaves ``max_distance`` is put back, and so
        is every vertex with the no-worse rule (``smart``) whose star's smallest
        angle dropped. Putting vertices back changes their faces, which are
        checked again, until nothing changes.
        """
        V, F = self.V, self.state.F
        n = V.shape[0]
        P = V.copy()
        P[idx] = X
        active = np.zeros(n, dtype=bool)
        active[idx] = True
        rule = np.zeros(n, dtype=bool)
        rule[idx[smart]] = True
        use_rule = bool(rule.any())
        if use_rule:
            # star minimum of the quality before the moves, per vertex
            old_star = np.minimum.reduceat(q_old_face[vidx], vptr[:-1]) if vidx.size else np.ones(n)
            old_star[np.diff(vptr) == 0] = 1.0
            q = q_old_face.copy()
        feetP = self.feet.copy()
        feetP[idx] = feet
        changed = idx
        if self.max_distance is not None:
            dcomp = np.full(F.shape[0], np.nan)
        for _round in range(100):
            faces = _faces_of(changed, vptr, vidx)
            if faces.size == 0:
                break
            Ff = F[faces]
            e0 = P[Ff[:, 1]] - P[Ff[:, 0]]
            e1 = P[Ff[:, 2]] - P[Ff[:, 1]]
            e2 = P[Ff[:, 0]] - P[Ff[:, 2]]
            c_new = np.cross(e0, -e2)
            c_old = np.cross(V[Ff[:, 1]] - V[Ff[:, 0]], V[Ff[:, 2]] - V[Ff[:, 0]])
            ta = np.linalg.norm(c_new, axis=1)
            lmax2 = np.maximum(np.maximum(np.einsum("ij,ij->i", e0, e0), np.einsum("ij,ij->i", e1, e1)),
                               np.einsum("ij,ij->i", e2, e2))
            bad = ta <= _DEGENERATE * lmax2
            bad |= np.einsum("ij,ij->i", c_new, c_old) <= 0.0
            with np.errstate(invalid="ignore", divide="ignore"):
                cosr = np.einsum("ij,ij->i", c_new, self.state.RN[faces]) / ta
            bad |= ~(cosr >= self.cos_ref)
            if self.max_distance is not None:
                # distance is 1-Lipschitz in the vertex positions: a face within
                # limit - (largest move of its vertices) of the input stays within the limit
                dmove = np.sqrt(np.max(np.stack([np.einsum("ij,ij->i", P[Ff[:, k]] - V[Ff[:, k]],
                                                           P[Ff[:, k]] - V[Ff[:, k]]) for k in range(3)]), axis=0))
                test = ~bad & active[Ff].any(axis=1) & (self.dev_ub[faces] + dmove > self.max_distance)
                dcomp[faces] = np.nan
                if test.any():
                    tf = faces[test]
                    dist = self.input.faces_distance(P, F, tf, feetP, self.max_distance)
                    dcomp[tf] = dist
                    bad[np.flatnonzero(test)[dist > self.max_distance]] = True
            reject = np.zeros(n, dtype=bool)
            bv = Ff[bad].reshape(-1)
            reject[bv[active[bv]]] = True
            if use_rule:
                q[faces] = _sin_min_angle(P, Ff)
                new_star = np.minimum.reduceat(q[vidx], vptr[:-1])
                reject |= active & rule & (new_star < old_star - 1e-12)
            if not reject.any():
                break
            P[reject] = V[reject]
            feetP[reject] = self.feet[reject]
            active &= ~reject
            changed = np.flatnonzero(reject)
        if self.max_distance is not None:
            # new upper bounds of the faces' distances: computed, or old bound + largest move
            moved = np.flatnonzero(active)
            if moved.size:
                faces = _faces_of(moved, vptr, vidx)
                Ff = F[faces]
                dmove = np.sqrt(np.max(np.stack([np.einsum("ij,ij->i", P[Ff[:, k]] - V[Ff[:, k]],
                                                           P[Ff[:, k]] - V[Ff[:, k]]) for k in range(3)]), axis=0))
                known = np.isfinite(dcomp[faces])
                self.dev_ub[faces] = np.where(known, dcomp[faces], self.dev_ub[faces] + dmove)
        return active[idx]

    def flip(self) -> int:
        if self.max_distance is None:
            return self.state.flip(self.V, allowed=self.allowed)
        before = self.state.F.copy()
        nflips = self.state.flip(self.V, allowed=self.allowed)
        if nflips:
            # flipped faces passed the guard at their sample points
            changed = np.any(before != self.state.F, axis=1)
            self.dev_ub[changed] = self.max_distance
        return nflips

    def output_vertices(self, surface: SurfaceMesh) -> np.ndarray:
        if not self.planar:
            return self.V.copy()
        origin, _, u, v = self.frame
        out = np.array(surface.vertices, copy=True)
        D = surface.vertices - origin
        W0 = np.c_[D @ u, D @ v]
        moved = np.any(self.V[:, :2] != W0, axis=1)
        out[moved] = origin + self.V[moved, 0:1] * u + self.V[moved, 1:2] * v
        return out


def _faces_of(verts: np.ndarray, vptr: np.ndarray, vidx: np.ndarray) -> np.ndarray:
    """Unique faces around the vertices ``verts`` (CSR ``vptr, vidx``)."""
    if verts.size == 0:
        return np.zeros(0, dtype=np.int64)
    counts = vptr[verts + 1] - vptr[verts]
    starts = np.repeat(vptr[verts] - np.cumsum(np.r_[0, counts[:-1]]), counts)
    flat = vidx[starts + np.arange(counts.sum())]
    return np.unique(flat)


def smooth_surface(surface: SurfaceMesh, method: str = "odt", iterations: int = 50, tolerance: float = 1e-3,
                   delaunay_flips: bool = True, boundary: str = "fixed", feature_angle: float | None = 60.0,
                   max_distance: float | None = None, selected=None, schedule: str = "vectorized",
                   seed: int | None = 0, progress: bool = False, project: bool = True,
                   dihedral_angle: float = DEFAULT_DIHEDRAL_ANGLE,
                   max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE, backtracks: int = 2,
                   polish: bool = True, name: str = "mesh"):
    """Smooth ``surface`` with ``method``; return ``(new_surface, stats)``.

    Parameters
    ----------
    surface : SurfaceMesh
        Manifold, consistently oriented input without zero-area faces; not modified.
    method : str, default "odt"
        One of :data:`meshlab_smooth.smoothing.methods.METHODS`.
    iterations : int, default 50
        Largest number of smoothing sweeps.
    tolerance : float, default 1e-3
        Stop when the largest move of a sweep is below ``tolerance`` x the mean edge length.
    delaunay_flips : bool, default True
        Restore the Delaunay property by flips after the moves (the thesis's flipflag).
    boundary : {"fixed", "slide"}, default "fixed"
        Boundary vertices stay, or slide along their boundary curve.
    feature_angle : float or None, default 60
        Degrees; edges with a larger dihedral angle are features (their vertices slide
        along the feature curve, corners stay fixed; features never flip). None: no features.
    max_distance : float or None, default None
        Refuse moves that take a sampled point of the star farther than this (absolute
        length) from the input surface. None: no limit (vertices still stay on the input).
    selected : (n,) bool array or None, default None
        Only these vertices move, and only edges touching them flip. None: all.
    schedule : {"vectorized", "sequential"}, default "vectorized"
        See module docstring.
    seed : int or None, default 0
        Sequential schedule: vertex order is a random permutation from this seed
        (reshuffled every sweep); None visits vertices in index order.
    progress : bool, default False
        Show a progress bar over the sweeps.
    project : bool, default True
        Project moved vertices onto the input surface (curved meshes).
    dihedral_angle : float, default 20
        Degrees; flips only between triangles whose normals differ by at most this.
    max_normal_angle : float, default 60
        Degrees; a move or flip may not turn a face normal further than this from its
        reference (input) normal.
    backtracks : int, default 2
        Vectorized schedule: rejected moves are retried with 1/2, 1/4 ... of the step this many times.
    polish : bool, default True
        Run the final worst-element pass (:mod:`meshlab_smooth.smoothing.polish`).
    name : str, default "mesh"
        How the mesh is called in error messages.

    Returns
    -------
    new_surface : SurfaceMesh
        Same vertex count, order and vertex attributes; new positions and (after flips)
        new faces. Face attributes are kept only if no edge was flipped.
    stats : dict
        method, schedule, iterations, converged, per-sweep lists (moved, rejected, flips,
        max_move as a fraction of the mean edge length), seconds, vertex counts by kind.
    """
    method = method_name(method)
    if schedule not in SCHEDULES:
        raise FilterError(f"schedule must be one of {', '.join(SCHEDULES)}, got {schedule!r}")
    if boundary not in BOUNDARY_MODES:
        raise FilterError(f"boundary mode must be one of {', '.join(BOUNDARY_MODES)}, got {boundary!r}")
    if iterations < 0:
        raise FilterError(f"iterations must be >= 0, got {iterations}")
    if not (tolerance >= 0):
        raise FilterError(f"tolerance must be >= 0, got {tolerance}")
    if max_distance is not None and not (max_distance > 0):
        raise FilterError(f"max_distance must be positive or None, got {max_distance}")
    check_input(surface, name=name)
    t0 = time.perf_counter()
    run = _Run(surface, method, boundary, feature_angle, max_distance, selected, dihedral_angle,
               max_normal_angle, project, name)
    stats = {
        "method": method, "schedule": schedule, "delaunay_flips": bool(delaunay_flips),
        "planar": run.planar, "iterations": 0, "converged": False,
        "moved": [], "rejected": [], "flips": [], "max_move": [],
        "free": run.cons.n_free, "sliding": run.cons.n_slide, "fixed": run.cons.n_fixed,
        "feature_edges": int(run.cons.feature.sum()),
    }
    if schedule == "sequential":
        from meshlab_smooth.smoothing.sequential import run_sequential

        run_sequential(run, iterations, tolerance, delaunay_flips, seed, progress, stats)
    else:
        _run_vectorized(run, iterations, tolerance, delaunay_flips, backtracks, progress, stats)
    if polish:
        from meshlab_smooth.smoothing.polish import polish_worst

        stats["polish"] = polish_worst(run, delaunay_flips=delaunay_flips)
    out = surface.copy()
    out.vertices = run.output_vertices(surface)
    if not np.array_equal(run.state.F, surface.faces):
        out.faces = run.state.F
        out.face_attributes = {}
    stats["total_flips"] = int(sum(stats["flips"]) + stats.get("polish", {}).get("flips", 0))
    stats["seconds"] = time.perf_counter() - t0
    return out, stats


def _run_vectorized(run: _Run, iterations, tolerance, delaunay_flips, backtracks, progress, stats):
    smart_method = run.method in SMART
    it = range(iterations)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"{run.method} smoothing", unit="sweep")
    for _ in it:
        D = run.targets()
        n = run.V.shape[0]
        cand = np.flatnonzero(np.einsum("ij,ij->i", D, D) > 0.0)
        F = run.state.F
        vptr, vidx = vertex_stars_csr(F, n)
        q_old = _sin_min_angle(run.V, F)
        V_before = run.V.copy()
        rem = cand
        step = 1.0
        moved = 0
        for _attempt in range(backtracks + 1):
            if rem.size == 0:
                break
            X, feet, segs = run.place(rem, run.V[rem] + step * D[rem])
            smart = np.full(rem.size, smart_method or not delaunay_flips)
            smart |= run.kind[rem] == SLIDE
            ok = run.accept(rem, X, feet, smart, vptr, vidx, q_old)
            acc = rem[ok]
            run.V[acc] = X[ok]
            run.feet[acc] = feet[ok]
            run.segs[acc] = segs[ok]
            moved += acc.size
            rem = rem[~ok]
            step *= 0.5
        nflips = run.flip() if delaunay_flips else 0
        move = np.linalg.norm(run.V - V_before, axis=1).max() if n else 0.0
        rel = move / run.mean_edge if run.mean_edge > 0 else 0.0
        stats["iterations"] += 1
        stats["moved"].append(int(moved))
        stats["rejected"].append(int(rem.size))
        stats["flips"].append(int(nflips))
        stats["max_move"].append(float(rel))
        if rel < tolerance and nflips == 0:
            stats["converged"] = True
            break

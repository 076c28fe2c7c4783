"""Surface smoothing with immediate Delaunay flipping: the thesis's Algorithms 1 and 2 on surfaces.

:func:`smooth_surface` relocates vertices to the target of a smoothing method
(:mod:`meshlab_smooth.smoothing.methods`) and, with ``delaunay_flips``, restores
the Delaunay property by edge flips after the moves (T. Prasad, "A comparative
study of mesh smoothing methods with flipping in 2D and 3D", ch. 3.1):

* **with flips** a vertex moves to ``v*`` unless that inverts or folds a face of
  its star; then Lawson's queue flips the non-Delaunay edges
  (:mod:`meshlab_smooth.flips.surface_flip`);
* **without flips** a vertex moves only if the worst quality (smallest angle)
  of its star does not get worse.

Beyond the thesis (which smooths interior vertices of planar meshes only):

* on a curved surface a vertex moves in its tangent plane and is then projected
  onto the **input** surface (:mod:`meshlab_smooth.surface.projection`), so
  the shape cannot drift; planar meshes are handled exactly in their plane;
* boundary vertices are fixed or slide along their boundary curve, vertices on
  feature edges (dihedral angle over ``feature_angle``) slide along the feature
  curve, corners stay (:mod:`meshlab_smooth.surface.features`); sliding
  vertices always obey the no-worse rule, as their faces cannot be repaired by
  flips across the curve;
* a move is also refused if it takes a sampled point of the star (face
  centroids and edge midpoints) farther than ``max_distance`` from the input;
* ``selected`` restricts moves (and flips) to the selected vertices;
* faces folded against the surface around them are untangled first
  (:mod:`meshlab_smooth.smoothing.untangle`): the checks above would keep every fold;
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

Input requirements: finite coordinates and no zero-area faces; otherwise
:class:`MeshInputError` says what is wrong and where (run the shipped cleanup
script ``filters/surface_cleanup.mlx`` to repair duplicate vertices and null
faces first). Non-manifold spots and orientation flips are held as they are
(:mod:`meshlab_smooth.surface.manifold`), and texture seams stay where they are
(:mod:`meshlab_smooth.surface.texture`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from meshlab_smooth.errors import FilterError, MeshInputError, first_ids
from meshlab_smooth.flips.surface_flip import (
    DEFAULT_DIHEDRAL_ANGLE,
    DEFAULT_MAX_NORMAL_ANGLE,
    FlipState,
    robust_face_normals,
)
from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.smoothing.methods import SMART, TARGETS, method_name
from meshlab_smooth.smoothing.polish import polish_worst
from meshlab_smooth.smoothing.sequential import run_sequential
from meshlab_smooth.smoothing.stopping import StallRule
from meshlab_smooth.smoothing.untangle import untangle_folds
from meshlab_smooth.surface.features import BOUNDARY_MODES, FIXED, FREE, SLIDE, vertex_constraints
from meshlab_smooth.surface.geometry import (
    DEGENERATE_REL_TOL,
    dot3,
    largest_corner_move,
    move_breaks_face,
    norm3,
    sin_min_angle,
    unit_scale,
)
from meshlab_smooth.surface.manifold import manifold_part, merge_back, needs_part
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.surface.orientation import against_orientation, folded_faces, local_orientation
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.stars import FaceGeometry
from meshlab_smooth.surface.texture import carry_texture, seam_halfedges
from meshlab_smooth.surface.topology import Topology

SCHEDULES = ("vectorized", "sequential")


def check_input(surface: SurfaceMesh, name: str = "mesh"):
    """Raise :class:`MeshInputError` unless ``surface`` can be smoothed (see module docstring);
    return its :class:`~meshlab_smooth.surface.topology.Topology` (None when nothing is manifold).

    Parameters
    ----------
    surface : SurfaceMesh
        The mesh to check.
    name : str, default "mesh"
        How the mesh is called in the message.

    Non-manifold spots and orientation flips are not errors: the check runs on the
    manifold part (:func:`meshlab_smooth.surface.manifold.manifold_part`) and returns its topology.
    """
    surface.validate(require_manifold=False, name=name)
    if needs_part(surface):
        surface = manifold_part(surface).surface
        if surface.n_faces == 0:
            return None
    return _checked(surface, surface.vertices, name)[0]


def _checked(surface: SurfaceMesh, V: np.ndarray, name: str):
    """:func:`check_input` on ``surface`` with positions ``V`` (the same up to a rotation);
    returns ``(topology, FaceGeometry of V)``."""
    surface.validate(require_manifold=False, name=name)
    topology = Topology(surface.faces, surface.n_vertices).check(name)
    # the zero-area test of meshlab_smooth.surface.geometry.degenerate_face_mask, on shared arrays
    g = FaceGeometry(V, topology.F)
    lmax2 = np.maximum(np.maximum(g.sq[0], g.sq[1]), g.sq[2])
    deg = np.flatnonzero(g.twice_area <= DEGENERATE_REL_TOL * lmax2)
    if deg.size:
        ids = first_ids(deg)
        raise MeshInputError(
            f"{name}: {deg.size} zero-area faces (first face ids: {ids}); remove them first "
            "(MeshLab: meshing_remove_null_faces, or the shipped filters/surface_cleanup.mlx)")
    return topology, g


class _Run:
    """Everything one smoothing run keeps between iterations (working coordinates)."""

    def __init__(self, surface, method, boundary, feature_angle, max_distance, selected, dihedral_angle,
                 max_normal_angle, project, name, pinned=None, locked=None, untangle=True, progress=False):
        self.method = method
        n = surface.n_vertices
        surface.validate(require_manifold=False, name=name)
        self.frame = surface.planar_frame()
        self.planar = self.frame is not None
        if self.planar:
            origin, _, u, v = self.frame
            D = surface.vertices - origin
            W = np.zeros((n, 3))
            W[:, 0] = D @ u
            W[:, 1] = D @ v
            work = SurfaceMesh(W, surface.faces)
        else:
            work = surface
        # topology and input geometry are computed once and shared by every setup step
        topology, geom = _checked(surface, work.vertices, name)
        orientation = local_orientation(work.vertices, topology.F)
        folded = folded_faces(work.vertices, topology.F, orientation)
        self.cons = vertex_constraints(work, boundary=boundary, feature_angle=feature_angle,
                                       selected=selected, pinned=pinned, locked=locked, topology=topology,
                                       geom=geom, folded=against_orientation(work.vertices, topology.F, orientation))
        self.V = np.array(work.vertices, dtype=np.float64, copy=True)
        self.max_distance = None if (max_distance is None or self.planar) else float(max_distance)
        self.project = bool(project) and not self.planar
        self.input = InputSurface(work.vertices, work.faces, self.cons.curve_edges,
                                  curve_through=self.cons.kind == SLIDE)
        self.feet = self.input.initial_feet()
        self.segs = self.input.initial_segments()
        #: upper bound of every face's sampled distance to the input (the input faces: 0)
        self.dev_ub = np.zeros(surface.n_faces)
        self.untangle = {"folded_before": int(folded.sum()), "folded_after": int(folded.sum()),
                         "untangled_vertices": 0, "sweeps": 0, "remaining_faces": np.flatnonzero(folded)[:20].tolist()}
        if untangle and folded.any():
            # repair the folds first: the checks below would keep every fold as it is
            self.V, self.feet, self.untangle = untangle_folds(
                self.V, topology.F, self.cons.kind == FREE, orientation, self.input if self.project else None,
                self.feet, self.max_distance, progress=progress, folded=folded)
            if self.max_distance is not None:
                touched = np.any(self.V[topology.F] != work.vertices[topology.F], axis=(1, 2))
                self.dev_ub[touched] = self.max_distance
            geom = FaceGeometry(self.V, topology.F)
        self.state = FlipState(work, planar=self.planar, locked=self.cons.locked,
                               dihedral_angle=dihedral_angle, max_normal_angle=max_normal_angle,
                               reference_normals=robust_face_normals(self.V, topology.F, geom),
                               guard=self.input.guard(self.feet, self.max_distance), topology=topology,
                               name=name)
        self.cos_ref = math.cos(math.radians(max_normal_angle))
        # mean edge length: interior edges are the half-edges with f < N[f, i], plus the boundary ones
        N = topology.N
        once = (N < 0) | (N > np.arange(N.shape[0])[:, None])
        L = np.sqrt(np.stack(geom.sq, axis=1))
        self.mean_edge = float(L[once].mean()) if once.any() else 0.0
        #: the input's face geometry, reused by the first sweep's targets (positions unchanged)
        self._geom = geom
        self.allowed = None if selected is None else np.asarray(selected, dtype=bool)
        self.kind = self.cons.kind
        self.open_star = self.cons.on_boundary

    # -- one vectorized iteration -------------------------------------------------
    def targets(self) -> np.ndarray:
        F, N = self.state.F, self.state.N
        geom = self._geom if self._geom is not None else FaceGeometry(self.V, F)
        self._geom = None
        normals = geom.vertex_normals()
        T = TARGETS[self.method](self.V, F, N=N, normals=normals, open_star=self.open_star, geom=geom)
        del geom
        D = T - self.V
        free = self.kind == FREE
        D[free] -= dot3(D[free], normals[free])[:, None] * normals[free]
        slide = np.flatnonzero(self.kind == SLIDE)
        if slide.size:
            t = self.V[self.cons.curve_next[slide]] - self.V[self.cons.curve_prev[slide]]
            ln = norm3(t)
            t /= np.where(ln > 0, ln, 1.0)[:, None]
            D[slide] = dot3(D[slide], t)[:, None] * t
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

    def accept(self, idx: np.ndarray, X: np.ndarray, feet: np.ndarray, smart: np.ndarray) -> np.ndarray:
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
            # the no-worse rule needs only the faces around its vertices; later rounds
            # update only the faces that changed and the stars that contain them
            rfaces = _faces_of(idx[smart], F, n)
            Fr = F[rfaces]
            old_star = _star_min(sin_min_angle(V, Fr), Fr, n)
            q_new = np.ones(F.shape[0])
            q_new[rfaces] = sin_min_angle(P, Fr)
            new_star = _star_min(q_new[rfaces], Fr, n)
            is_rule_face = np.zeros(F.shape[0], dtype=bool)
            is_rule_face[rfaces] = True
        feetP = self.feet.copy()
        feetP[idx] = feet
        changed = idx
        if self.max_distance is not None:
            dcomp = np.full(F.shape[0], np.nan)
        for _round in range(100):
            faces = _faces_of(changed, F, n)
            if faces.size == 0:
                break
            Ff = F[faces]
            bad = _faces_bad_nb(P, V, F, faces, self.state.RN, self.cos_ref)
            if self.max_distance is not None:
                # distance is 1-Lipschitz in the vertex positions: a face within
                # limit - (largest move of its vertices) of the input stays within the limit
                dmove = largest_corner_move(P[Ff], V[Ff])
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
                if _round > 0:
                    upd = faces[is_rule_face[faces]]
                    if upd.size:
                        q_new[upd] = sin_min_angle(P, F[upd])
                        hit = np.zeros(n, dtype=bool)
                        hit[F[upd].reshape(-1)] = True
                        hit &= rule
                        around = _faces_of(np.flatnonzero(hit), F, n)
                        around = around[is_rule_face[around]]
                        fresh = _star_min(q_new[around], F[around], n)
                        new_star[hit] = fresh[hit]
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
                faces = _faces_of(moved, F, n)
                Ff = F[faces]
                dmove = largest_corner_move(P[Ff], V[Ff])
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


@kernel(parallel=True)
def _faces_bad_nb(P, V, F, faces, RN, cos_ref):  # pragma: no cover - compiled
    """(k,) bool: face ``faces[t]`` with positions ``P`` is degenerate, inverted with respect to its
    positions ``V`` (normal turned by 90 degrees or more), or more than ``acos(cos_ref)`` off its
    reference normal ``RN``."""
    out = np.zeros(faces.shape[0], np.bool_)
    for t in prange(faces.shape[0]):
        f = faces[t]
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
        wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
        ex, ey, ez = P[c, 0] - P[b, 0], P[c, 1] - P[b, 1], P[c, 2] - P[b, 2]
        cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        l2 = max(ux * ux + uy * uy + uz * uz, wx * wx + wy * wy + wz * wz, ex * ex + ey * ey + ez * ez)
        ux, uy, uz = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
        wx, wy, wz = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
        ox, oy, oz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        out[t] = move_breaks_face(cx, cy, cz, l2, ox, oy, oz, RN[f, 0], RN[f, 1], RN[f, 2], cos_ref)
    return out


def _faces_of(verts: np.ndarray, F: np.ndarray, n: int) -> np.ndarray:
    """Ids of the faces with a corner in ``verts``."""
    if verts.size == 0:
        return np.zeros(0, dtype=np.int64)
    mark = np.zeros(n, dtype=bool)
    mark[verts] = True
    return np.flatnonzero(mark[F[:, 0]] | mark[F[:, 1]] | mark[F[:, 2]])


def _star_min(q: np.ndarray, F: np.ndarray, n: int) -> np.ndarray:
    """(n,) smallest ``q`` over the faces around every vertex (1 where there is none)."""
    out = np.ones(n)
    for k in range(3):
        np.minimum.at(out, F[:, k], q)
    return out


#: the default ``max_distance`` of :func:`smooth_surface`, as a fraction of the bounding-box diagonal:
#: in ``benchmarks/bench_surface_smoothing.py`` the 1st percentile of the smallest angle at this distance
#: is within 2 deg of the unbounded run's on 5 of the 6 organic meshes (the coarse hand: 33.6 vs 39.7);
#: without a bound all but the torus move by 2.5e-3 to 1.3e-2 of the diagonal
DEFAULT_MAX_DISTANCE = 2e-3


def resolve_max_distance(max_distance: float | None, diagonal: float) -> float | None:
    """The absolute bound a smoothing run uses: ``max_distance``, or the default (:data:`DEFAULT_MAX_DISTANCE`
    x ``diagonal``) for None; None (no bound) for a value of at least the diagonal (no face of a surface
    whose vertices stay on the input can be that far from it)."""
    if max_distance is None:
        return DEFAULT_MAX_DISTANCE * diagonal
    return None if max_distance >= diagonal else float(max_distance)


#: sin of the smallest angle a run may lose before the guard in :func:`smooth_surface` steps in: rounding
#: (a vertex slid along a straight curve recomputes its faces' angles to within 1e-15)
MIN_ANGLE_SLACK = 1e-9


def smooth_surface(surface: SurfaceMesh, method: str = "odt", iterations: int = 50, tolerance: float = 1e-3,
                   delaunay_flips: bool = True, boundary: str = "fixed", feature_angle: float | None = 60.0,
                   max_distance: float | None = None, selected=None, schedule: str = "vectorized",
                   seed: int | None = 0, progress: bool = False, project: bool = True,
                   dihedral_angle: float = DEFAULT_DIHEDRAL_ANGLE,
                   max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE, backtracks: int = 2,
                   polish: bool = True, hold=None, texture_seams: bool = True, untangle: bool = True,
                   stall: bool = True, name: str = "mesh"):
    """Smooth ``surface`` with ``method``; return ``(new_surface, stats)``.

    Parameters
    ----------
    surface : SurfaceMesh
        Input without zero-area faces; not modified. Where it is not manifold or not
        consistently oriented, the faces there are left as they are and their vertices held
        (:mod:`meshlab_smooth.surface.manifold`; ``stats["held_vertices"]`` counts them).
    method : str, default "odt"
        One of :data:`meshlab_smooth.smoothing.methods.METHODS`.
    iterations : int, default 50
        Largest number of smoothing sweeps.
    tolerance : float, default 1e-3
        Stop when the largest move of a sweep is below ``tolerance`` x the mean edge length.
        Sweeps also stop when the quality has stalled (``stall``).
    delaunay_flips : bool, default True
        Restore the Delaunay property by flips after the moves (the thesis's flipflag).
    boundary : {"fixed", "slide"}, default "fixed"
        Boundary vertices stay, or slide along their boundary curve.
    feature_angle : float or None, default 60
        Degrees; edges with a larger dihedral angle are features (their vertices slide
        along the feature curve, corners stay fixed; features never flip). None: no features.
    max_distance : float or None, default None
        Largest distance (absolute length) between the result and the input, both ways: a
        move or flip is refused if a point of a changed face would be farther than this from
        the input, or a point of the input farther than this from the result (checked at the
        face's samples, the input vertices under it and where its edges cross the input's).
        None: :data:`DEFAULT_MAX_DISTANCE` x the bounding-box diagonal; ``math.inf`` (or any
        value of at least the diagonal): no limit (vertices still stay on the input). Planar
        meshes stay in their plane and ignore it. Untangling keeps to it too: a fold deeper
        than the bound stays (and is counted in ``folded_faces``).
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
    hold : (n,) bool array or None, default None
        Vertices held fixed, with no flip in the faces around them.
    texture_seams : bool, default True
        With per-wedge texture coordinates, seam vertices stay and seam edges never flip, so
        that the texture stays valid (:mod:`meshlab_smooth.surface.texture`); False ignores seams
        (the coordinates are still carried and re-sampled).
    untangle : bool, default True
        First move the free vertices of faces folded against the surface around them until
        they unfold (:mod:`meshlab_smooth.smoothing.untangle`); False keeps folds as they are.
    stall : bool, default True
        Also stop once the quality has stalled (:mod:`meshlab_smooth.smoothing.stopping`;
        ``stats["stalled"]``); False: only ``tolerance`` and ``iterations`` stop the sweeps.
    name : str, default "mesh"
        How the mesh is called in error messages.

    Returns
    -------
    new_surface : SurfaceMesh
        Same vertex count, order and vertex attributes; new positions and (after flips)
        new faces. Face attributes follow the face slots (a flip reuses its two slots);
        texture coordinates are carried and re-sampled at the new positions.
    stats : dict
        method, schedule, iterations, converged, per-sweep lists (moved, rejected, flips,
        max_move as a fraction of the mean edge length), seconds, vertex counts by kind,
        ``max_distance`` (the absolute bound used; None: none), ``folded_faces`` (before, after:
        faces folded against the local orientation,
        :func:`meshlab_smooth.surface.orientation.folded_faces`), ``folded_remaining`` (ids of
        the faces still folded, at most 20), ``untangle`` (the untangling report) and
        ``min_angle_guard``: the smallest angle never ends lower than the input's (unless folds were
        repaired): None when the run kept it, ``"no-worse rerun"`` when the run lowered it and a second run
        with every move under the no-worse rule did not, ``"input kept"`` when both lowered it (the
        result is then the input).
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
    t0 = time.perf_counter()
    surface.validate(require_manifold=False, name=name)
    scale = unit_scale(surface.vertices)
    if scale != 1.0:
        # work at unit scale: exact (a power of two), so results do not depend on the units
        out, stats = smooth_surface(
            surface.with_vertices(surface.vertices * scale), method=method, iterations=iterations,
            tolerance=tolerance, delaunay_flips=delaunay_flips, boundary=boundary, feature_angle=feature_angle,
            max_distance=None if max_distance is None else max_distance * scale, selected=selected,
            schedule=schedule, seed=seed, progress=progress, project=project, dihedral_angle=dihedral_angle,
            max_normal_angle=max_normal_angle, backtracks=backtracks, polish=polish, hold=hold,
            texture_seams=texture_seams, untangle=untangle, stall=stall, name=name)
        out.vertices = out.vertices / scale
        if stats.get("max_distance") is not None:
            stats["max_distance"] /= scale
        stats["seconds"] = time.perf_counter() - t0
        return out, stats
    max_distance = resolve_max_distance(max_distance, surface.bounding_box_diagonal)
    part = manifold_part(surface) if needs_part(surface) else None
    work = surface if part is None else part.surface
    pinned = None if hold is None else np.asarray(hold, dtype=bool)
    if part is not None:
        pinned = part.held if pinned is None else (part.held | pinned[part.vertex_origin])
        if selected is not None:
            selected = np.asarray(selected, dtype=bool)[part.vertex_origin]
    if work.n_faces == 0:
        # nothing manifold to smooth: every vertex is held
        return surface.copy(), {"method": method, "schedule": schedule, "delaunay_flips": bool(delaunay_flips),
                                "planar": False, "iterations": 0, "converged": True, "moved": [], "rejected": [],
                                "flips": [], "max_move": [], "free": 0, "sliding": 0,
                                "fixed": surface.n_vertices, "feature_edges": 0,
                                "held_vertices": int(part.held_input.sum()), "total_flips": 0,
                                "folded_faces": [0, 0], "folded_remaining": [],
                                "seconds": time.perf_counter() - t0}
    seams = None
    if "wedge_texcoord" in work.face_attributes:
        seams = seam_halfedges(work, work.face_attributes["wedge_texcoord"])

    def attempt(no_worse: bool):
        run = _Run(work, method, boundary, feature_angle, max_distance, selected, dihedral_angle,
                   max_normal_angle, project, name, pinned=pinned, locked=seams if texture_seams else None,
                   untangle=untangle, progress=progress)
        stats = {
            "method": method, "schedule": schedule, "delaunay_flips": bool(delaunay_flips),
            "planar": run.planar, "iterations": 0, "converged": False,
            "moved": [], "rejected": [], "flips": [], "max_move": [],
            "free": run.cons.n_free, "sliding": run.cons.n_slide, "fixed": run.cons.n_fixed,
            "feature_edges": run.cons.n_feature_edges, "max_distance": run.max_distance,
            "held_vertices": int(part.held_input.sum()) if part is not None else int(np.sum(pinned)) if pinned is not None else 0,
        }
        rule = StallRule(run.allowed) if stall else None
        if schedule == "sequential":
            run_sequential(run, iterations, tolerance, delaunay_flips, seed, progress, stats, rule, no_worse)
        else:
            _run_vectorized(run, iterations, tolerance, delaunay_flips, backtracks, progress, stats, rule,
                            no_worse)
        if polish:
            stats["polish"] = polish_worst(run.V, run.state, run.input, run.cons.moves, run.feet, run.segs,
                                           project=run.project, max_distance=run.max_distance, allowed=run.allowed,
                                           delaunay_flips=delaunay_flips, distance_bounds=run.dev_ub)
        out = work.copy()
        out.vertices = run.output_vertices(work)
        if not np.array_equal(run.state.F, work.faces):
            out.faces = run.state.F  # same count: face attributes stay with their slots
        still = np.flatnonzero(folded_faces(run.V, run.state.F))
        stats["untangle"] = run.untangle
        stats["folded_faces"] = [run.untangle["folded_before"], int(still.size)]
        stats["folded_remaining"] = (still if part is None else part.faces[still])[:20].tolist()
        return out, stats

    out, stats = attempt(False)
    # the worst triangle must not get worse: the moves of free vertices with flips are not under the
    # no-worse rule (the thesis's algorithm), so run again with every move under it, and keep the input if
    # even that lowers the smallest angle (a repair of folds may, and is kept)
    q_in = sin_min_angle(work.vertices, work.faces).min() - MIN_ANGLE_SLACK
    stats["min_angle_guard"] = None
    if stats["untangle"]["folded_before"] == 0 and sin_min_angle(out.vertices, out.faces).min() < q_in:
        first_seconds = time.perf_counter() - t0
        out, stats = attempt(True)
        stats["min_angle_guard"] = "no-worse rerun"
        if sin_min_angle(out.vertices, out.faces).min() < q_in:
            out = work.copy()
            stats["min_angle_guard"] = "input kept"
        stats["first_attempt_seconds"] = first_seconds
    carry_texture(work, out, seams)
    if part is not None:
        out = merge_back(surface, part, out)
    stats["total_flips"] = int(sum(stats["flips"]) + stats.get("polish", {}).get("flips", 0))
    stats["seconds"] = time.perf_counter() - t0
    return out, stats


def _run_vectorized(run: _Run, iterations, tolerance, delaunay_flips, backtracks, progress, stats, stall=None,
                    no_worse=False):
    smart_method = run.method in SMART or no_worse
    it = range(iterations)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"{run.method} smoothing", unit="sweep")
    for _ in it:
        D = run.targets()
        n = run.V.shape[0]
        cand = np.flatnonzero(np.einsum("ij,ij->i", D, D) > 0.0)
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
            ok = run.accept(rem, X, feet, smart)
            acc = rem[ok]
            run.V[acc] = X[ok]
            run.feet[acc] = feet[ok]
            run.segs[acc] = segs[ok]
            moved += acc.size
            rem = rem[~ok]
            step *= 0.5
        nflips = run.flip() if delaunay_flips else 0
        move = norm3(run.V - V_before).max() if n else 0.0
        rel = move / run.mean_edge if run.mean_edge > 0 else 0.0
        stats["iterations"] += 1
        stats["moved"].append(int(moved))
        stats["rejected"].append(int(rem.size))
        stats["flips"].append(int(nflips))
        stats["max_move"].append(float(rel))
        if rel < tolerance and nflips == 0:
            stats["converged"] = True
            break
        if stall is not None and stall.stalled(run.V, run.state.F):
            stats["converged"] = stats["stalled"] = True
            break

"""Untangling: move vertices until no triangle is folded against the surface around it.

A smoother that refuses every move that inverts a face also refuses every move
that *un*-inverts one, so a folded input triangle
(:mod:`meshlab_smooth.surface.orientation`) stays folded and keeps its
vertices pinned. This pass runs first and repairs them.

Each free vertex of a folded face (then, where that is stuck, each free
neighbour) moves, one after the other (Gauss-Seidel), in the tangent plane of
the surface's local orientation, towards the point that maximises the smallest
signed distance to the lines of its link edges, no farther than needed for a
margin as large as the violation was (the margin is concave along the way).
The point is the optimum of a linear program in the plane (x, y and the
margin t), where three constraints meet, found by trying every triple (stars
are small). Once a mesh has folds, every face against the orientation is mended
with them (:func:`~meshlab_smooth.surface.orientation.against_orientation`: tilted
faces the strict rule does not call folds, and that the smoothers cannot turn).
With a positive margin every triangle of the star
is positively oriented; with a negative one the worst violation is as small
as it can be, so the objective is finite and improves for inverted stars as
in the untangling of Freitag and Plassmann ("Local optimization-based
simplicial mesh untangling and improvement", IJNME 49, 2000) and Knupp's
untangling metric (IJNME 50, 2001). A move is kept only if its margin is
larger than before; after a sweep the moved vertices are projected back onto
the input surface, and a vertex whose faces then fold, degenerate or leave
``max_distance`` is put back. Sweeps stop when nothing is folded, nothing
improves, or after ``sweeps``.

Vertices that may not move (boundary, feature curves, corners, held or
unselected ones) stay, so a fold that needs them to move stays too; the report
says how many and where.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.geometry import NEAR_DEGENERATE_REL_TOL, cross3, dot3, norm3
from meshlab_smooth.surface.left_behind import faces_leave_input_behind
from meshlab_smooth.surface.orientation import against_orientation, folded_faces
from meshlab_smooth.surface.topology import vertex_stars_csr

#: largest number of untangling sweeps
UNTANGLE_SWEEPS = 30
#: stars larger than this are left alone (the triple search is cubic in the star size)
MAX_STAR = 40
#: rings around the folds that the per-vertex programs could not repair, for the harmonic regions
REGION_RINGS = (2, 4, 8)


@kernel
def _best_point_nb(nx, ny, c, s, k):  # pragma: no cover - compiled
    """Maximise t subject to ``nx[j] x + ny[j] y - s[j] t >= c[j]`` (j < k): the optimum among the
    points where three constraints meet. Returns (x, y, t), t = -inf if no such point is feasible."""
    best_t = -np.inf
    bx = 0.0
    by = 0.0
    scale = 0.0
    for j in range(k):
        scale = max(scale, abs(c[j]))
    tol = 1e-12 * max(scale, 1e-300)
    for i in range(k):
        for j in range(i + 1, k):
            for m in range(j + 1, k):
                # Cramer's rule on rows (nx, ny, -s) = c
                a11, a12, a13 = nx[i], ny[i], -s[i]
                a21, a22, a23 = nx[j], ny[j], -s[j]
                a31, a32, a33 = nx[m], ny[m], -s[m]
                det = (a11 * (a22 * a33 - a23 * a32) - a12 * (a21 * a33 - a23 * a31)
                       + a13 * (a21 * a32 - a22 * a31))
                if abs(det) < 1e-12:
                    continue
                b1, b2, b3 = c[i], c[j], c[m]
                x = (b1 * (a22 * a33 - a23 * a32) - a12 * (b2 * a33 - a23 * b3) + a13 * (b2 * a32 - a22 * b3)) / det
                y = (a11 * (b2 * a33 - a23 * b3) - b1 * (a21 * a33 - a23 * a31) + a13 * (a21 * b3 - b2 * a31)) / det
                t = (a11 * (a22 * b3 - b2 * a32) - a12 * (a21 * b3 - b2 * a31) + b1 * (a21 * a32 - a22 * a31)) / det
                if t <= best_t:
                    continue
                ok = True
                for q in range(k):
                    if nx[q] * x + ny[q] * y - s[q] * t < c[q] - tol:
                        ok = False
                        break
                if ok:
                    best_t = t
                    bx = x
                    by = y
    return bx, by, best_t


@kernel
def _untangle_sweep_nb(V, F, sptr, sidx, order, R, fine_too, moved):  # pragma: no cover - compiled
    """One Gauss-Seidel sweep over the vertices ``order``: each moves in the plane normal to ``R[v]``
    towards the best point of :func:`_best_point_nb` if that raises its margin, no farther than
    needed (module docstring); vertices whose star is already untangled move only with
    ``fine_too``. Sets ``moved[v]``."""
    nx = np.empty(MAX_STAR + 4)
    ny = np.empty(MAX_STAR + 4)
    c = np.empty(MAX_STAR + 4)
    s = np.empty(MAX_STAR + 4)
    count = 0
    for v in order:
        deg = sptr[v + 1] - sptr[v]
        if deg < 3 or deg > MAX_STAR:
            continue
        rx, ry, rz = R[v, 0], R[v, 1], R[v, 2]
        # a tangent frame (e1, e2) with e1 x e2 = r
        if abs(rx) < 0.9:
            ax, ay, az = 1.0, 0.0, 0.0
        else:
            ax, ay, az = 0.0, 1.0, 0.0
        d = ax * rx + ay * ry + az * rz
        e1x, e1y, e1z = ax - d * rx, ay - d * ry, az - d * rz
        ln = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
        e1x, e1y, e1z = e1x / ln, e1y / ln, e1z / ln
        e2x, e2y, e2z = ry * e1z - rz * e1y, rz * e1x - rx * e1z, rx * e1y - ry * e1x
        px, py, pz = V[v, 0], V[v, 1], V[v, 2]
        k = 0
        reach = 0.0
        t_now = np.inf
        for q in range(sptr[v], sptr[v + 1]):
            f = sidx[q]
            j = 0
            while F[f, j] != v:
                j += 1
            a = F[f, (j + 1) % 3]
            b = F[f, (j + 2) % 3]
            Ax = (V[a, 0] - px) * e1x + (V[a, 1] - py) * e1y + (V[a, 2] - pz) * e1z
            Ay = (V[a, 0] - px) * e2x + (V[a, 1] - py) * e2y + (V[a, 2] - pz) * e2z
            Bx = (V[b, 0] - px) * e1x + (V[b, 1] - py) * e1y + (V[b, 2] - pz) * e1z
            By = (V[b, 0] - px) * e2x + (V[b, 1] - py) * e2y + (V[b, 2] - pz) * e2z
            dx, dy = Bx - Ax, By - Ay
            ld = math.sqrt(dx * dx + dy * dy)
            if ld == 0.0:
                continue
            # (x, A, B) is positive iff x lies left of A -> B; its signed distance to the line is
            # n . (x - A) with the left normal n = (-dy, dx) / |d|
            nx[k] = -dy / ld
            ny[k] = dx / ld
            c[k] = nx[k] * Ax + ny[k] * Ay
            s[k] = 1.0
            t_now = min(t_now, -c[k])
            reach = max(reach, math.sqrt(Ax * Ax + Ay * Ay), math.sqrt(Bx * Bx + By * By))
            k += 1
        if k < 3 or reach == 0.0 or (t_now > 0.0 and not fine_too):
            continue
        # keep the point within the star's reach: |x|, |y| <= reach
        for q in range(4):
            nx[k] = 1.0 if q == 0 else -1.0 if q == 1 else 0.0
            ny[k] = 1.0 if q == 2 else -1.0 if q == 3 else 0.0
            c[k] = -reach
            s[k] = 0.0
            k += 1
        x, y, t = _best_point_nb(nx, ny, c, s, k)
        if t > t_now + 1e-9 * reach:
            # the margin is concave along the way to the best point: at 2 t_now / (t_now - t) of
            # the way it is at least -t_now > 0, so a tangled star needs to go no farther
            if t_now < 0.0 < t:
                lam = min(1.0, 2.0 * t_now / (t_now - t))
                x *= lam
                y *= lam
            V[v, 0] = px + x * e1x + y * e2x
            V[v, 1] = py + x * e1y + y * e2y
            V[v, 2] = pz + x * e1z + y * e2z
            moved[v] = True
            count += 1
    return count


def _faces_of(mask: np.ndarray, F: np.ndarray) -> np.ndarray:
    return np.flatnonzero(mask[F].any(axis=1))


class _Untangler:
    """The positions, feet and checks one untangling run shares between its two kinds of moves."""

    def __init__(self, V, F, movable, orientation, surface, feet, max_distance, folded=None):
        #: the folds the run starts from (the strict rule)
        self.folded_before = folded_faces(V, F, orientation) if folded is None else np.asarray(folded, bool)
        # once a mesh has folds, every face against the orientation is mended with them (tilted
        # faces beside folds are not folds by the strict rule, but the smoothers cannot turn them)
        self.mend = against_orientation if self.folded_before.any() else folded_faces
        self.V = np.array(V, dtype=np.float64, copy=True)
        self.F = np.ascontiguousarray(F, dtype=np.int64)
        self.n = self.V.shape[0]
        self.movable = np.asarray(movable, dtype=bool)
        self.orientation = orientation
        self.O, self.known = orientation
        self.surface = surface
        self.feet = None if feet is None else np.array(feet, dtype=np.int64, copy=True)
        self.max_distance = max_distance
        self.sptr, self.sidx = vertex_stars_csr(self.F, self.n)
        # every vertex moves in the plane normal to the summed orientation of its faces
        R = np.zeros((self.n, 3))
        idx = self.F.reshape(-1)
        for d in range(3):
            R[:, d] = np.bincount(idx, weights=np.repeat(self.O[:, d], 3), minlength=self.n)
        ln = norm3(R)
        self.has_normal = ln > 0
        R[self.has_normal] /= ln[self.has_normal, None]
        self.R = R
        self.folded = self.mend(self.V, self.F, orientation) if self.folded_before.any() else self.folded_before
        self.ever = np.zeros(self.n, dtype=bool)

    def near_folds(self, rings: int) -> np.ndarray:
        """(n,) bool: vertices within ``rings`` rings of a folded face."""
        near = np.zeros(self.n, dtype=bool)
        near[self.F[self.folded].reshape(-1)] = True
        for _ in range(rings):
            near[self.F[_faces_of(near, self.F)].reshape(-1)] = True
        return near

    def against_at(self, faces: np.ndarray, C: np.ndarray | None = None) -> np.ndarray:
        """(k,) bool: ``faces`` against the known orientation now (``C`` their cross products,
        if at hand): :func:`~meshlab_smooth.surface.orientation.against_orientation` on a subset."""
        if C is None:
            Ff = self.F[faces]
            C = cross3(self.V[Ff[:, 1]] - self.V[Ff[:, 0]], self.V[Ff[:, 2]] - self.V[Ff[:, 0]])
        return self.known[faces] & (dot3(C, self.O[faces]) < 0.0)

    def broken(self, faces: np.ndarray, was_folded: np.ndarray | None = None,
               V_from: np.ndarray | None = None) -> np.ndarray:
        """(k,) bool: faces that are newly folded (not in ``was_folded``, default the current folds),
        nearly degenerate or beyond ``max_distance``; with ``V_from``, also those whose move from there
        left input beyond it (:func:`~meshlab_smooth.surface.left_behind.faces_leave_input_behind`)."""
        V, Ff = self.V, self.F[faces]
        e = [V[Ff[:, 1]] - V[Ff[:, 0]], V[Ff[:, 2]] - V[Ff[:, 1]], V[Ff[:, 0]] - V[Ff[:, 2]]]
        C = cross3(e[0], -e[2])
        l2 = np.max(np.stack([dot3(d, d) for d in e]), axis=0)
        now_folded = self.against_at(faces, C)
        was_folded = self.folded if was_folded is None else was_folded
        bad = (now_folded & ~was_folded[faces]) | (norm3(C) <= NEAR_DEGENERATE_REL_TOL * l2)
        if self.max_distance is not None and self.surface is not None:
            test = np.flatnonzero(~bad)
            dist = self.surface.faces_distance(V, self.F, faces[test], self.feet, self.max_distance)
            bad[test[dist > self.max_distance]] = True
            if V_from is not None:
                test = np.flatnonzero(~bad)
                bad[test[faces_leave_input_behind(self.surface, V_from, V, self.F, faces[test], self.feet,
                                                  self.max_distance)]] = True
        return bad

    def project(self, moved: np.ndarray):
        idx = np.flatnonzero(moved)
        if idx.size and self.surface is not None:
            Q, nf, _ = self.surface.project(self.V[idx], self.feet[idx])
            self.V[idx] = Q
            self.feet[idx] = nf

    def put_back(self, back: np.ndarray, V_old: np.ndarray, feet_old):
        self.V[back] = V_old[back]
        if self.feet is not None:
            self.feet[back] = feet_old[back]

    def put_back_broken(self, moved: np.ndarray, V_ref: np.ndarray, feet_ref, was_folded=None,
                        V_from=None) -> int:
        """Put the ``moved`` vertices of :meth:`broken` faces (``was_folded``, ``V_from`` as there) back to
        ``V_ref`` and ``feet_ref``, round after round, until no moved face is broken; ``moved`` is updated
        in place. Returns the number of vertices put back."""
        total = 0
        for _round in range(100):
            faces = _faces_of(moved, self.F)
            if faces.size == 0:
                break
            bad = self.broken(faces, was_folded, V_from)
            back = np.zeros(self.n, dtype=bool)
            back[self.F[faces[bad]].reshape(-1)] = True
            back &= moved
            if not back.any():
                break
            self.put_back(back, V_ref, feet_ref)
            moved &= ~back
            total += int(back.sum())
        return total

    def finish(self, moved: np.ndarray):
        self.ever |= moved
        self.folded = self.mend(self.V, self.F, self.orientation)

    def keep_input_near(self, V_start: np.ndarray, feet_start) -> int:
        """Put back where the run started the vertices of the faces whose moves, all told, leave input
        farther than ``max_distance`` from the result
        (:func:`~meshlab_smooth.surface.left_behind.faces_leave_input_behind`), then those of the
        faces that breaks (folded where they were not at the start, degenerate, beyond the distance),
        until none is left; returns the number of vertices put back.

        Measured once, against the start: every input point was near a face then, and is still if
        that face is unchanged; per sweep, the check cost more than the untangling itself.
        """
        if self.max_distance is None or self.surface is None:
            return 0
        F = self.F
        moved = np.any(self.V != V_start, axis=1)
        Fs = V_start[F]
        folded_start = self.against_at(np.arange(F.shape[0]), cross3(Fs[:, 1] - Fs[:, 0], Fs[:, 2] - Fs[:, 0]))
        total = self.put_back_broken(moved, V_start, feet_start, was_folded=folded_start, V_from=V_start)
        self.ever &= moved
        self.folded = self.mend(self.V, F, self.orientation)
        return total

    # -- the per-vertex linear programs ------------------------------------------------
    def sweep(self, rings: int = 0) -> int:
        """One Gauss-Seidel sweep of the optimal points over the vertices within ``rings`` rings of a
        fold (with ``rings`` > 0 also those whose star is untangled already); returns the number
        of vertices moved."""
        F, n = self.F, self.n
        cand = np.flatnonzero(self.near_folds(rings) & self.movable & self.has_normal)
        if cand.size == 0:
            return 0
        # the vertices with the most folded faces around them go first
        nfold = np.bincount(F[self.folded].reshape(-1), minlength=n)
        cand = cand[np.argsort(-nfold[cand], kind="stable")]
        V_old = self.V.copy()
        feet_old = None if self.feet is None else self.feet.copy()
        moved = np.zeros(n, dtype=bool)
        _untangle_sweep_nb(self.V, F, self.sptr, self.sidx, cand, self.R, rings > 0, moved)
        self.project(moved)
        # put back the moves whose faces fold anew, degenerate or leave max_distance
        self.put_back_broken(moved, V_old, feet_old)
        self.finish(moved)
        return int(moved.sum())

    # -- harmonic regions ----------------------------------------------------------------
    def regions(self, rings: int) -> int:
        """Replace the free vertices within ``rings`` rings of every remaining fold by the harmonic
        (Tutte) interpolation of the region's other vertices, region by region; a region is kept
        only if it has fewer folds after. Returns the number of regions kept.

        Tutte's theorem: a disk whose boundary is convex and whose every inner vertex is the mean
        of its neighbours is embedded without a fold; around a fold in a smooth surface the
        region's boundary is nearly planar and nearly convex, so where the per-vertex programs
        are stuck (a cluster of folds whose vertices must move together) this usually repairs it.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.sparse.linalg import splu

        F, n = self.F, self.n
        inner = self.near_folds(rings) & self.movable
        if not inner.any():
            return 0
        E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        E = np.unique(np.sort(E, axis=1), axis=0)
        A = coo_matrix((np.ones(2 * len(E)), (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])),
                       shape=(n, n)).tocsr()
        deg = np.asarray(A.sum(axis=1)).ravel()
        # a region must touch a fixed rim (a whole closed part inside it has no harmonic solution)
        _, comp = connected_components(A[inner][:, inner], directed=False)
        rim = np.asarray(A[inner][:, ~inner].sum(axis=1)).ravel() > 0
        anchored = np.bincount(comp, weights=rim, minlength=comp.max() + 1 if comp.size else 0) > 0
        inner[np.flatnonzero(inner)[~anchored[comp]]] = False
        if not inner.any():
            return 0
        I = np.flatnonzero(inner)
        pos = np.full(n, -1, dtype=np.int64)
        pos[I] = np.arange(I.size)
        A_I = A[I]
        A_II = A_I[:, I]
        L = (coo_matrix((deg[I], (np.arange(I.size), np.arange(I.size))), shape=(I.size, I.size))
             - A_II).tocsc()
        outer = ~inner
        rhs = A_I[:, np.flatnonzero(outer)] @ self.V[outer]
        X = splu(L).solve(np.ascontiguousarray(rhs))
        _, comp = connected_components(A_II, directed=False)
        V_old = self.V.copy()
        feet_old = None if self.feet is None else self.feet.copy()
        before = self.folded.copy()
        self.V[I] = X
        moved = inner.copy()
        self.project(moved)
        # keep a region only if nothing breaks and it has fewer folds than before
        faces = _faces_of(moved, F)
        region = comp[pos[F[faces]].max(axis=1)]  # every such face has an inner vertex
        bad = self.broken(faces)
        folds_after = self.against_at(faces)
        k = comp.max() + 1
        worse = np.bincount(region, weights=bad, minlength=k) > 0
        gain = (np.bincount(region, weights=before[faces], minlength=k)
                - np.bincount(region, weights=folds_after, minlength=k))
        reject = worse | (gain <= 0)
        back = np.zeros(n, dtype=bool)
        back[I[reject[comp]]] = True
        self.put_back(back, V_old, feet_old)
        moved &= ~back
        self.finish(moved)
        return int((~reject).sum())


def untangle_folds(V: np.ndarray, F: np.ndarray, movable: np.ndarray, orientation, surface=None, feet=None,
                   max_distance: float | None = None, sweeps: int = UNTANGLE_SWEEPS, progress: bool = False,
                   folded=None):
    """Move the ``movable`` vertices of folded faces (and their neighbours) until none is folded.

    Per-vertex optimal points first (module docstring); where folds remain, harmonic regions of
    ``REGION_RINGS`` rings around them, then the per-vertex points again.

    Parameters
    ----------
    V : (n, 3) array
        Positions; not modified.
    F : (m, 3) int array
        Faces of a manifold, consistently oriented mesh.
    movable : (n,) bool array
        Vertices that may move (free vertices).
    orientation : (orientation, known)
        :func:`meshlab_smooth.surface.orientation.local_orientation` of the input: what folded means.
    surface : InputSurface or None, default None
        Moved vertices are projected onto it (None: they stay in their tangent planes).
    feet : (n,) int array or None, default None
        Input faces under the vertices (with ``surface``).
    max_distance : float or None, default None
        A move whose faces leave this distance from ``surface`` is put back.
    sweeps : int, default UNTANGLE_SWEEPS (30)
        Largest number of per-vertex sweeps in each round.
    progress : bool, default False
        Print one line per sweep.
    folded : (m,) bool array or None, default None
        :func:`~meshlab_smooth.surface.orientation.folded_faces` of ``V, F`` against
        ``orientation``, if the caller has it already (None: computed here).

    Returns
    -------
    V_new : (n, 3) array
    feet_new : (n,) int array or None
    report : dict
        ``folded_before``, ``folded_after``, ``untangled_vertices`` (vertices moved), ``sweeps``,
        ``regions`` (harmonic regions kept), ``put_back`` (vertices put back where they started, whose
        moves left input beyond ``max_distance``: :meth:`_Untangler.keep_input_near`),
        ``remaining_faces`` (ids of the faces still folded, at most 20).
    """
    u = _Untangler(V, F, movable, orientation, surface, feet, max_distance, folded)
    V_start = u.V.copy()
    feet_start = None if u.feet is None else u.feet.copy()
    report = {"folded_before": int(u.folded_before.sum()), "untangled_vertices": 0, "sweeps": 0, "regions": 0}

    def say(what):
        if progress:
            print(f"untangle {what}: {int(u.folded.sum())} folded faces", flush=True)

    for rings in (None,) + REGION_RINGS:
        if rings is not None:
            if not u.folded.any():
                break
            report["regions"] += u.regions(rings)
            say(f"harmonic regions of {rings} rings")
        best = u.folded.sum()
        stale = 0
        near = 0  # the vertices of folds first; their neighbours too once that is stuck
        for _ in range(sweeps):
            if not u.folded.any():
                break
            moved = u.sweep(near)
            report["sweeps"] += 1
            say(f"sweep {report['sweeps']} ({moved} moved)")
            if u.folded.sum() < best:
                best = u.folded.sum()
                stale = 0
            else:
                stale += 1
                if near == 0 and (stale >= 2 or not moved):
                    near, stale = 1, 0
                elif stale >= 3 or not moved:
                    break
    report["put_back"] = u.keep_input_near(V_start, feet_start)
    say(f"input kept near ({report['put_back']} put back)")
    left = folded_faces(u.V, u.F, u.orientation)
    report["folded_after"] = int(left.sum())
    report["untangled_vertices"] = int(u.ever.sum())
    report["remaining_faces"] = np.flatnonzero(left)[:20].tolist()
    return u.V, u.feet, report

"""Vertex smoothing of tetrahedral meshes, with and without flipping.

Methods (thesis "A Comparative Study of Mesh Smoothing Methods with Flipping in
2D and 3D", sec. 2.2, extended to 3D as in its sec. 4.2):

* ``laplacian``: the centroid of the neighbouring vertices (eq. 2.1); moved
  whenever no tet inverts;
* ``smart_laplacian``: the same target, moved only if the worst quality of the
  star does not drop (Freitag, "On combining Laplacian and optimization-based
  mesh smoothing techniques", 1997);
* ``odt``: optimal Delaunay triangulation, the volume-weighted average of the
  circumcenters of the star, sum |T| c_T / sum |T| -- Chen & Xu's update
  (thesis eq. 2.5; "Optimal Delaunay triangulations", J. Comput. Math. 2004) in the
  closed form of Alliez et al. ("Variational tetrahedral meshing", SIGGRAPH 2005);
* ``cvt``: a Lloyd step of the centroidal Voronoi tessellation (Du, Faber &
  Gunzburger 1999): the centroid of the vertex's circumcentric dual cell, i.e. a
  weighted average of the circumcenters of its tets and faces and the midpoints of
  its edges (each dual piece (v, edge midpoint, face circumcenter, tet circumcenter)
  weighted by its volume). The thesis's eq. 2.4 -- circumcenters weighted by tet
  volume -- coincides with the ODT update above, so ``cvt`` takes the true
  dual-cell centroid instead;
* ``aspect_ratio``: for each incident tet, the point of its circumsphere farthest
  from the opposite face (the 3D version of Vartziotis-style aspect ratio
  smoothing, thesis sec. 2.2.6), averaged; as in the thesis only vertices whose
  longest/shortest incident edge ratio exceeds 1.5 move;
* ``optimize``: optimization-based smoothing that maximises the worst quality of
  the star (nonsmooth steepest ascent on the active set of worst tets, Freitag &
  Ollivier-Gooch, "Tetrahedral mesh improvement using swapping and smoothing",
  1997; Klingner & Shewchuk, "Aggressive tetrahedral mesh improvement", 2007).

Acceptance follows the thesis's Algorithm 1: without flipping a vertex moves only
if the worst quality of its star does not decrease (plain ``laplacian`` only needs
valid tets); with flipping it moves whenever no tet inverts and then the star is
made Delaunay by Lawson flips (``makeDelaunay``). ``flip_mode="naive"`` is the
thesis's immediate flipping (which multiplied slivers, Table 4.4); ``"guarded"``
(default) refuses moves and flips that would add slivers (radius ratio > 10).
Validity is decided by the exact ``orient3d``: no move ever inverts or flattens a
tet. Boundary vertices stay fixed (``boundary="frozen"``) or slide within their
planar boundary fan and along straight feature curves (``"slide"``), corners fixed,
so the boundary surface and the volume keep their shape.
"""

from __future__ import annotations

import math
import time

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.topology import append_unique_nb
from meshlab_smooth.tet.improve._core import (MAX_STAR, V_FIXED, V_INTERIOR, V_SURFACE, WorkMesh,
                                              check_boundary_mode, gather_star)
from meshlab_smooth.tet.improve.methods import (CODES, M_ASPECT, M_CVT, M_LAPLACIAN, M_ODT, M_OPTIMIZE, M_SMART,
                                                 METHODS)
from meshlab_smooth.tet.improve._kernels import (
    F1,
    I1,
    I2,
    P2,
    circumcenter,
    is_sliver,
    signature,
    tet_quality,
    tet_volume,
)
from meshlab_smooth.tet.improve.flips import CRIT_GUARDED, CRIT_VALID, delaunay_flip_queue
from meshlab_smooth.tet.improve.regions import keeps_cell_data
from meshlab_smooth.tet.mesh import TetMesh

ACCEPT_IMPROVE = 0  # worst star quality must not drop (Algorithm 1 without flips)
ACCEPT_VALID = 1    # no inverted tet (Algorithm 1 with flips, naive)
ACCEPT_GUARDED = 2  # valid and no more slivers in the star


@kernel(signature("float64", P2, I2, I1, "int64", "int64", F1))
def star_quality_min(P, T, star, ns, qm, qbuf):
    """Worst quality of the tets ``star[:ns]``; each one's quality into ``qbuf``."""
    worst = np.inf
    for k in range(ns):
        t = star[k]
        q = tet_quality(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], qm)
        qbuf[k] = q
        if q < worst:
            worst = q
    return worst


@kernel
def _star_slivers(P, T, star, ns):
    c = 0
    for k in range(ns):
        t = star[k]
        if is_sliver(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3]):
            c += 1
    return c


@kernel
def slide_frame(P, T, N, VF, v, star, ns, frame):
    """How vertex v may move: returns 0 fixed, 3 free (interior), 2 in the plane
    with unit normal ``frame[0]``, 1 along the line with unit direction
    ``frame[0]``. A surface vertex slides only if its boundary fan is planar; a
    feature vertex only if its fan has two planar sides meeting on a straight line."""
    f = VF[v]
    if f == V_INTERIOR:
        return 3
    if f == V_FIXED:
        return 0
    # outward unit normals of the boundary faces around v, clustered
    nc = 0
    cl = np.empty((2, 3))
    for k in range(ns):
        t = star[k]
        for i in range(4):
            if N[t, i] >= 0 or T[t, i] == v:
                continue
            a = T[t, (i + 1) % 4]
            b = T[t, (i + 2) % 4]
            c = T[t, (i + 3) % 4]
            ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
            wx, wy, wz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
            nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
            ln = math.sqrt(nx * nx + ny * ny + nz * nz)
            if ln == 0.0:
                return 0
            nx, ny, nz = nx / ln, ny / ln, nz / ln
            hit = False
            for j in range(nc):
                if nx * cl[j, 0] + ny * cl[j, 1] + nz * cl[j, 2] > 1.0 - 1e-12:
                    hit = True
            if not hit:
                if nc == 2:
                    return 0
                cl[nc, 0], cl[nc, 1], cl[nc, 2] = nx, ny, nz
                nc += 1
    if nc == 1 and f == V_SURFACE:
        frame[0, :] = cl[0, :]
        return 2
    if nc == 2:
        dx = cl[0, 1] * cl[1, 2] - cl[0, 2] * cl[1, 1]
        dy = cl[0, 2] * cl[1, 0] - cl[0, 0] * cl[1, 2]
        dz = cl[0, 0] * cl[1, 1] - cl[0, 1] * cl[1, 0]
        ln = math.sqrt(dx * dx + dy * dy + dz * dz)
        if ln < 1e-9:
            return 0
        frame[0, 0], frame[0, 1], frame[0, 2] = dx / ln, dy / ln, dz / ln
        return 1
    return 0


@kernel
def _constrain(P, v, x, kind, frame):
    """Project the displacement x - P[v] onto the allowed plane / line."""
    dx = x[0] - P[v, 0]
    dy = x[1] - P[v, 1]
    dz = x[2] - P[v, 2]
    n0, n1, n2 = frame[0, 0], frame[0, 1], frame[0, 2]
    s = dx * n0 + dy * n1 + dz * n2
    if kind == 2:
        dx, dy, dz = dx - s * n0, dy - s * n1, dz - s * n2
    elif kind == 1:
        dx, dy, dz = s * n0, s * n1, s * n2
    elif kind == 0:
        dx, dy, dz = 0.0, 0.0, 0.0
    x[0] = P[v, 0] + dx
    x[1] = P[v, 1] + dy
    x[2] = P[v, 2] + dz


@kernel
def smoothing_target(P, T, v, star, ns, method, x):
    """Target position of vertex v by ``method`` into x; False if undefined."""
    x[:] = 0.0
    if method == M_LAPLACIAN or method == M_SMART:
        # centroid of the distinct neighbours
        seen = np.empty(4 * ns, dtype=np.int64)
        nn = 0
        for k in range(ns):
            t = star[k]
            for i in range(4):
                w = T[t, i]
                if w != v and append_unique_nb(seen, nn, w) > nn:
                    nn += 1
                    x += P[w]
        if nn == 0:
            return False
        x /= nn
        return True
    c = np.empty(3)
    if method == M_ODT:
        wsum = 0.0
        for k in range(ns):
            t = star[k]
            vol = abs(tet_volume(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3]))
            if not circumcenter(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], c):
                return False
            x += vol * c
            wsum += vol
        if wsum <= 0.0:
            return False
        x /= wsum
        return True
    if method == M_CVT:
        wsum = 0.0
        p = P[v]
        for k in range(ns):
            t = star[k]
            if not circumcenter(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], c):
                return False
            oth = np.empty(3, dtype=np.int64)
            no = 0
            for i in range(4):
                if T[t, i] != v:
                    oth[no] = T[t, i]
                    no += 1
            for f in range(3):  # faces (v, oth[f], oth[f+1])
                qa = P[oth[f]]
                qb = P[oth[(f + 1) % 3]]
                ua = qa - p
                ub = qb - p
                ax = ua[1] * ub[2] - ua[2] * ub[1]
                ay = ua[2] * ub[0] - ua[0] * ub[2]
                az = ua[0] * ub[1] - ua[1] * ub[0]
                l2 = ax * ax + ay * ay + az * az
                if l2 == 0.0:
                    return False
                la = (ua ** 2).sum()
                lb = (ub ** 2).sum()
                # face circumcenter: p + ((|ua|^2 ub - |ub|^2 ua) x (ua x ub)) / (2 |ua x ub|^2)
                wx = la * ub[0] - lb * ua[0]
                wy = la * ub[1] - lb * ua[1]
                wz = la * ub[2] - lb * ua[2]
                cf = np.empty(3)
                cf[0] = p[0] + (wy * az - wz * ay) / (2.0 * l2)
                cf[1] = p[1] + (wz * ax - wx * az) / (2.0 * l2)
                cf[2] = p[2] + (wx * ay - wy * ax) / (2.0 * l2)
                for m in range(2):
                    me = 0.5 * (p + (qa if m == 0 else qb))
                    e1 = me - p
                    e2 = cf - p
                    e3 = c - p
                    vol = abs(e1[0] * (e2[1] * e3[2] - e2[2] * e3[1])
                              + e1[1] * (e2[2] * e3[0] - e2[0] * e3[2])
                              + e1[2] * (e2[0] * e3[1] - e2[1] * e3[0])) / 6.0
                    x += vol * 0.25 * (p + me + cf + c)
                    wsum += vol
        if wsum <= 0.0:
            return False
        x /= wsum
        return True
    if method == M_ASPECT:
        lmin = np.inf
        lmax = 0.0
        for k in range(ns):
            t = star[k]
            for i in range(4):
                w = T[t, i]
                if w != v:
                    ln = math.sqrt(((P[w] - P[v]) ** 2).sum())
                    lmin = min(lmin, ln)
                    lmax = max(lmax, ln)
        if not lmax > 1.5 * lmin:
            return False
        for k in range(ns):
            t = star[k]
            if not circumcenter(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], c):
                return False
            R = math.sqrt(((P[v] - c) ** 2).sum())
            oth = np.empty(3, dtype=np.int64)
            no = 0
            for i in range(4):
                if T[t, i] != v:
                    oth[no] = T[t, i]
                    no += 1
            u = P[oth[1]] - P[oth[0]]
            w = P[oth[2]] - P[oth[0]]
            nx = u[1] * w[2] - u[2] * w[1]
            ny = u[2] * w[0] - u[0] * w[2]
            nz = u[0] * w[1] - u[1] * w[0]
            ln = math.sqrt(nx * nx + ny * ny + nz * nz)
            if ln == 0.0:
                return False
            side = ((P[v, 0] - P[oth[0], 0]) * nx + (P[v, 1] - P[oth[0], 1]) * ny
                    + (P[v, 2] - P[oth[0], 2]) * nz)
            sg = 1.0 if side >= 0 else -1.0
            x[0] += c[0] + sg * R * nx / ln
            x[1] += c[1] + sg * R * ny / ln
            x[2] += c[2] + sg * R * nz / ln
        x /= ns
        return True
    return False


@kernel
def try_move(P, T, Q, v, x, star, ns, qm, accept, qbuf):
    """Move v to x if ``accept`` allows; updates Q of the star. Returns True if moved."""
    oldmin = np.inf
    for k in range(ns):
        oldmin = min(oldmin, Q[star[k]])
    old_s = 0
    if accept == ACCEPT_GUARDED:
        old_s = _star_slivers(P, T, star, ns)
    ox, oy, oz = P[v, 0], P[v, 1], P[v, 2]
    P[v, 0], P[v, 1], P[v, 2] = x[0], x[1], x[2]
    newmin = star_quality_min(P, T, star, ns, qm, qbuf)
    ok = newmin > 0.0
    if ok and accept == ACCEPT_IMPROVE:
        ok = newmin >= oldmin
    if ok and accept == ACCEPT_GUARDED:
        ok = _star_slivers(P, T, star, ns) <= old_s
    if not ok:
        P[v, 0], P[v, 1], P[v, 2] = ox, oy, oz
        return False
    for k in range(ns):
        Q[star[k]] = qbuf[k]
    return True


@kernel
def _grad(P, T, t, v, qm, q0, h, g):
    """Forward-difference gradient of the quality of tet t w.r.t. vertex v."""
    for d in range(3):
        old = P[v, d]
        P[v, d] = old + h
        g[d] = (tet_quality(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], qm) - q0) / h
        P[v, d] = old


@kernel(signature("boolean", P2, I2, F1, "int64", I1, "int64", "int64", "int64", P2, "int64", F1))
def optimize_vertex(P, T, Q, v, star, ns, qm, kind, frame, max_iter, qbuf):
    """Raise the worst quality of v's star by nonsmooth steepest ascent.

    Each step takes the min-norm vector of the convex hull of the gradients of the
    nearly-worst tets (the steepest ascent direction of their minimum), predicts
    the step at which another tet would become the worst, and halves it until the
    worst quality rises. Returns True if v moved.
    """
    if kind == 0 or ns == 0:
        return False
    # local length scale
    L = 0.0
    for k in range(ns):
        t = star[k]
        for i in range(4):
            w = T[t, i]
            if w != v:
                L += math.sqrt(((P[w] - P[v]) ** 2).sum())
    L /= 3.0 * ns
    h = 1e-6 * L
    worst = star_quality_min(P, T, star, ns, qm, qbuf)
    if worst <= 0.0:
        return False
    moved = False
    G = np.empty((8, 3))
    g = np.empty(3)
    d = np.empty(3)
    act = np.empty(8, dtype=np.int64)
    x0 = np.empty(3)
    for it in range(max_iter):
        # active set: the worst tets (up to 8)
        na = 0
        tol = 1e-3 + 0.02 * worst
        for k in range(ns):
            if qbuf[k] <= worst + tol and na < 8:
                act[na] = k
                na += 1
        for j in range(na):
            _grad(P, T, star[act[j]], v, qm, qbuf[act[j]], h, g)
            if kind == 2:
                s = g[0] * frame[0, 0] + g[1] * frame[0, 1] + g[2] * frame[0, 2]
                g[0] -= s * frame[0, 0]
                g[1] -= s * frame[0, 1]
                g[2] -= s * frame[0, 2]
            elif kind == 1:
                s = g[0] * frame[0, 0] + g[1] * frame[0, 1] + g[2] * frame[0, 2]
                g[0], g[1], g[2] = s * frame[0, 0], s * frame[0, 1], s * frame[0, 2]
            G[j, :] = g
        # min-norm point of the convex hull of the gradients (Gilbert's algorithm)
        d[:] = G[0]
        for _ in range(30):
            best = 0
            bdot = np.inf
            for j in range(na):
                dot = G[j, 0] * d[0] + G[j, 1] * d[1] + G[j, 2] * d[2]
                if dot < bdot:
                    bdot = dot
                    best = j
            dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            if dd - bdot <= 1e-12 * dd:
                break
            diff = G[best] - d
            den = (diff ** 2).sum()
            if den == 0.0:
                break
            s = min(1.0, max(0.0, (dd - bdot) / den))
            d += s * diff
        dn = math.sqrt((d ** 2).sum())
        if dn < 1e-12:
            break
        # the rate of the worst tet along d; predict where another tet overtakes it
        rate = np.inf
        for j in range(na):
            rate = min(rate, G[j, 0] * d[0] + G[j, 1] * d[1] + G[j, 2] * d[2])
        if rate <= 0.0:
            break
        alpha = 0.1 * L / dn
        x0[:] = P[v]
        for k in range(ns):
            t = star[k]
            if qbuf[k] <= worst + tol:
                continue
            _grad(P, T, t, v, qm, qbuf[k], h, g)
            r = g[0] * d[0] + g[1] * d[1] + g[2] * d[2]
            if r < rate:
                a = (qbuf[k] - worst) / (rate - r)
                if a < alpha:
                    alpha = a
        alpha = max(alpha, 1e-4 * L / dn)
        improved = False
        for _ in range(10):
            P[v, 0] = x0[0] + alpha * d[0]
            P[v, 1] = x0[1] + alpha * d[1]
            P[v, 2] = x0[2] + alpha * d[2]
            nw = star_quality_min(P, T, star, ns, qm, qbuf)
            if nw > worst:
                worst = nw
                improved = True
                break
            alpha *= 0.5
        if not improved:
            P[v, 0], P[v, 1], P[v, 2] = x0[0], x0[1], x0[2]
            worst = star_quality_min(P, T, star, ns, qm, qbuf)
            break
        moved = True
    if moved:
        for k in range(ns):
            Q[star[k]] = qbuf[k]
    return moved


@kernel
def smooth_sweep(P, T, N, VT, VF, Q, FREE, MARK, cnt, verts, method, qm, accept, flip,
                 boundary_flips, max_iter):
    """One pass of ``method`` over ``verts``. With ``flip`` each moved vertex's star
    is made Delaunay (CRIT_VALID if accept is ACCEPT_VALID, else CRIT_GUARDED).
    Returns (moved, flips, full)."""
    star = np.empty(MAX_STAR, dtype=np.int64)
    qbuf = np.empty(MAX_STAR)
    frame = np.empty((1, 3))
    x = np.empty(3)
    moved = 0
    flips = 0
    for idx in range(verts.shape[0]):
        v = verts[idx]
        if VT[v] < 0 or VF[v] == V_FIXED:
            continue
        ns = gather_star(v, T, N, VT, MARK, cnt, star)
        if ns <= 0:
            continue
        kind = slide_frame(P, T, N, VF, v, star, ns, frame)
        if kind == 0:
            continue
        if method == M_OPTIMIZE:
            ok = optimize_vertex(P, T, Q, v, star, ns, qm, kind, frame, max_iter, qbuf)
        else:
            if not smoothing_target(P, T, v, star, ns, method, x):
                continue
            _constrain(P, v, x, kind, frame)
            acc = accept
            if method == M_SMART and acc == ACCEPT_VALID:
                acc = ACCEPT_IMPROVE
            ok = try_move(P, T, Q, v, x, star, ns, qm, acc, qbuf)
        if ok:
            moved += 1
            if flip:
                crit = CRIT_VALID if accept == ACCEPT_VALID else CRIT_GUARDED
                nf, full = delaunay_flip_queue(P, T, N, VT, VF, Q, FREE, MARK, cnt, star, ns, qm,
                                               crit, boundary_flips, 100000)
                flips += nf
                if full:
                    return moved, flips, True
    return moved, flips, False


@keeps_cell_data
def smooth_tet_mesh(tet: TetMesh, method: str = "cvt", iterations: int = 5, *, flip: bool = False,
                    flip_mode: str = "guarded", boundary: str = "frozen", quality: str = "combined",
                    feature_angle: float = 30.0, max_iter: int = 6, time_limit: float | None = None):
    """Smooth the vertices of a tet mesh (thesis Algorithm 1).

    Parameters
    ----------
    tet : TetMesh
        Input mesh (not modified).
    method : str, default "cvt"
        One of :data:`METHODS`.
    iterations : int, default 5
        Sweeps over all movable vertices.
    flip : bool, default False
        Algorithm 1's ``flipflag``: after each move, restore the Delaunay property
        of the star by flips.
    flip_mode : {"guarded", "naive"}, default "guarded"
        With ``flip``: "naive" moves whenever no tet inverts and flips every
        non-Delaunay face (the thesis's Table 4.4 behaviour); "guarded" refuses
        moves and flips that add slivers (radius ratio > 10). Without ``flip``
        moves must not lower the star's worst quality (except plain ``laplacian``,
        which only needs valid tets).
    boundary : {"frozen", "slide"}, default "frozen"
        Boundary vertices fixed, or sliding on planar fans / straight feature lines.
    quality : {"combined", "min_dihedral", "solid_angle", "radius_ratio"}, default "combined"
        Measure used by the acceptance tests and by ``optimize``.
    feature_angle : float, default 30.0
        Feature edge angle (degrees) for ``boundary="slide"``.
    max_iter : int, default 6
        Ascent steps per vertex of ``optimize``.
    time_limit : float, optional
        Stop after this many seconds (checked between sweeps); default none.

    Returns
    -------
    (TetMesh, dict)
        The smoothed mesh and statistics (``moved``, ``flips``, ``sweeps``).
    """
    if method not in METHODS:
        raise MeshInputError(f"unknown smoothing method {method!r}; choose one of {', '.join(METHODS)}")
    if flip_mode not in ("guarded", "naive"):
        raise MeshInputError(f"flip_mode must be 'guarded' or 'naive', got {flip_mode!r}")
    if iterations < 0:
        raise MeshInputError(f"iterations must be >= 0, got {iterations}")
    check_boundary_mode(boundary, "smooth_tet_mesh")
    wm = WorkMesh(tet, quality=quality, boundary=boundary, feature_angle=feature_angle, spare=0.5)
    stats = smooth_work_mesh(wm, method, iterations, flip=flip, flip_mode=flip_mode,
                             max_iter=max_iter, time_limit=time_limit)
    return wm.to_tetmesh(release=True), stats


def smooth_work_mesh(wm: WorkMesh, method: str, iterations: int, *, flip: bool = False,
                     flip_mode: str = "guarded", max_iter: int = 6, time_limit: float | None = None,
                     vertices=None) -> dict:
    """:func:`smooth_tet_mesh` on a :class:`WorkMesh` in place (``vertices``: which
    to visit, default all movable ones)."""
    m = CODES[method]
    if flip:
        accept = ACCEPT_VALID if flip_mode == "naive" else ACCEPT_GUARDED
    else:
        accept = ACCEPT_VALID if method == "laplacian" else ACCEPT_IMPROVE
    t0 = time.perf_counter()
    total_moved = total_flips = sweeps = 0
    for _ in range(iterations):
        npts = int(wm.cnt[0])
        verts = np.flatnonzero(wm.VF[:npts] != V_FIXED) if vertices is None else np.asarray(vertices, np.int64)
        while True:
            moved, flips, full = smooth_sweep(*wm.arrays, verts, m, wm.qm, accept, flip,
                                              wm.boundary == "slide", max_iter)
            total_moved += moved
            total_flips += flips
            if not full:
                break
            wm.ensure(len(wm.T) // 2)
        sweeps += 1
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
    return {"moved": total_moved, "flips": total_flips, "sweeps": sweeps,
            "seconds": time.perf_counter() - t0}

"""Untangling tet meshes: interior vertices move until no tet is inverted.

A tet mesh whose tets are listed consistently (every interior face seen in
opposite orders by its two tets) can still have tets of negative volume, where
a vertex was pushed past the face opposite it (:class:`~meshlab_smooth.tet.mesh.TetMesh`
keeps them in ``inverted_tets``; tets merely *listed* in the other order are
reordered instead). The quality pipeline cannot start from such a mesh.

Each interior vertex of an inverted tet (then also its interior neighbours)
moves, one after the other, to the point that maximises the smallest signed
distance to the planes of its star's opposite faces: a linear program in
(x, y, z, t) solved exactly (HiGHS through :func:`scipy.optimize.linprog`),
the max-min untangling of Freitag and Plassmann ("Local optimization-based
simplicial mesh untangling and improvement", IJNME 49, 2000). A move is kept
only if no tet of the star turns non-positive that was positive and the number
of non-positive tets of the star drops (or, equal, their worst distance
rises), with orientation decided exactly. Boundary vertices never move, so the
boundary is unchanged; a tangle that needs them to move stays and is reported.
"""

from __future__ import annotations

import time

import numpy as np

from meshlab_smooth.errors import first_ids
from meshlab_smooth.tet.mesh import LOCAL_FACES, TetMesh, tet_orientation

#: largest number of sweeps
UNTANGLE_SWEEPS = 20


def _best_point(P: np.ndarray, T: np.ndarray, star: np.ndarray, v: int):
    """The max-min point of vertex ``v`` over its ``star`` tets: (x (3,), t, t now)."""
    from scipy.optimize import linprog

    tets = T[star]
    slot = np.argmax(tets == v, axis=1)
    faces = tets[np.arange(len(star))[:, None], LOCAL_FACES[slot]]  # outward, opposite v
    a, b, c = P[faces[:, 0]], P[faces[:, 1]], P[faces[:, 2]]
    n = np.cross(b - a, c - a)
    ln = np.linalg.norm(n, axis=1)
    keep = ln > 0
    inward = -n[keep] / ln[keep, None]
    a = a[keep]
    # distance of x to face plane on the tet's side: inward . (x - a) >= t
    A = np.c_[-inward, np.ones(len(inward))]
    rhs = -np.einsum("ij,ij->i", inward, a)
    x0 = P[v]
    reach = float(np.max(np.linalg.norm(P[np.unique(faces)] - x0, axis=1)))
    t_now = float(np.min(inward @ x0 - np.einsum("ij,ij->i", inward, a)))
    bounds = [(x0[k] - reach, x0[k] + reach) for k in range(3)] + [(None, reach)]
    res = linprog(np.array([0.0, 0.0, 0.0, -1.0]), A_ub=A, b_ub=rhs, bounds=bounds, method="highs")
    if res.status != 0:
        return x0, t_now, t_now
    return res.x[:3], float(res.x[3]), t_now


def untangle_tet_mesh(tet: TetMesh, sweeps: int = UNTANGLE_SWEEPS, verbose: bool = False):
    """Move interior vertices of ``tet`` until no tet is inverted; return ``(TetMesh, report)``.

    Parameters
    ----------
    tet : TetMesh
        A consistently listed mesh (not modified).
    sweeps : int, default UNTANGLE_SWEEPS (20)
        Largest number of sweeps over the vertices of inverted tets.
    verbose : bool, default False
        Print one line per sweep.

    Returns
    -------
    (TetMesh, dict)
        The mesh with new interior positions (same tets) and ``inverted_before``,
        ``inverted_after``, ``moved_vertices``, ``sweeps``, ``seconds`` and
        ``remaining_tets`` (ids of the tets still inverted, at most 20).
    """
    t0 = time.perf_counter()
    P = np.array(tet.points, dtype=np.float64, copy=True)
    T = np.asarray(tet.tets)
    sign = tet_orientation(P, T)
    report = {"inverted_before": int((sign < 0).sum()), "moved_vertices": 0, "sweeps": 0}
    interior = tet.vertex_class == 0
    ptr, idx = tet.vertex_tets_csr
    moved_ever = np.zeros(tet.n_points, dtype=bool)
    best = int((sign <= 0).sum())
    stale = 0
    rings = 0
    for sweep in range(sweeps):
        bad = sign <= 0
        if not bad.any():
            break
        near = np.zeros(tet.n_points, dtype=bool)
        near[T[bad].reshape(-1)] = True
        for _ in range(rings):
            near[T[near[T].any(axis=1)].reshape(-1)] = True
        cand = np.flatnonzero(near & interior)
        nbad = np.bincount(T[bad].reshape(-1), minlength=tet.n_points)
        cand = cand[np.argsort(-nbad[cand], kind="stable")]
        moved = 0
        for v in cand:
            star = idx[ptr[v]:ptr[v + 1]]
            x, t, t_now = _best_point(P, T, star, v)
            if not t > t_now:
                continue
            old = P[v].copy()
            before = sign[star]
            P[v] = x
            after = tet_orientation(P, T[star])
            worse = np.any((before > 0) & (after <= 0))
            if worse or (after <= 0).sum() > (before <= 0).sum():
                P[v] = old
                continue
            sign[star] = after
            moved_ever[v] = True
            moved += 1
        report["sweeps"] = sweep + 1
        now = int((sign <= 0).sum())
        if verbose:
            print(f"untangle sweep {sweep + 1}: {now} inverted or flat tets, {moved} vertices moved", flush=True)
        if now < best:
            best, stale = now, 0
        else:
            stale += 1
            rings = min(rings + 1, 2)  # stuck: let the neighbours move too
            if stale >= 4:
                break
    left = np.flatnonzero(sign < 0)
    report.update(inverted_after=int(left.size), moved_vertices=int(moved_ever.sum()),
                  remaining_tets=left[:20].tolist(), seconds=time.perf_counter() - t0)
    if left.size and verbose:
        print(f"untangle: {left.size} tets stay inverted (tet ids {first_ids(left)})", flush=True)
    return tet.with_points(P, check=False), report

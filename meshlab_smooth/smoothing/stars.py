"""Vectorized per-face and per-corner geometry shared by the smoothing targets.

A *corner* is a pair (face f, slot k): vertex ``i = F[f, k]`` with the edge
``a = F[f, k+1]``, ``b = F[f, k+2]`` opposite to it. Every target of
:mod:`meshlab_smooth.smoothing` is a sum over the corners of a vertex's star,
computed for all corners at once and summed per vertex with ``np.bincount``.
All quantities live in 3D, in the plane of each triangle, so a planar mesh is
the exact special case.
"""

from __future__ import annotations

import numpy as np


def corners(F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flattened (3m,) vertex ids ``(i, a, b)`` of every corner, corner ``3f + k``."""
    i = F.reshape(-1)
    a = np.roll(F, -1, axis=1).reshape(-1)
    b = np.roll(F, -2, axis=1).reshape(-1)
    return i, a, b


def accumulate(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Sum rows of ``values`` ((k,) or (k, d)) into ``n`` bins by ``index`` (k,)."""
    if values.ndim == 1:
        return np.bincount(index, weights=values, minlength=n)
    out = np.empty((n, values.shape[1]))
    for d in range(values.shape[1]):
        out[:, d] = np.bincount(index, weights=values[:, d], minlength=n)
    return out


def face_frames(V: np.ndarray, F: np.ndarray):
    """``(cross, twice_area, unit_normal)`` of every face; the normal is 0 for zero-area faces."""
    p0, p1, p2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    c = np.cross(p1 - p0, p2 - p0)
    ta = np.linalg.norm(c, axis=1)
    nrm = np.zeros_like(c)
    ok = ta > 0
    nrm[ok] = c[ok] / ta[ok, None]
    return c, ta, nrm


def circumcenters(V: np.ndarray, F: np.ndarray, cross: np.ndarray | None = None) -> np.ndarray:
    """(m, 3) circumcenters of the faces (in their planes); the centroid for zero-area faces."""
    p0 = V[F[:, 0]]
    u = V[F[:, 1]] - p0
    w = V[F[:, 2]] - p0
    c = np.cross(u, w) if cross is None else cross
    c2 = np.einsum("ij,ij->i", c, c)
    uu = np.einsum("ij,ij->i", u, u)
    ww = np.einsum("ij,ij->i", w, w)
    num = ww[:, None] * np.cross(c, u) + uu[:, None] * np.cross(w, c)
    out = (p0 + u + w) / 3.0 + np.zeros_like(p0)
    ok = c2 > 0
    out[ok] = p0[ok] + num[ok] / (2.0 * c2[ok, None])
    return out


def vertex_normals(V: np.ndarray, F: np.ndarray, cross: np.ndarray | None = None) -> np.ndarray:
    """(n, 3) area-weighted unit vertex normals (0 where undefined)."""
    if cross is None:
        cross = face_frames(V, F)[0]
    acc = accumulate(F.reshape(-1), np.repeat(cross, 3, axis=0), V.shape[0])
    ln = np.linalg.norm(acc, axis=1)
    ok = ln > 0
    acc[ok] /= ln[ok, None]
    acc[~ok] = 0.0
    return acc


def corner_counts(F: np.ndarray, n: int) -> np.ndarray:
    """(n,) number of faces around every vertex."""
    return np.bincount(F.reshape(-1), minlength=n)


def spoke_length_ratio(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(n,) longest / shortest edge incident to every vertex (inf if an edge has length 0, 1 if none)."""
    n = V.shape[0]
    i, a, _ = corners(F)
    L = np.linalg.norm(V[a] - V[i], axis=1)
    # every edge i-a appears as corner (i -> a) in one face and as (a -> i) in the other
    idx = np.concatenate([i, a])
    LL = np.concatenate([L, L])
    lmax = np.zeros(n)
    lmin = np.full(n, np.inf)
    np.maximum.at(lmax, idx, LL)
    np.minimum.at(lmin, idx, LL)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = lmax / lmin
    r[~np.isfinite(lmin)] = 1.0
    r[(lmin == 0) & (lmax > 0)] = np.inf
    return r

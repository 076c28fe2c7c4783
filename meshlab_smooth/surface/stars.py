"""Vectorized per-face and per-corner geometry shared by the smoothing targets.

A *corner* is a pair (face f, slot k): vertex ``i = F[f, k]`` with the edge
``a = F[f, k+1]``, ``b = F[f, k+2]`` opposite to it. Every target of
:mod:`meshlab_smooth.smoothing` is a sum over the corners of a vertex's star,
computed for all faces at once, one slot ``k`` at a time, and summed per vertex
with ``np.bincount``. All quantities live in 3D, in the plane of each triangle,
so a planar mesh is the exact special case.

The primitives below (:func:`cross3`, :func:`dot3`, :func:`norm3`) work on
column views of (k, 3) arrays: for millions of rows they are several times
faster than ``np.cross`` / ``np.linalg.norm`` and allocate less. Their scalar
numba twins (:func:`cross_nb`, :func:`edge_vectors_nb`, :func:`opposite_edge_nb`,
:func:`corner_frame_nb`) are shared by the per-vertex target kernels.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.surface.geometry import cross3, norm3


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


def scatter_add(out: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
    """``out[index] += values`` for (n,) or (n, d) ``out`` (repeated indices add up)."""
    n = out.shape[0]
    if out.ndim == 1:
        out += np.bincount(index, weights=values, minlength=n)
        return
    for d in range(out.shape[1]):
        out[:, d] += np.bincount(index, weights=values[:, d], minlength=n)


def mean_or_keep(V: np.ndarray, s: np.ndarray, w: np.ndarray, move: np.ndarray | None = None) -> np.ndarray:
    """Copy of ``V`` (n, 3) with rows ``s / w`` ((n, 3) sums over (n,) weights) where ``move`` (default ``w > 0``)."""
    out = V.copy()
    ok = w > 0 if move is None else move
    out[ok] = s[ok] / w[ok, None]
    return out


@kernel
def mean_or_stay_nb(V, v, sx, sy, sz, w):  # pragma: no cover - compiled
    """``(sx, sy, sz) / w``, or vertex ``v``'s position ``V[v]`` when the weight ``w`` is not positive
    (the per-vertex twin of :func:`mean_or_keep`)."""
    if w <= 0.0:
        return V[v, 0], V[v, 1], V[v, 2]
    return sx / w, sy / w, sz / w


@kernel
def cross_nb(ux, uy, uz, wx, wy, wz):  # pragma: no cover - compiled
    """Components of the cross product ``u x w``."""
    return uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx


@kernel
def edge_vectors_nb(V, o, a, b):  # pragma: no cover - compiled
    """Components of ``V[a] - V[o]`` and ``V[b] - V[o]``."""
    return (V[a, 0] - V[o, 0], V[a, 1] - V[o, 1], V[a, 2] - V[o, 2],
            V[b, 0] - V[o, 0], V[b, 1] - V[o, 1], V[b, 2] - V[o, 2])


@kernel
def opposite_edge_nb(F, f, v):  # pragma: no cover - compiled
    """The vertices ``(a, b)`` that follow ``v`` in face ``f`` (its corner ``(v; a, b)``)."""
    k = 0
    while F[f, k] != v:
        k += 1
    return F[f, (k + 1) % 3], F[f, (k + 2) % 3]


@kernel
def corner_frame_nb(V, v, a, b, nrm):  # pragma: no cover - compiled
    """Corner ``(v; a, b)``: ``u = a - v``, ``w = b - v``, the unit normal of the triangle
    (``nrm`` if it has zero area) and twice its area, as ``(ux, uy, uz, wx, wy, wz, nx, ny, nz, ta)``."""
    ux, uy, uz, wx, wy, wz = edge_vectors_nb(V, v, a, b)
    cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
    ta = math.sqrt(cx * cx + cy * cy + cz * cz)
    if ta > 0.0:
        return ux, uy, uz, wx, wy, wz, cx / ta, cy / ta, cz / ta, ta
    return ux, uy, uz, wx, wy, wz, nrm[0], nrm[1], nrm[2], ta


@kernel(parallel=True)
def _face_geometry_nb(V, F):  # pragma: no cover - compiled
    """Per face, in one pass: cross product (p1-p0) x (p2-p0), twice the area, unit normal
    (0 if degenerate), the squared edge lengths |p_{k+1} - p_k|^2 and the edge vectors
    ``E[k] = p_{k+1} - p_k``."""
    m = F.shape[0]
    cross = np.empty((m, 3))
    ta = np.empty(m)
    nrm = np.zeros((m, 3))
    sq = np.empty((m, 3))
    E = np.empty((3, m, 3))
    for f in prange(m):
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        ux, uy, uz = V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2]
        wx, wy, wz = V[c, 0] - V[a, 0], V[c, 1] - V[a, 1], V[c, 2] - V[a, 2]
        ex, ey, ez = V[c, 0] - V[b, 0], V[c, 1] - V[b, 1], V[c, 2] - V[b, 2]
        E[0, f, 0], E[0, f, 1], E[0, f, 2] = ux, uy, uz
        E[1, f, 0], E[1, f, 1], E[1, f, 2] = ex, ey, ez
        E[2, f, 0], E[2, f, 1], E[2, f, 2] = -wx, -wy, -wz
        cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
        cross[f, 0] = cx
        cross[f, 1] = cy
        cross[f, 2] = cz
        t = np.sqrt(cx * cx + cy * cy + cz * cz)
        ta[f] = t
        if t > 0.0:
            nrm[f, 0] = cx / t
            nrm[f, 1] = cy / t
            nrm[f, 2] = cz / t
        sq[f, 0] = ux * ux + uy * uy + uz * uz
        sq[f, 1] = ex * ex + ey * ey + ez * ez
        sq[f, 2] = wx * wx + wy * wy + wz * wz
    return cross, ta, nrm, sq, E


@kernel
def _vertex_normals_nb(F, cross, n):  # pragma: no cover - compiled
    """(n, 3) area-weighted unit vertex normals from the faces' cross products."""
    acc = np.zeros((n, 3))
    for f in range(F.shape[0]):
        for k in range(3):
            v = F[f, k]
            acc[v, 0] += cross[f, 0]
            acc[v, 1] += cross[f, 1]
            acc[v, 2] += cross[f, 2]
    for v in range(n):
        ln = np.sqrt(acc[v, 0] ** 2 + acc[v, 1] ** 2 + acc[v, 2] ** 2)
        if ln > 0.0:
            acc[v, 0] /= ln
            acc[v, 1] /= ln
            acc[v, 2] /= ln
    return acc


class FaceGeometry:
    """Per-face quantities of positions ``V`` and faces ``F``, computed once and shared.

    Attributes: ``cross`` ((p1-p0) x (p2-p0)), ``twice_area``, ``normal`` (unit, 0 for
    zero-area faces), ``ok`` (non-zero area), ``sq`` (squared edge lengths, ``sq[k]`` of the
    edge from corner k to corner k+1), ``E`` (the edge vectors, ``E[k]`` from corner k to
    corner k+1), ``n`` (vertex count); on first use ``P`` (the three corner position arrays).
    The per-face pass is one numba loop; the targets built on it are numpy expressions.
    """

    def __init__(self, V: np.ndarray, F: np.ndarray):
        self.V, self.F, self.n = V, F, V.shape[0]
        cross, ta, nrm, sq, E = _face_geometry_nb(np.ascontiguousarray(V, dtype=np.float64),
                                                  np.ascontiguousarray(F, dtype=np.int64))
        self.cross, self.twice_area, self.normal = cross, ta, nrm
        self.sq = [sq[:, 0], sq[:, 1], sq[:, 2]]
        self.E = [E[0], E[1], E[2]]
        self.ok = ta > 0
        self._P = None
        self._cc = None

    @property
    def P(self) -> list:
        if self._P is None:
            self._P = [self.V[self.F[:, k]] for k in range(3)]
        return self._P

    def corner(self, k: int):
        """Slot ``k``: vertex ids ``(i, a, b)``, edge vectors ``a - i``, ``b - i`` and ``b - a``."""
        F = self.F
        i, a, b = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        ai = self.E[k]
        bi = -self.E[(k + 2) % 3]
        ba = self.E[(k + 1) % 3]
        return i, a, b, ai, bi, ba

    @property
    def circumcenters(self) -> np.ndarray:
        """(m, 3) circumcenters in the faces' planes; the centroid for zero-area faces."""
        if self._cc is None:
            u, w, c = self.E[0], -self.E[2], self.cross
            c2 = self.twice_area ** 2
            num = self.sq[2][:, None] * cross3(c, u) + self.sq[0][:, None] * cross3(w, c)
            cc = (self.P[0] + self.P[1] + self.P[2]) / 3.0
            ok = self.ok
            cc[ok] = self.P[0][ok] + num[ok] / (2.0 * c2[ok, None])
            self._cc = cc
        return self._cc

    def plane_normals(self, i: np.ndarray, normals: np.ndarray | None = None) -> np.ndarray:
        """(m, 3) unit face normals; zero-area faces take ``normals[i]`` (vertex normals at slot ids ``i``)
        when ``normals`` is given, since their own normal is undefined."""
        deg = ~self.ok
        if normals is None or not deg.any():
            return self.normal
        nrm = self.normal.copy()
        nrm[deg] = normals[i[deg]]
        return nrm

    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals (0 where undefined)."""
        return _vertex_normals_nb(np.ascontiguousarray(self.F, dtype=np.int64), self.cross, self.n)

    def face_counts(self) -> np.ndarray:
        """(n,) number of faces around every vertex."""
        return np.bincount(self.F.reshape(-1), minlength=self.n)



def circumcenters(V: np.ndarray, F: np.ndarray, cross: np.ndarray | None = None) -> np.ndarray:
    """(m, 3) circumcenters of the faces (in their planes); the centroid for zero-area faces."""
    return FaceGeometry(V, F).circumcenters


def vertex_normals(V: np.ndarray, F: np.ndarray, cross: np.ndarray | None = None) -> np.ndarray:
    """(n, 3) area-weighted unit vertex normals (0 where undefined)."""
    return FaceGeometry(V, F).vertex_normals()



def spoke_length_ratio(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(n,) longest / shortest edge incident to every vertex (inf if an edge has length 0, 1 if none)."""
    n = V.shape[0]
    lmax = np.zeros(n)
    lmin = np.full(n, np.inf)
    for k in range(3):
        L = norm3(V[F[:, (k + 1) % 3]] - V[F[:, k]])
        for end in (F[:, k], F[:, (k + 1) % 3]):
            np.maximum.at(lmax, end, L)
            np.minimum.at(lmin, end, L)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = lmax / lmin
    r[~np.isfinite(lmin)] = 1.0
    r[(lmin == 0) & (lmax > 0)] = np.inf
    return r

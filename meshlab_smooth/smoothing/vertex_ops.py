"""Numba kernels for moving one vertex: star normal, projection, validity and quality of a trial position.

Used by the sequential schedule (:mod:`meshlab_smooth.smoothing.sequential`) and
the worst-element pass (:mod:`meshlab_smooth.smoothing.polish`), which move one
vertex at a time and flip around it immediately. The checks are those of the
vectorized schedule in :mod:`meshlab_smooth.smoothing.framework`:

* a trial position is *valid* if no face of the star becomes degenerate,
  inverts (its normal turns by more than 90 degrees), or turns further than
  ``max_normal_angle`` from its reference normal;
* its *quality* is the smallest sin(min angle) over the star faces;
* with ``max_distance`` > 0 every star face must be within that distance of
  the input surface at its sample points.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from meshlab_smooth.flips.surface_flip import lawson_nb
from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.features import FIXED, SLIDE
from meshlab_smooth.surface.geometry import largest_corner_move, move_breaks_face, sin_min_angle_nb
from meshlab_smooth.surface.projection import face_distance_nb, walk_to_curve_nb, walk_to_surface_nb
from meshlab_smooth.surface.stars import cross_nb, edge_vectors_nb
from meshlab_smooth.surface.topology import star_nb


@kernel
def star_normal_nb(v, V, F, star, count):  # pragma: no cover - compiled
    """Area-weighted unit normal of the star of ``v``."""
    sx = sy = sz = 0.0
    for t in range(count):
        f = star[t]
        ux, uy, uz, wx, wy, wz = edge_vectors_nb(V, F[f, 0], F[f, 1], F[f, 2])
        cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
        sx += cx
        sy += cy
        sz += cz
    ln = math.sqrt(sx * sx + sy * sy + sz * sz)
    if ln > 0.0:
        return sx / ln, sy / ln, sz / ln
    return 0.0, 0.0, 0.0


@kernel
def movable_star_nb(v, V, M, kind, star):  # pragma: no cover - compiled
    """Star of ``v`` in the mesh ``M`` into ``star`` if ``v`` may move: ``(count, is_open, normal)``,
    count 0 for a fixed vertex or one without faces."""
    if kind[v] == FIXED:
        return 0, False, (0.0, 0.0, 0.0)
    count, is_open = star_nb(v, M.F, M.N, M.vf, star)
    if count <= 0:
        return 0, False, (0.0, 0.0, 0.0)
    return count, is_open, star_normal_nb(v, V, M.F, star, count)


@kernel
def _corner(V, F, f, k, v, x0, x1, x2):  # pragma: no cover - compiled
    """Corner ``k`` of face ``f``, vertex ``v`` placed at ``x``."""
    u = F[f, k]
    if u == v:
        return x0, x1, x2
    return V[u, 0], V[u, 1], V[u, 2]


@kernel
def _face_with(V, F, f, v, x0, x1, x2):  # pragma: no cover - compiled
    """Cross product, longest edge squared and sin(min angle) of face ``f`` with vertex ``v`` at ``x``
    (no array: this runs for every face of every trial position)."""
    p0, p1, p2 = _corner(V, F, f, 0, v, x0, x1, x2)
    q0, q1, q2 = _corner(V, F, f, 1, v, x0, x1, x2)
    r0, r1, r2 = _corner(V, F, f, 2, v, x0, x1, x2)
    ux, uy, uz = q0 - p0, q1 - p1, q2 - p2
    wx, wy, wz = r0 - p0, r1 - p1, r2 - p2
    ex, ey, ez = r0 - q0, r1 - q1, r2 - q2
    cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
    l0 = math.sqrt(ux * ux + uy * uy + uz * uz)
    l1 = math.sqrt(ex * ex + ey * ey + ez * ez)
    l2 = math.sqrt(wx * wx + wy * wy + wz * wz)
    ta = math.sqrt(cx * cx + cy * cy + cz * cz)
    lmax = max(l0, l1, l2)
    return cx, cy, cz, lmax * lmax, sin_min_angle_nb(ta, l0, l1, l2)


@kernel
def star_quality_nb(v, x0, x1, x2, V, F, star, count):  # pragma: no cover - compiled
    """Smallest sin(min angle) over the star faces with ``v`` at ``x``."""
    q = 1.0
    for t in range(count):
        _, _, _, _, s = _face_with(V, F, star[t], v, x0, x1, x2)
        q = min(q, s)
    return q


@kernel
def star_valid_nb(v, x0, x1, x2, V, F, star, count, RN, cos_ref):  # pragma: no cover - compiled
    """True if moving ``v`` to ``x`` keeps every star face non-degenerate, uninverted and unfolded."""
    for t in range(count):
        f = star[t]
        cx, cy, cz, l2, _ = _face_with(V, F, f, v, x0, x1, x2)
        ox, oy, oz, _, _ = _face_with(V, F, f, v, V[v, 0], V[v, 1], V[v, 2])
        if move_breaks_face(cx, cy, cz, l2, ox, oy, oz, RN[f, 0], RN[f, 1], RN[f, 2], cos_ref):
            return False
    return True


@kernel
def chord_nb(v, V, prev, nxt):  # pragma: no cover - compiled
    """``V[nxt[v]] - V[prev[v]]`` (the curve tangent at a sliding vertex, unnormalised) and its length."""
    e0 = V[nxt[v], 0] - V[prev[v], 0]
    e1 = V[nxt[v], 1] - V[prev[v], 1]
    e2 = V[nxt[v], 2] - V[prev[v], 2]
    return e0, e1, e2, math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)


@kernel
def place_nb(v, x0, x1, x2, kind, project, I, feet, segs):  # pragma: no cover - compiled
    """Project trial position ``x`` of ``v``: onto its input curve (sliding) or the input surface
    ``I`` (:class:`~meshlab_smooth.surface.projection.InputArrays`).

    Returns ``(y0, y1, y2, foot, seg)``.
    """
    foot = feet[v]
    seg = segs[v]
    if kind[v] == SLIDE:
        y0, y1, y2, _, seg, _ = walk_to_curve_nb(x0, x1, x2, seg, I.V0, I.S, I.sptr, I.sidx, I.through,
                                                 8 * I.max_steps)
        return y0, y1, y2, foot, seg
    if project and foot >= 0:
        y0, y1, y2, _, foot, _ = walk_to_surface_nb(x0, x1, x2, foot, I.V0, I.F0, I.vptr, I.vidx, I.max_steps)
        return y0, y1, y2, foot, seg
    return x0, x1, x2, foot, seg


#: no certificates: empty arrays, built once
_NO_BOUNDS = np.empty(0)
_NO_FACES = np.empty((0, 3), np.int64)
_NO_CORNERS = np.empty((0, 3, 3))


class DistanceCertificates(NamedTuple):
    """Per-face distance certificates of the one-vertex kernels (:func:`_certified_bound`): face ``f``
    with vertices ``F[f]`` and corners at ``X[f]`` was within ``d[f]`` of the input. Empty arrays: none."""

    d: np.ndarray  #: (m,) distance bounds
    F: np.ndarray  #: (m, 3) the faces' vertices when certified
    X: np.ndarray  #: (m, 3, 3) their corners then

    @classmethod
    def none(cls) -> "DistanceCertificates":
        return cls(_NO_BOUNDS, _NO_FACES, _NO_CORNERS)

    @classmethod
    def from_bounds(cls, bounds: np.ndarray, V: np.ndarray, F: np.ndarray) -> "DistanceCertificates":
        """Certificates from ``bounds`` (m,), upper bounds of the faces' distances at positions ``V``."""
        return cls(np.array(bounds, dtype=np.float64), np.array(F, dtype=np.int64), V[F])

    def bounds(self, V: np.ndarray, F: np.ndarray, changed: float) -> np.ndarray:
        """(m,) upper bounds of the distances of faces ``F`` at positions ``V``: a certified face's bound
        plus its corners' largest move since; ``changed`` for a face whose vertices are not those certified
        (a flip's face, which passed the flips' own check at the limit)."""
        same = np.all(F == self.F, axis=1)
        return np.where(same, self.d + largest_corner_move(V[F], self.X), changed)


@kernel
def _certified_bound(f, F, v, x0, x1, x2, V, cert_d, cert_F, cert_X):  # pragma: no cover - compiled
    """Upper bound of face ``f``'s distance to the input with ``v`` at ``x``, from its certificate, or inf.

    ``cert_d[f]`` bounds the distance of the triangle with corners ``cert_X[f]`` (rows in the order of
    ``cert_F[f]``); the distance is 1-Lipschitz in the corners, so the face's bound now is that plus its
    corners' largest displacement since (the per-face form of
    :func:`~meshlab_smooth.surface.geometry.largest_corner_move`). A face whose vertices changed (a
    flip) has no certificate.
    """
    if cert_d.shape[0] == 0:
        return np.inf
    if F[f, 0] != cert_F[f, 0] or F[f, 1] != cert_F[f, 1] or F[f, 2] != cert_F[f, 2]:
        return np.inf
    move = 0.0
    for k in range(3):
        y0, y1, y2 = _corner(V, F, f, k, v, x0, x1, x2)
        d0, d1, d2 = y0 - cert_X[f, k, 0], y1 - cert_X[f, k, 1], y2 - cert_X[f, k, 2]
        move = max(move, d0 * d0 + d1 * d1 + d2 * d2)
    return cert_d[f] + math.sqrt(move)


@kernel
def certify_star_nb(v, V, F, star, count, bounds, cert_d, cert_F, cert_X):  # pragma: no cover - compiled
    """After ``v`` moved: the star faces' certificates become ``bounds[:count]`` at the current corners."""
    if cert_d.shape[0] == 0:
        return
    for t in range(count):
        f = star[t]
        cert_d[f] = bounds[t]
        for k in range(3):
            u = F[f, k]
            cert_F[f, k] = u
            cert_X[f, k, 0], cert_X[f, k, 1], cert_X[f, k, 2] = V[u, 0], V[u, 1], V[u, 2]


@kernel
def star_far_slot_nb(v, x0, x1, x2, foot, V, F, star, count, I, feet, max_distance, first, cert_d, cert_F,
                     cert_X, bounds):  # pragma: no cover - compiled
    """The slot in ``star`` of a face farther than ``max_distance`` from the input with ``v`` at ``x``
    over input face ``foot`` (:func:`meshlab_smooth.surface.projection.face_distance_nb`), or -1 if every
    face is within it (always -1 if ``max_distance`` <= 0). Slot ``first`` is checked first: the face that
    failed the last trial of a vertex usually fails the next one, and one check then decides.

    A face whose certificate (:func:`_certified_bound`; ``cert_d`` of size 0: none) is within the limit
    needs no check. When every face passes, ``bounds[t]`` is an upper bound of slot ``t``'s distance
    (what :func:`certify_star_nb` records once the move is made)."""
    if max_distance <= 0.0:
        return -1
    P = np.empty((3, 3))
    ff = np.empty(3, np.int64)
    for j in range(count):
        t = first if j == 0 else (0 if j == first else j)
        if t >= count:
            t = j
        f = star[t]
        b = _certified_bound(f, F, v, x0, x1, x2, V, cert_d, cert_F, cert_X)
        if b <= max_distance:
            bounds[t] = b
            continue
        for k in range(3):
            P[k, 0], P[k, 1], P[k, 2] = _corner(V, F, f, k, v, x0, x1, x2)
            ff[k] = foot if F[f, k] == v else feet[F[f, k]]
        # np.int64 corners: literal 0, 1, 2 would make numba compile another specialization
        d = face_distance_nb(P, np.int64(0), np.int64(1), np.int64(2), ff[0], ff[1], ff[2], I.V0, I.F0, I.vptr,
                             I.vidx, max_distance, I.max_steps, I.two_sided)
        if d > max_distance:
            return t
        bounds[t] = d
    return -1


@kernel
def flip_around_nb(star, count, V, P2, M, R, max_flips):  # pragma: no cover - compiled
    """makeDelaunay(v) (thesis Algorithm 2): Lawson's queue seeded with every edge of the star faces."""
    seeds = np.empty(3 * count, np.int64)
    for t in range(count):
        for k in range(3):
            seeds[3 * t + k] = 3 * star[t] + k
    return lawson_nb(V, P2, M, R, seeds, max_flips)

"""Per-face geometry of triangle meshes: edge vectors, lengths, areas, normals.

Free functions over a vertex array ``V`` (n, 3) float64 and a face array ``F``
(m, 3) int, fully vectorized. They are shared by :class:`SurfaceMesh` and the
triangle quality metrics (:mod:`meshlab_smooth.quality.triangle`) so both agree
on what a degenerate face is.

Reference: the metric conventions follow the Verdict library used by VTK /
ParaView (C. Stimpson, C. Ernst, P. Knupp, P. Pebay, D. Thompson, "The Verdict
Geometric Quality Library", Sandia report SAND2007-1751), which is what the
reference thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 2.3)
used to plot its quality distributions.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel, prange

#: A face is degenerate (zero area) when twice its area is at most this
#: fraction of its longest edge squared. For a needle this is a smallest angle
#: of about 1e-14 rad, i.e. below the rounding error of the cross product.
DEGENERATE_REL_TOL = 1e-14
#: A vertex move or a flip may not leave a triangle flatter than this (twice its area over
#: its longest edge squared, a smallest angle of about 1e-12 rad): a margin above
#: :data:`DEGENERATE_REL_TOL`, so that what the smoothers make is never refused as input.
NEAR_DEGENERATE_REL_TOL = 1e-12


def cross3(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Row-wise cross product of two (k, 3) arrays."""
    out = np.empty_like(u)
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    w0, w1, w2 = w[:, 0], w[:, 1], w[:, 2]
    np.subtract(u1 * w2, u2 * w1, out=out[:, 0])
    np.subtract(u2 * w0, u0 * w2, out=out[:, 1])
    np.subtract(u0 * w1, u1 * w0, out=out[:, 2])
    return out


def dot3(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Row-wise dot product of two (k, 3) arrays."""
    return u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1] + u[:, 2] * w[:, 2]


def norm3(u: np.ndarray) -> np.ndarray:
    """Row-wise Euclidean norm of a (k, 3) array."""
    return np.sqrt(dot3(u, u))


def largest_corner_move(now: np.ndarray, then: np.ndarray) -> np.ndarray:
    """(k,) largest displacement of each face's corners between two (k, 3, 3) corner arrays.

    A face's distance to a fixed surface is 1-Lipschitz in its corners: a face whose distance was
    at most ``d`` is now within ``d`` plus this (the distance bounds of the smoothers).
    """
    d = np.asarray(now, dtype=np.float64) - then
    return np.sqrt(np.max(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2], axis=1))


@kernel
def sin_min_angle_nb(ta, l0, l1, l2):  # pragma: no cover - compiled
    """sin of the smallest angle of a triangle with twice the area ``ta`` and edges ``l0, l1, l2``:
    2A / (L_mid L_max) (monotone in the angle, which is at most 60 degrees); 0 for a zero edge."""
    prod = l0 * l1 * l2
    return min(ta * min(l0, l1, l2) / prod if prod > 0.0 else 0.0, 1.0)


def sin_min_angle(P: np.ndarray, F: np.ndarray) -> np.ndarray:
    """:func:`sin_min_angle_nb` of every face ``F`` (m, 3) in positions ``P`` (n, 3), in parallel."""
    return _sin_min_angles_nb(np.ascontiguousarray(P, dtype=np.float64), np.ascontiguousarray(F, dtype=np.int64))


@kernel(parallel=True)
def _sin_min_angles_nb(P, F):  # pragma: no cover - compiled
    out = np.empty(F.shape[0])
    for f in prange(F.shape[0]):
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        e0x, e0y, e0z = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
        e1x, e1y, e1z = P[c, 0] - P[b, 0], P[c, 1] - P[b, 1], P[c, 2] - P[b, 2]
        e2x, e2y, e2z = P[a, 0] - P[c, 0], P[a, 1] - P[c, 1], P[a, 2] - P[c, 2]
        l0 = math.sqrt(e0x * e0x + e0y * e0y + e0z * e0z)
        l1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
        l2 = math.sqrt(e2x * e2x + e2y * e2y + e2z * e2z)
        # e0 x (-e2): twice the area
        wx, wy, wz = -e2x, -e2y, -e2z
        cx, cy, cz = e0y * wz - e0z * wy, e0z * wx - e0x * wz, e0x * wy - e0y * wx
        ta = math.sqrt(cx * cx + cy * cy + cz * cz)
        prod = l0 * l1 * l2
        s = ta * min(min(l0, l1), l2) / prod if prod > 0.0 else 0.0  # 2A / (L_mid L_max)
        out[f] = min(max(s, 0.0), 1.0)
    return out


@kernel
def move_breaks_face(cx, cy, cz, l2, ox, oy, oz, rx, ry, rz, cos_ref):  # pragma: no cover - compiled
    """True if a face whose corners moved is now unusable: its cross product ``c`` (twice the
    area times the normal) and longest edge squared ``l2`` make it nearly degenerate
    (:data:`NEAR_DEGENERATE_REL_TOL`), it turned by 90 degrees or more from its cross product
    ``o`` before the move (inverted), or its normal is more than ``acos(cos_ref)`` off the unit
    reference normal ``r`` (folded against the input)."""
    ta = math.sqrt(cx * cx + cy * cy + cz * cz)
    if ta <= NEAR_DEGENERATE_REL_TOL * l2:
        return True
    if cx * ox + cy * oy + cz * oz <= 0.0:
        return True
    return cx * rx + cy * ry + cz * rz < cos_ref * ta


def box_diagonal(lo, hi) -> float:
    """Length of the diagonal of the box from ``lo`` to ``hi`` (3,), without overflow
    (inf only if the length itself is beyond float range)."""
    ext = np.abs(np.asarray(hi, dtype=np.float64) - np.asarray(lo, dtype=np.float64))
    with np.errstate(over="ignore", invalid="ignore"):
        big = float(np.max(ext)) if ext.size else 0.0
        if not np.isfinite(big) or big == 0.0:
            return big
        return float(np.sqrt(np.sum((ext / big) ** 2)) * big)


@kernel
def _extent_nb(V):  # pragma: no cover - compiled
    """Bounding box corners and the largest absolute coordinate of ``V`` (n, d), in one pass."""
    d = V.shape[1]
    lo = V[0].copy()
    hi = V[0].copy()
    big = 0.0
    for i in range(V.shape[0]):
        for j in range(d):
            x = V[i, j]
            if x < lo[j]:
                lo[j] = x
            if x > hi[j]:
                hi[j] = x
            if abs(x) > big:
                big = abs(x)
    return lo, hi, big


def unit_scale(V: np.ndarray) -> float:
    """A power of two ``s`` that brings the bounding-box diagonal of ``V`` into [0.5, 1).

    Algorithms run on ``s * V`` so that their results do not depend on the units:
    multiplying by a power of two is exact (no rounding), so the result at any scale
    is the unit-scale result times the scale, and coordinates near 1e300 (whose
    products overflow) or 1e-300 (whose products underflow) work like any others.
    Returns 1.0 for fewer than two distinct points or non-finite coordinates.
    """
    V = np.asarray(V, dtype=np.float64)
    if V.shape[0] < 2 or V.ndim != 2:
        return 1.0
    lo, hi, big = _extent_nb(np.ascontiguousarray(V))
    diag = box_diagonal(lo, hi)
    if not np.isfinite(diag) or diag <= 0.0:
        return 1.0
    s = float(np.ldexp(1.0, -int(np.frexp(diag)[1])))
    if big * s > 1e150:  # a tiny mesh far from the origin: keep the coordinates representable
        s = float(np.ldexp(1.0, -int(np.frexp(big)[1])))
    return s


def as_points3(vertices) -> np.ndarray:
    """Return ``vertices`` as a float64 (n, 3) array; (n, 2) input gets z = 0.

    Parameters
    ----------
    vertices : array_like, shape (n, 2) or (n, 3)
        Vertex coordinates. No default.
    """
    V = np.asarray(vertices, dtype=np.float64)
    if V.ndim == 1 and V.size == 0:
        return np.zeros((0, 3))
    if V.ndim != 2 or V.shape[1] not in (2, 3):
        raise ValueError(f"vertices must have shape (n, 2) or (n, 3), got {V.shape}")
    if V.shape[1] == 2:
        V = np.hstack([V, np.zeros((V.shape[0], 1))])
    return V


def face_corners(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corner positions (p0, p1, p2), each (m, 3), of faces ``F`` in ``V``."""
    return V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]


def face_edge_vectors(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Edge vectors (m, 3, 3): ``E[:, i] = V[F[:, (i+1)%3]] - V[F[:, i]]``.

    Edge i goes from corner i to corner i+1, matching ``SurfaceMesh.face_edges``.
    """
    P = V[F]  # (m, 3, 3)
    return np.roll(P, -1, axis=1) - P


def face_edge_lengths(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Edge lengths (m, 3); column i is the edge from corner i to corner i+1."""
    return np.linalg.norm(face_edge_vectors(V, F), axis=2)


def face_corner_angles(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(m, 3) interior angle in radians at every corner ``F[:, k]`` (``atan2(|u x w|, u . w)`` of
    its two edges: accurate at angles near 0 and 180 degrees; 0 at a corner with a zero-length edge)."""
    E = face_edge_vectors(V, F)
    u = E  # corner k to corner k + 1
    w = -np.roll(E, 1, axis=1)  # corner k to corner k - 1
    return np.arctan2(np.linalg.norm(np.cross(u, w), axis=2), np.einsum("mkd,mkd->mk", u, w))


def face_cross(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unnormalized face normals (m, 3): (p1 - p0) x (p2 - p0), length = 2 * area."""
    p0, p1, p2 = face_corners(V, F)
    return np.cross(p1 - p0, p2 - p0)


def face_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Triangle areas (m,), from the cross product (exact for collinear corners)."""
    return 0.5 * np.linalg.norm(face_cross(V, F), axis=1)


def face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unit face normals (m, 3) by the right-hand rule; zero vector for a zero-area face."""
    c = face_cross(V, F)
    n = np.linalg.norm(c, axis=1)
    out = np.zeros_like(c)
    ok = n > 0
    out[ok] = c[ok] / n[ok, None]
    return out


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (n, 3); zero for unreferenced vertices
    or vertices whose face normals cancel."""
    c = face_cross(V, F)  # weight 2 * area already included
    acc = np.zeros((V.shape[0], 3))
    for k in range(3):  # loop over the 3 corners, not over faces
        for d in range(3):
            acc[:, d] += np.bincount(F[:, k], weights=c[:, d], minlength=V.shape[0])
    n = np.linalg.norm(acc, axis=1)
    ok = n > 0
    acc[ok] /= n[ok, None]
    acc[~ok] = 0.0
    return acc


def degenerate_face_mask(V: np.ndarray, F: np.ndarray, rel_tol: float = DEGENERATE_REL_TOL) -> np.ndarray:
    """Boolean (m,) mask of zero-area faces.

    Parameters
    ----------
    V, F : vertex (n, 3) and face (m, 3) arrays. No defaults.
    rel_tol : float, default :data:`DEGENERATE_REL_TOL` (1e-14)
        A face is degenerate when ``2 * area <= rel_tol * L_max**2``. Faces with
        a repeated vertex index or coincident corners are always degenerate.
    """
    twice_area = np.linalg.norm(face_cross(V, F), axis=1)
    lmax = face_edge_lengths(V, F).max(axis=1) if len(F) else np.zeros(0)
    return twice_area <= rel_tol * lmax * lmax

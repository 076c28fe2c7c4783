"""Angle-based smoothing target (Zhou and Shimada).

For every neighbour ``x_j`` of ``x_i``, the edge ``x_j x_i`` splits the angle of
the star polygon at ``x_j`` into ``alpha_1`` and ``alpha_2``; rotating ``x_i``
about ``x_j`` by ``(alpha_2 - alpha_1) / 2`` puts it on the bisector of that
angle. The target is the mean of these rotated points. It minimises, by a
heuristic, the torsion-spring energy ``E = K/2 sum theta_j^2`` of eq. 2.3
(thesis sec. 2.2.3, which did not implement it; we do). On a surface the
angles and the rotation are taken in the tangent plane of ``x_i`` (normal
``n_i``). Open stars (boundary vertices) have no polygon angles on the
boundary side: they get the Laplacian target.

Reference: T. Zhou, K. Shimada, "An angle-based approach to two-dimensional
mesh smoothing", Proc. 9th International Meshing Roundtable (2000) 373-384;
T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D and
3D", sec. 2.2.3.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.smoothing.laplace import laplacian_target_nb, laplacian_targets
from meshlab_smooth.surface.geometry import cross3, dot3
from meshlab_smooth.surface.stars import (
    accumulate,
    corners,
    cross_nb,
    mean_or_keep,
    opposite_edge_nb,
    vertex_normals,
)


def _tangent(u: np.ndarray, n: np.ndarray) -> np.ndarray:
    return u - dot3(u, n)[:, None] * n


def angle_based_targets(V: np.ndarray, F: np.ndarray, N: np.ndarray | None = None,
                        normals: np.ndarray | None = None, open_star: np.ndarray | None = None,
                        geom=None, **_) -> np.ndarray:
    """(n, 3) Zhou-Shimada target of every vertex.

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`).

    ``N`` is required.
    """
    if N is None:
        raise ValueError("angle_based_targets needs the face adjacency N")
    n = V.shape[0]
    if normals is None:
        normals = vertex_normals(V, F)
    i, a, b = corners(F)
    g = N.reshape(-1)
    if open_star is None:
        open_star = np.zeros(n, dtype=bool)
        open_star[i[g < 0]] = True
        open_star[a[g < 0]] = True
    ok = (g >= 0) & ~open_star[i]
    i, a, b, g = i[ok], a[ok], b[ok], g[ok]
    d = F[g].sum(axis=1) - i - a
    nn = normals[i]
    u = _tangent(V[i] - V[a], nn)
    w1 = _tangent(V[b] - V[a], nn)
    w2 = _tangent(V[d] - V[a], nn)
    t1 = np.arctan2(dot3(nn, cross3(u, w1)), dot3(u, w1))
    t2 = np.arctan2(dot3(nn, cross3(u, w2)), dot3(u, w2))
    beta = 0.5 * (t1 + t2)
    rot = V[a] + np.cos(beta)[:, None] * u + np.sin(beta)[:, None] * cross3(nn, u)
    s = accumulate(i, rot, n)
    k = np.bincount(i, minlength=n)
    return mean_or_keep(laplacian_targets(V, F, geom=geom), s, k, (k > 0) & ~open_star)


@kernel
def _signed_angle(ux, uy, uz, wx, wy, wz, nx, ny, nz):  # pragma: no cover - compiled
    cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
    return math.atan2(nx * cx + ny * cy + nz * cz, ux * wx + uy * wy + uz * wz)


@kernel
def _tangent_nb(V, p, o, nx, ny, nz):  # pragma: no cover - compiled
    """``V[p] - V[o]`` projected onto the plane of unit normal ``n``."""
    ux = V[p, 0] - V[o, 0]
    uy = V[p, 1] - V[o, 1]
    uz = V[p, 2] - V[o, 2]
    d = ux * nx + uy * ny + uz * nz
    return ux - d * nx, uy - d * ny, uz - d * nz


@kernel
def angle_based_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`angle_based_targets` over the counter-clockwise ``star`` of ``v``."""
    if is_open or count < 3:
        return laplacian_target_nb(v, V, F, star, count, is_open, nrm)
    nx, ny, nz = nrm[0], nrm[1], nrm[2]
    sx = sy = sz = 0.0
    prev_a, _ = opposite_edge_nb(F, star[count - 1], v)
    for t in range(count):
        a, b = opposite_edge_nb(F, star[t], v)
        d = prev_a  # third vertex of the face across spoke v-a
        prev_a = a
        # tangent-plane vectors at a
        ux, uy, uz = _tangent_nb(V, v, a, nx, ny, nz)
        w1x, w1y, w1z = _tangent_nb(V, b, a, nx, ny, nz)
        w2x, w2y, w2z = _tangent_nb(V, d, a, nx, ny, nz)
        beta = 0.5 * (_signed_angle(ux, uy, uz, w1x, w1y, w1z, nx, ny, nz)
                      + _signed_angle(ux, uy, uz, w2x, w2y, w2z, nx, ny, nz))
        cb = math.cos(beta)
        sb = math.sin(beta)
        qx, qy, qz = cross_nb(nx, ny, nz, ux, uy, uz)
        sx += V[a, 0] + cb * ux + sb * qx
        sy += V[a, 1] + cb * uy + sb * qy
        sz += V[a, 2] + cb * uz + sb * qz
    return sx / count, sy / count, sz / count

"""Aspect-ratio based smoothing target (thesis sec. 2.2.6, after Lo's aspect-ratio smoothing).

For every triangle ``T = (x_i, a, b)`` of the star, ``x_i`` is moved along the
circumcircle of ``T`` to the point farthest from the opposite edge ``ab``: the
apex ``c_T + R_T m_T`` of the isosceles triangle over ``ab`` (``c_T``, ``R_T``
the circumcenter and radius, ``m_T`` the unit in-plane normal of ``ab``
pointing to ``x_i``'s side). The target is the mean of these points. Only
vertices whose longest incident edge is more than ``ratio`` (1.5) times their
shortest incident edge move, as in the thesis; the others keep their place.

References: S. H. Lo, "A new mesh generation scheme for arbitrary planar
domains", IJNME 21 (1985) (aspect-ratio smoothing); T. Prasad, "A comparative
study of mesh smoothing methods with flipping in 2D and 3D", sec. 2.2.6 and
figure 2.9.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.smoothing.cvt import circumcenter_nb
from meshlab_smooth.surface.geometry import cross3, norm3
from meshlab_smooth.surface.stars import (
    FaceGeometry,
    corner_frame_nb,
    cross_nb,
    mean_or_keep,
    mean_or_stay_nb,
    opposite_edge_nb,
    scatter_add,
    spoke_length_ratio,
)

#: vertices move only when longest / shortest incident edge exceeds this (thesis sec. 2.2.6)
EDGE_RATIO = 1.5


def aspect_ratio_targets(V: np.ndarray, F: np.ndarray, normals: np.ndarray | None = None,
                         ratio: float = EDGE_RATIO, geom: FaceGeometry | None = None, **_) -> np.ndarray:
    """(n, 3) aspect-ratio target of every vertex (its own position where it should not move).

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`).

    ``ratio`` (float, default 1.5): move only vertices whose longest / shortest incident edge exceeds it.
    """
    g = FaceGeometry(V, F) if geom is None else geom
    C = g.circumcenters
    s = np.zeros((g.n, 3))
    for k in range(3):
        i, a, b, ai, bi, ba = g.corner(k)
        md = cross3(g.plane_normals(i, normals), ba)  # in-plane normal of the opposite edge, towards i
        ln = norm3(md)
        ok = ln > 0
        md[ok] /= ln[ok, None]
        R = norm3(g.P[(k + 1) % 3] - C)
        scatter_add(s, i, C + R[:, None] * md)
    cnt = g.face_counts()
    return mean_or_keep(V, s, cnt, (cnt > 0) & (spoke_length_ratio(V, F) > ratio))


@kernel
def aspect_ratio_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`aspect_ratio_targets` (with the default ratio 1.5)."""
    lmin = np.inf
    lmax = 0.0
    sx = sy = sz = 0.0
    for t in range(count):
        a, b = opposite_edge_nb(F, star[t], v)
        ux, uy, uz, wx, wy, wz, nx, ny, nz, _ = corner_frame_nb(V, v, a, b, nrm)
        for L in (math.sqrt(ux * ux + uy * uy + uz * uz), math.sqrt(wx * wx + wy * wy + wz * wz)):
            lmin = min(lmin, L)
            lmax = max(lmax, L)
        cx, cy, cz, _ = circumcenter_nb(V, v, a, b)
        # in-plane normal of the opposite edge, towards v
        mx, my, mz = cross_nb(nx, ny, nz, V[b, 0] - V[a, 0], V[b, 1] - V[a, 1], V[b, 2] - V[a, 2])
        ml = math.sqrt(mx * mx + my * my + mz * mz)
        if ml > 0.0:
            mx, my, mz = mx / ml, my / ml, mz / ml
        rx = V[a, 0] - cx
        ry = V[a, 1] - cy
        rz = V[a, 2] - cz
        R = math.sqrt(rx * rx + ry * ry + rz * rz)
        sx += cx + R * mx
        sy += cy + R * my
        sz += cz + R * mz
    # only vertices with a long/short spoke ratio over EDGE_RATIO move
    return mean_or_stay_nb(V, v, sx, sy, sz, 1.0 * count if lmax > EDGE_RATIO * lmin else 0.0)

"""Centroidal Voronoi tessellation and circumcenter-mean targets.

* ``cvt``: a Lloyd step of the centroidal Voronoi tessellation (Du, Faber & Gunzburger):
  the centroid of the vertex's circumcentric dual cell. Each star triangle (v, a, b)
  with circumcenter c contributes the two pieces (v, midpoint(v, a), c) and
  (v, c, midpoint(v, b)), weighted by their (unsigned) areas -- the same construction as
  the tetrahedral ``cvt`` of :mod:`meshlab_smooth.tet.improve.smoothing`, one dimension
  down. On a Delaunay star of acute triangles the pieces tile the Voronoi cell exactly.
* ``average_circumcenter``: the unweighted mean ``(1/k) sum_j c_j`` of the star's
  circumcenters, the variant the thesis's "average circumcenter" results (sec. 4.1-4.3,
  tables 4.1-4.4: good quality *and* grading) point to.

The thesis's eq. 2.4, circumcenters weighted by triangle area, is for an interior planar
vertex algebraically the ODT update (:mod:`meshlab_smooth.smoothing.odt`), so it is not a
method of its own here: ``odt`` is that point, ``cvt`` the true dual-cell centroid.

Circumcenters are taken in each triangle's own plane (3D formula), so on a curved
surface the targets are then moved into the tangent plane by the framework. A zero-area
triangle has no circumcenter: its centroid is used.

References: Q. Du, V. Faber, M. Gunzburger, "Centroidal Voronoi tessellations:
applications and algorithms", SIAM Review 41 (1999); T. Prasad, "A Comparative Study of
Mesh Smoothing Methods with Flipping in 2D and 3D", MS thesis, Rutgers University-Camden
(2018), sec. 2.2.4.
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.geometry import cross3, norm3
from meshlab_smooth.surface.stars import (
    FaceGeometry,
    cross_nb,
    edge_vectors_nb,
    mean_or_keep,
    mean_or_stay_nb,
    scatter_add,
)


def cvt_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None, **_) -> np.ndarray:
    """(n, 3) centroid of every vertex's circumcentric dual cell (one Lloyd step).

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`).
    """
    g = FaceGeometry(V, F) if geom is None else geom
    c = g.circumcenters
    s = np.zeros((g.n, 3))
    w = np.zeros(g.n)
    for k in range(3):
        i, a, b, ai, bi, _ = g.corner(k)
        p = g.P[k]
        to_c = c - p
        for half in (0.5 * ai, 0.5 * bi):  # pieces (v, midpoint, c)
            area = norm3(cross3(half, to_c))
            scatter_add(s, i, area[:, None] * (3.0 * p + half + to_c) / 3.0)
            scatter_add(w, i, area)
    return mean_or_keep(V, s, w)


def average_circumcenter_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None,
                                 **_) -> np.ndarray:
    """(n, 3) plain mean of the circumcenters of the star triangles.

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`).
    """
    g = FaceGeometry(V, F) if geom is None else geom
    s = np.zeros((g.n, 3))
    for k in range(3):
        scatter_add(s, F[:, k], g.circumcenters)
    return mean_or_keep(V, s, g.face_counts())


@kernel
def circumcenter_nb(V, a, b, c):  # pragma: no cover - compiled
    """Circumcenter of triangle ``(a, b, c)`` in its plane, twice its area (centroid if degenerate)."""
    ux, uy, uz, wx, wy, wz = edge_vectors_nb(V, a, b, c)
    cx, cy, cz = cross_nb(ux, uy, uz, wx, wy, wz)
    c2 = cx * cx + cy * cy + cz * cz
    if c2 == 0.0:
        return (V[a, 0] + V[b, 0] + V[c, 0]) / 3.0, (V[a, 1] + V[b, 1] + V[c, 1]) / 3.0, \
            (V[a, 2] + V[b, 2] + V[c, 2]) / 3.0, 0.0
    uu = ux * ux + uy * uy + uz * uz
    ww = wx * wx + wy * wy + wz * wz
    # |w|^2 (c x u) + |u|^2 (w x c)
    px, py, pz = cross_nb(cx, cy, cz, ux, uy, uz)
    qx, qy, qz = cross_nb(wx, wy, wz, cx, cy, cz)
    nx = ww * px + uu * qx
    ny = ww * py + uu * qy
    nz = ww * pz + uu * qz
    return V[a, 0] + nx / (2.0 * c2), V[a, 1] + ny / (2.0 * c2), V[a, 2] + nz / (2.0 * c2), np.sqrt(c2)


@kernel
def _dual_piece_nb(px, py, pz, hx, hy, hz, cx, cy, cz):  # pragma: no cover - compiled
    """Area and area-weighted centroid of the triangle (p, p + h, p + c)."""
    ax, ay, az = cross_nb(hx, hy, hz, cx, cy, cz)
    area = math.sqrt(ax * ax + ay * ay + az * az)
    return (area, area * (px + (hx + cx) / 3.0), area * (py + (hy + cy) / 3.0),
            area * (pz + (hz + cz) / 3.0))


@kernel
def cvt_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`cvt_targets`."""
    px, py, pz = V[v, 0], V[v, 1], V[v, 2]
    sx = sy = sz = w = 0.0
    for t in range(count):
        f = star[t]
        x, y, z, _ = circumcenter_nb(V, F[f, 0], F[f, 1], F[f, 2])
        for j in range(3):
            o = F[f, j]
            if o == v:
                continue
            area, mx, my, mz = _dual_piece_nb(px, py, pz, 0.5 * (V[o, 0] - px), 0.5 * (V[o, 1] - py),
                                              0.5 * (V[o, 2] - pz), x - px, y - py, z - pz)
            sx += mx
            sy += my
            sz += mz
            w += area
    return mean_or_stay_nb(V, v, sx, sy, sz, w)


@kernel
def average_circumcenter_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`average_circumcenter_targets`."""
    sx = sy = sz = 0.0
    for t in range(count):
        f = star[t]
        x, y, z, _ = circumcenter_nb(V, F[f, 0], F[f, 1], F[f, 2])
        sx += x
        sy += y
        sz += z
    return mean_or_stay_nb(V, v, sx, sy, sz, 1.0 * count)

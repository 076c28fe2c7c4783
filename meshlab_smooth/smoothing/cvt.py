"""Centroidal Voronoi tessellation targets: weighted and plain means of circumcenters.

* ``cvt`` (thesis eq. 2.4): ``x* = sum_j |T_j| c_j / |Omega_i|``, the
  area-weighted centroid of the circumcenters ``c_j`` of the star triangles, a
  one-step approximation of Lloyd's iteration (the circumcenters are the
  corners of the vertex's Voronoi cell in a Delaunay mesh). For uniform density
  it is algebraically the ODT target of an interior planar vertex (see
  :mod:`meshlab_smooth.smoothing.odt`), so the two share their fixed points.
* ``average_circumcenter``: the unweighted mean ``(1/k) sum_j c_j``, the
  variant the thesis's "average circumcenter" results (sec. 4.1-4.3, tables
  4.1-4.4: good quality *and* grading) point to; it is not the ODT/CVT point.

Circumcenters are taken in each triangle's own plane (3D formula), so on a
curved surface both targets are then moved into the tangent plane by the
framework. A zero-area triangle has no circumcenter: its centroid is used.

References: Q. Du, V. Faber, M. Gunzburger, "Centroidal Voronoi tessellations:
applications and algorithms", SIAM Review 41 (1999); Shinde, "A comparative
study of mesh smoothing methods with flipping in 2D and 3D", sec. 2.2.4.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.stars import (
    FaceGeometry,
    cross_nb,
    edge_vectors_nb,
    mean_or_keep,
    scatter_add,
)


def cvt_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None, **_) -> np.ndarray:
    """(n, 3) area-weighted centroid of the star's circumcenters (eq. 2.4).

    Parameters
    ----------
    V : (n, 3) float array
        Current positions.
    F : (m, 3) int array
        Current faces.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of ``V, F``.
    """
    g = FaceGeometry(V, F) if geom is None else geom
    wc = g.circumcenters * g.twice_area[:, None]
    s = np.zeros((g.n, 3))
    w = np.zeros(g.n)
    for k in range(3):
        scatter_add(s, F[:, k], wc)
        scatter_add(w, F[:, k], g.twice_area)
    return mean_or_keep(V, s, w)


def average_circumcenter_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None,
                                 **_) -> np.ndarray:
    """(n, 3) plain mean of the circumcenters of the star triangles.

    Parameters
    ----------
    V : (n, 3) float array
        Current positions.
    F : (m, 3) int array
        Current faces.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of ``V, F``.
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
def cvt_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`cvt_targets`."""
    sx = 0.0
    sy = 0.0
    sz = 0.0
    w = 0.0
    for t in range(count):
        f = star[t]
        x, y, z, ta = circumcenter_nb(V, F[f, 0], F[f, 1], F[f, 2])
        sx += ta * x
        sy += ta * y
        sz += ta * z
        w += ta
    if w <= 0.0:
        return V[v, 0], V[v, 1], V[v, 2]
    return sx / w, sy / w, sz / w


@kernel
def average_circumcenter_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`average_circumcenter_targets`."""
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for t in range(count):
        f = star[t]
        x, y, z, _ = circumcenter_nb(V, F[f, 0], F[f, 1], F[f, 2])
        sx += x
        sy += y
        sz += z
    if count == 0:
        return V[v, 0], V[v, 1], V[v, 2]
    return sx / count, sy / count, sz / count

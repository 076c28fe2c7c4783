"""Optimal Delaunay Triangulation (ODT) smoothing target (Chen and Xu; thesis eq. 2.5).

For the function ``f(x) = |x|^2`` (uniform meshes), the vertex position that
minimises the linear interpolation error over its star is

    x* = -1 / (2 |Omega_i|) * sum_{T_j in Omega_i} grad|T_j|(x_i) * sum_{x_k in T_j, k != i} |x_k|^2

where ``|Omega_i|`` is the star area and ``grad|T_j|`` the gradient of the
area of ``T_j`` with respect to ``x_i`` (half the opposite edge length times the
unit in-plane normal of that edge, pointing towards ``x_i``). Because the
gradients of a closed star sum to zero, the origin can be put at ``x_i``
(``|x_k|^2 -> |x_k - x_i|^2``), which we do for accuracy; each triangle uses its
own plane, so on a curved surface the target is the ODT target of the star
unfolded triangle by triangle and is then taken into the tangent plane by the
framework.

Relation to eq. 2.4: for an interior vertex of a planar mesh this target is
*algebraically identical* to the area-weighted centroid of circumcenters
``sum |T_j| c_j / |Omega_i|`` (eq. 2.4, :func:`weighted_circumcenter_targets`):
per triangle ``(x_i = 0, a, b)``, ``-1/2 grad|T| (|a|^2 + |b|^2) = |T| c_T +
(phi(b) - phi(a)) / 4`` with ``phi(x) = |x|^2 J x`` (``J`` the rotation by 90
degrees), and the ``phi`` terms cancel around a closed star. So for uniform
density ODT and eq. 2.4 have the same fixed points (and the same iterates); they
differ only on curved stars (per-triangle planes) and on open stars, where ODT's
formula is not defined and this module uses eq. 2.4. (The true CVT point, the
centroid of the dual cell, is :mod:`meshlab_smooth.smoothing.cvt`.)
``tests/test_smoothing_methods.py`` checks the identity.

References: L. Chen, J. Xu, "Optimal Delaunay triangulations", J. Comput.
Math. 22 (2004); L. Chen, M. Holst, "Efficient mesh optimization schemes based
on Optimal Delaunay Triangulations", CMAME 200 (2011); T. Prasad, "A comparative
study of mesh smoothing methods with flipping in 2D and 3D", sec. 2.2.5.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.smoothing.cvt import circumcenter_nb
from meshlab_smooth.surface.stars import (
    FaceGeometry,
    corner_frame_nb,
    cross_nb,
    mean_or_keep,
    mean_or_stay_nb,
    opposite_edge_nb,
    scatter_add,
)
from meshlab_smooth.surface.topology import vertex_stars_csr


def weighted_circumcenter_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None,
                                  **_) -> np.ndarray:
    """(n, 3) area-weighted mean of the star's circumcenters (thesis eq. 2.4).

    ODT's target on open stars. Parameters: those of every target function
    (:data:`meshlab_smooth.smoothing.methods.TARGETS`).
    """
    g = FaceGeometry(V, F) if geom is None else geom
    wc = g.circumcenters * g.twice_area[:, None]
    s = np.zeros((g.n, 3))
    w = np.zeros(g.n)
    for k in range(3):
        scatter_add(s, F[:, k], wc)
        scatter_add(w, F[:, k], g.twice_area)
    return mean_or_keep(V, s, w)


@kernel
def weighted_circumcenter_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`weighted_circumcenter_targets`."""
    sx = sy = sz = w = 0.0
    for t in range(count):
        f = star[t]
        x, y, z, ta = circumcenter_nb(V, F[f, 0], F[f, 1], F[f, 2])
        sx += ta * x
        sy += ta * y
        sz += ta * z
        w += ta
    return mean_or_stay_nb(V, v, sx, sy, sz, w)


def odt_targets(V: np.ndarray, F: np.ndarray, open_star: np.ndarray | None = None,
                normals: np.ndarray | None = None, geom: FaceGeometry | None = None, **_) -> np.ndarray:
    """(n, 3) ODT target of every vertex (eq. 2.5; eq. 2.4 for open stars): :func:`odt_target_nb`
    of every vertex, in parallel.

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`);
    ``normals`` (vertex normals) stand in for the normals of zero-area faces.
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    n = V.shape[0]
    sptr, sidx = vertex_stars_csr(F, n)
    is_open = np.zeros(n, dtype=bool) if open_star is None else np.asarray(open_star, dtype=bool)
    nrm = np.zeros((n, 3)) if normals is None else np.ascontiguousarray(normals, dtype=np.float64)
    return _odt_targets_nb(V, F, sptr, sidx, is_open, nrm)


@kernel(parallel=True)
def _odt_targets_nb(V, F, sptr, sidx, is_open, nrm):  # pragma: no cover - compiled
    out = np.empty_like(V)
    for v in prange(V.shape[0]):
        lo, hi = sptr[v], sptr[v + 1]
        x, y, z = odt_target_nb(v, V, F, sidx[lo:hi], hi - lo, is_open[v], (nrm[v, 0], nrm[v, 1], nrm[v, 2]))
        out[v, 0] = x
        out[v, 1] = y
        out[v, 2] = z
    return out


@kernel
def odt_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`odt_targets` over the ordered ``star`` faces of ``v``."""
    if is_open:
        return weighted_circumcenter_target_nb(v, V, F, star, count, is_open, nrm)
    sx = sy = sz = 0.0
    area = 0.0
    for t in range(count):
        a, b = opposite_edge_nb(F, star[t], v)
        ux, uy, uz, wx, wy, wz, nx, ny, nz, ta = corner_frame_nb(V, v, a, b, nrm)
        # grad |T| = 1/2 n x (b - a)
        gx, gy, gz = cross_nb(nx, ny, nz, wx - ux, wy - uy, wz - uz)
        wgt = ux * ux + uy * uy + uz * uz + wx * wx + wy * wy + wz * wz
        sx += 0.5 * gx * wgt
        sy += 0.5 * gy * wgt
        sz += 0.5 * gz * wgt
        area += 0.5 * ta
    if area <= 0.0:
        return V[v, 0], V[v, 1], V[v, 2]
    return V[v, 0] - sx / (2.0 * area), V[v, 1] - sy / (2.0 * area), V[v, 2] - sz / (2.0 * area)

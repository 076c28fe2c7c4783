"""Laplacian smoothing target: the centroid of the one-ring (thesis eq. 2.1).

``x* = (1/k) sum_j x_j`` over the ``k`` neighbours of ``x_i``: the minimiser of
the spring energy ``E = K/2 sum_j |x_j - x|^2`` (eq. 2.2). *Smart* Laplacian
smoothing uses the same target but moves a vertex only when the worst quality
of its star does not get worse (Freitag's "smart" rule, thesis sec. 2.2.2);
that rule lives in the framework (:mod:`meshlab_smooth.smoothing.framework`),
which applies it to the method ``"smart_laplacian"`` with and without flips.

Reference: T. Prasad, "A comparative study of mesh smoothing methods with
flipping in 2D and 3D", sec. 2.2.1-2.2.2; L. A. Freitag, "On combining
Laplacian and optimization-based mesh smoothing techniques", AMD 220, 1997.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.stars import FaceGeometry, mean_or_keep, mean_or_stay_nb, scatter_add


def laplacian_targets(V: np.ndarray, F: np.ndarray, geom: FaceGeometry | None = None, **_) -> np.ndarray:
    """(n, 3) neighbour centroid of every vertex (its own position if it has no face).

    Parameters: those of every target function (:data:`meshlab_smooth.smoothing.methods.TARGETS`).

    Every corner ``(i; a, b)`` adds ``a + b``; an interior vertex has as many
    faces as neighbours and meets each neighbour in two faces, so the sum over
    its corners divided by twice its face count is exactly the neighbour mean.
    For a boundary vertex this weighs its two boundary neighbours half."""
    g = FaceGeometry(V, F) if geom is None else geom
    s = np.zeros((g.n, 3))
    for k in range(3):
        scatter_add(s, F[:, k], g.P[(k + 1) % 3] + g.P[(k + 2) % 3])
    return mean_or_keep(V, s, 2.0 * g.face_counts())


@kernel
def laplacian_target_nb(v, V, F, star, count, is_open, nrm):  # pragma: no cover - compiled
    """Per-vertex :func:`laplacian_targets` over the ordered ``star`` faces of ``v``."""
    sx = sy = sz = 0.0
    for t in range(count):
        f = star[t]
        for k in range(3):
            u = F[f, k]
            if u != v:
                sx += V[u, 0]
                sy += V[u, 1]
                sz += V[u, 2]
    return mean_or_stay_nb(V, v, sx, sy, sz, 2.0 * count)

"""The surface's local orientation, and the faces folded against it.

A *fold* is a triangle whose normal points against the surface around it: a
vertex pushed past its neighbours (noisy scans, jittered or badly smoothed
meshes) turns some of its triangles over, and they overlap their neighbours.
The face's own normal cannot tell, so the orientation comes from the patch
around it: the sum of the area vectors (cross products) of a disk of faces is
the vector area of the disk's boundary loop, whatever the tangling inside, so
a patch wider than the fold points the way the surface does
(:func:`local_orientation`). A face is folded where that patch is coherent (its
area vectors mostly agree) and the face's own area vector points against it
(:func:`folded_faces`). Where the patch is not coherent (a patch that wraps
around a small closed part, both sides of a thin plate, a cone point) the
orientation is unknown and no face is called folded.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.surface.geometry import cross3, dot3, norm3, unit_scale

#: rings of faces around a face that make its patch: wide enough for a fold of a few triangles;
#: where that patch is not coherent (a wider tangle), twice and four times as many are tried
ORIENTATION_RINGS = 2
#: a patch is coherent if the length of its summed area vectors is at least this share of its area
COHERENT_SHARE = 0.5
#: the widest patch tried is this many times ``rings`` wide
WIDEST_PATCH = 4


def _spread(F: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """(m, d) sum of ``values`` (m, d) over the faces sharing a vertex with every face, one more
    ring (a face sharing more corners counts more often: a smooth kernel, cheap with ``bincount``)."""
    idx = F.reshape(-1)
    s = np.empty((n, values.shape[1]))
    for d in range(values.shape[1]):
        s[:, d] = np.bincount(idx, weights=np.repeat(values[:, d], 3), minlength=n)
    return s[F[:, 0]] + s[F[:, 1]] + s[F[:, 2]]


def local_orientation(V: np.ndarray, F: np.ndarray, rings: int = ORIENTATION_RINGS):
    """Unit orientation of the surface around every face and whether it is known.

    Parameters
    ----------
    V, F : positions (n, 3) and faces (m, 3).
    rings : int, default ORIENTATION_RINGS (2)
        Vertex rings of faces summed around each face; where that patch is not coherent, up
        to ``WIDEST_PATCH`` x as many.

    Returns
    -------
    orientation : (m, 3) array
        Unit summed area vector of the narrowest coherent patch around each face (of the widest
        where none is; zero where it vanishes).
    known : (m,) bool array
        Some patch is coherent: ``|sum of area vectors| >= COHERENT_SHARE * sum of areas``.
    """
    V = np.asarray(V, dtype=np.float64)
    V = V * unit_scale(V)  # exact: no overflow near 1e300, no underflow near 1e-300
    F = np.asarray(F, dtype=np.int64)
    n, m = V.shape[0], F.shape[0]
    orientation = np.zeros((m, 3))
    known = np.zeros(m, dtype=bool)
    if m == 0:
        return orientation, known
    C = cross3(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    S = np.c_[C, norm3(C)]
    done = 0
    width = max(int(rings), 1)
    while True:
        for _ in range(width - done):
            S = _spread(F, S, n)
        done = width
        length = norm3(S[:, :3])
        coherent = ~known & (length > 0) & (length >= COHERENT_SHARE * S[:, 3])
        last = width >= WIDEST_PATCH * max(int(rings), 1)
        take = coherent | (~known & (length > 0)) if last else coherent
        orientation[take] = S[take, :3] / length[take, None]
        known |= coherent
        if last or known.all():
            return orientation, known
        width *= 2


def folded_faces(V: np.ndarray, F: np.ndarray, orientation=None) -> np.ndarray:
    """(m,) bool: faces whose area vector points against the known local orientation.

    Parameters
    ----------
    V, F : positions (n, 3) and faces (m, 3).
    orientation : (orientation, known) or None, default None
        A :func:`local_orientation` result to measure against (e.g. the input's, for a
        mesh whose vertices moved); None computes it from ``V, F``.
    """
    V = np.asarray(V, dtype=np.float64)
    V = V * unit_scale(V)
    F = np.asarray(F, dtype=np.int64)
    O, known = local_orientation(V, F) if orientation is None else orientation
    C = cross3(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return known & (dot3(C, O) < 0.0)

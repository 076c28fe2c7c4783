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

import math

import numpy as np

from meshlab_smooth.surface.geometry import cross3, dot3, norm3, unit_scale

#: rings of faces around a face that make its patch: wide enough for a fold of a few triangles;
#: where that patch is not coherent (a wider tangle), twice and four times as many are tried
ORIENTATION_RINGS = 2
#: a patch is coherent if the length of its summed area vectors is at least this share of its area
COHERENT_SHARE = 0.5
#: the widest patch tried is this many times ``rings`` wide
WIDEST_PATCH = 4
#: degrees; a fold turns back on a neighbour by more than this at its rim (a crease does not)
DOUBLED_BACK_ANGLE = 150.0
#: degrees; a face this far from the local orientation is turned over, crease or not, if its
#: group turns by more than FOLD_TURN_ANGLE somewhere (a fold overlaps a neighbour; a CAD floor
#: between 90-degree walls whose patch the far side of a thin part outweighs does not)
REVERSED_ANGLE = 135.0
FOLD_TURN_ANGLE = 100.0
#: faces against the orientation within this many vertex rings of a fold are part of it
FOLD_RINGS = 2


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


def _doubled_back(C: np.ndarray, F: np.ndarray, candidate: np.ndarray, reversed_: np.ndarray) -> np.ndarray:
    """(m,) bool: the ``candidate`` faces in an edge-connected group of candidates of which one
    doubles back on an edge neighbour (normals more than ``DOUBLED_BACK_ANGLE`` apart) or is
    ``reversed_`` and turns from an edge neighbour by more than ``FOLD_TURN_ANGLE`` somewhere in
    the group or at its rim."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = F.shape[0]
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(m), 3)
    key = E[:, 0].astype(np.int64) * (int(F.max()) + 1) + E[:, 1]
    order = np.argsort(key, kind="stable")
    k = key[order]
    same = np.flatnonzero(k[1:] == k[:-1])
    a, b = owner[order[same]], owner[order[same + 1]]
    L = norm3(C)
    L[L == 0] = 1.0
    cosd = dot3(C[a], C[b]) / (L[a] * L[b])
    seed = np.zeros(m, dtype=bool)
    back = cosd < math.cos(math.radians(DOUBLED_BACK_ANGLE))
    seed[a[back & candidate[a]]] = True
    seed[b[back & candidate[b]]] = True
    turn = np.zeros(m, dtype=bool)
    sharp = cosd < math.cos(math.radians(FOLD_TURN_ANGLE))
    turn[a[sharp]] = True
    turn[b[sharp]] = True
    both = candidate[a] & candidate[b]
    g = coo_matrix((np.ones(int(both.sum())), (a[both], b[both])), shape=(m, m))
    _, lab = connected_components(g, directed=False)
    groups = lab.max() + 1
    turns = np.bincount(lab, weights=turn & candidate, minlength=groups) > 0
    seed |= candidate & reversed_ & turns[lab]
    has_seed = np.bincount(lab, weights=seed, minlength=groups) > 0
    out = candidate & has_seed[lab]
    # faces against the orientation that touch a fold (two vertex rings) belong to it: a fold
    # tilts its neighbours over with it
    for _ in range(FOLD_RINGS):
        near = np.zeros(int(F.max()) + 1, dtype=bool)
        near[F[out].reshape(-1)] = True
        grown = out | (candidate & near[F].any(axis=1))
        if np.array_equal(grown, out):
            break
        out = grown
    return out


def _against(V: np.ndarray, F: np.ndarray, orientation):
    """Cross products (m, 3), their dot products with the orientation (m,) and the faces against
    a known orientation (m,) bool, at unit scale."""
    V = np.asarray(V, dtype=np.float64)
    V = V * unit_scale(V)
    F = np.asarray(F, dtype=np.int64)
    O, known = local_orientation(V, F) if orientation is None else orientation
    C = cross3(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    d = dot3(C, O)
    return C, d, known & (d < 0.0)


def against_orientation(V: np.ndarray, F: np.ndarray, orientation=None) -> np.ndarray:
    """(m,) bool: faces whose area vector points against the known local orientation at all
    (folds, and faces beside sharp creases that lean the other way): their normals are not
    trusted for feature curves.

    Parameters: as :func:`folded_faces`.
    """
    return _against(V, F, orientation)[2]


def folded_faces(V: np.ndarray, F: np.ndarray, orientation=None) -> np.ndarray:
    """(m,) bool: faces whose area vector points against the known local orientation, in groups
    that double back on the surface around them.

    Next to a sharp crease the patch around a face leans towards the other side, and a face on
    the steep side may point a little against it without any fold; a fold overlaps its
    neighbours, so at its rim it turns back by more than ``DOUBLED_BACK_ANGLE`` (150 deg), or it
    is turned over by more than ``REVERSED_ANGLE`` (135 deg): only groups of faces against the
    orientation with such a face are folds.

    Parameters
    ----------
    V, F : positions (n, 3) and faces (m, 3).
    orientation : (orientation, known) or None, default None
        A :func:`local_orientation` result to measure against (e.g. the input's, for a
        mesh whose vertices moved); None computes it from ``V, F``.
    """
    C, d, against = _against(V, F, orientation)
    if not against.any():
        return against
    F = np.asarray(F, dtype=np.int64)
    return _doubled_back(C, F, against, d < math.cos(math.radians(REVERSED_ANGLE)) * norm3(C))

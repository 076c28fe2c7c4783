"""Mutable face adjacency of a manifold triangle mesh, for numba kernels that flip edges.

The state of a mesh under flips is four arrays, all updated in place by
:func:`meshlab_smooth.flips.surface_flip.flip_edge_nb`:

* ``F`` (m, 3) int64 faces; half-edge ``(f, i)`` goes from ``F[f, i]`` to
  ``F[f, (i + 1) % 3]`` (the convention of :class:`~meshlab_smooth.mesh.SurfaceMesh`),
* ``N`` (m, 3) int64 face across half-edge ``(f, i)``, -1 on the boundary,
* ``vf`` (n,) int64 one face incident to every vertex (-1 if unreferenced),
* ``locked`` (m, 3) bool: half-edge ``(f, i)`` lies on an edge that must never
  be flipped (feature edges; boundary edges have ``N == -1`` anyway).

This plays the role of the half-edge structure of the reference thesis
(Shinde, "A comparative study of mesh smoothing methods with flipping in 2D
and 3D", sec. 3.2.1): the twin of a half-edge is found through ``N``, and the
star of a vertex is walked face to face.
"""

from __future__ import annotations

import numba
import numpy as np

from meshlab_smooth.errors import MeshInputError


def build_adjacency(surface, name: str = "mesh") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, N, vf)`` writable copies for the flip kernels.

    Parameters
    ----------
    surface : SurfaceMesh
        A manifold, consistently oriented mesh (else :class:`MeshInputError`).
    name : str, default "mesh"
        How the mesh is called in error messages.
    """
    if not surface.is_manifold:
        surface.validate(require_manifold=True, name=name)
    if not surface.is_consistently_oriented:
        raise MeshInputError(
            f"{name}: faces are not consistently oriented (some edge is used twice in the same "
            "direction); orient the mesh first (e.g. pymeshlab meshing_re_orient_faces_coherently)"
        )
    F = np.array(surface.faces, dtype=np.int64, copy=True)
    N = np.array(surface.face_neighbors, dtype=np.int64, copy=True)
    vf = np.full(surface.n_vertices, -1, dtype=np.int64)
    vf[F.reshape(-1)] = np.repeat(np.arange(F.shape[0], dtype=np.int64), 3)
    return F, N, vf


@numba.njit(cache=True)
def local_index(F, f, v):  # pragma: no cover - compiled
    """Position (0, 1, 2) of vertex ``v`` in face ``f``, or -1."""
    if F[f, 0] == v:
        return 0
    if F[f, 1] == v:
        return 1
    if F[f, 2] == v:
        return 2
    return -1


@numba.njit(cache=True)
def star_nb(v, F, N, vf, out):  # pragma: no cover - compiled
    """Faces around vertex ``v`` in counter-clockwise order, written to ``out``.

    Returns ``(count, is_open)``. In a face ``(v, a, b)`` (rotated so ``v`` is
    first) the next face shares the spoke ``v-b``. For a vertex on the boundary
    (``is_open``) the list starts at the face after the boundary edge, so the
    spokes ``a`` of consecutive faces run from one boundary neighbour to the
    other. ``count`` is -1 if ``out`` is too short (a vertex of huge valence).
    """
    f0 = vf[v]
    if f0 < 0:
        return 0, False
    # rewind clockwise to the boundary (if any)
    f = f0
    is_open = False
    guard = 0
    while True:
        k = local_index(F, f, v)
        g = N[f, k]  # across spoke v-a: the previous face
        if g < 0:
            is_open = True
            break
        if g == f0:
            break
        f = g
        guard += 1
        if guard > out.shape[0]:
            return -1, False
    start = f if is_open else f0
    count = 0
    f = start
    while True:
        if count >= out.shape[0]:
            return -1, is_open
        out[count] = f
        count += 1
        k = local_index(F, f, v)
        g = N[f, (k + 2) % 3]  # across spoke b-v: the next face
        if g < 0 or g == start:
            break
        f = g
    return count, is_open


@numba.njit(cache=True)
def has_edge_nb(a, b, F, N, vf, buf):  # pragma: no cover - compiled
    """True if vertices ``a`` and ``b`` are joined by an edge (``buf``: scratch int64 array)."""
    count, _ = star_nb(a, F, N, vf, buf)
    if count < 0:
        return True  # cannot tell: say yes, so that no flip creates a duplicate edge
    for t in range(count):
        f = buf[t]
        if F[f, 0] == b or F[f, 1] == b or F[f, 2] == b:
            return True
    return False


def vertex_stars_csr(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``(indptr, faces)`` of the (unordered) faces around every vertex, from face array ``F``.

    Parameters
    ----------
    F : (m, 3) int array
        Faces.
    n : int
        Number of vertices.
    """
    corner_v = F.reshape(-1)
    order = np.argsort(corner_v, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(corner_v, minlength=n), out=indptr[1:])
    return indptr, (order // 3).astype(np.int64)

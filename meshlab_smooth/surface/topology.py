"""Mutable face adjacency of a manifold triangle mesh, for numba kernels that flip edges.

The state of a mesh under flips is four arrays, all updated in place by
:func:`meshlab_smooth.flips.surface_flip.flip_edge_nb`:

* ``F`` (m, 3) int64 faces; half-edge ``(f, i)`` goes from ``F[f, i]`` to
  ``F[f, (i + 1) % 3]`` (the convention of :class:`~meshlab_smooth.surface.SurfaceMesh`),
* ``N`` (m, 3) int64 face across half-edge ``(f, i)``, -1 on the boundary,
* ``vf`` (n,) int64 one face incident to every vertex (-1 if unreferenced),
* ``locked`` (m, 3) bool: half-edge ``(f, i)`` lies on an edge that must never
  be flipped (feature edges; boundary edges have ``N == -1`` anyway).

This plays the role of the half-edge structure of the reference thesis
(T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D
and 3D", sec. 3.2.1): the twin of a half-edge is found through ``N``, and the
star of a vertex is walked face to face.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError, first_ids
from meshlab_smooth.jit import kernel


class Topology:
    """Half-edge adjacency of a triangle mesh, computed in O(m log m) by one sort.

    Attributes
    ----------
    F : (m, 3) int64
        Faces (a copy).
    N : (m, 3) int64
        Face across half-edge ``(f, i)``; -1 on the boundary and at non-manifold edges.
    vf : (n,) int64
        One face incident to every vertex (-1 if unreferenced).
    nonmanifold_edges : (k, 2) int64
        Vertex pairs of the edges used by more than two faces.
    inconsistent_edges : (k, 2) int64
        Vertex pairs of the edges whose two faces use them in the same direction.
    nonmanifold_vertices : (k,) int64
        Vertices whose faces form more than one fan (computed only when the edges are fine).
    """

    def __init__(self, faces: np.ndarray, n: int):
        F = np.ascontiguousarray(faces, dtype=np.int64).copy()
        m = F.shape[0]
        a = F.reshape(-1)
        b = np.roll(F, -1, axis=1).reshape(-1)
        key = np.minimum(a, b) * np.int64(max(n, 1)) + np.maximum(a, b)
        order = np.argsort(key, kind="stable").astype(np.int64)
        N, nm, inc = _match_half_edges(key, order, a, b, m)
        self.F = F
        self.N = N
        self.vf = np.full(n, -1, dtype=np.int64)
        self.vf[a] = np.repeat(np.arange(m, dtype=np.int64), 3)
        self.nonmanifold_edges = np.c_[a[nm], b[nm]]
        self.inconsistent_edges = np.c_[a[inc], b[inc]]
        if nm.size == 0 and inc.size == 0:
            deg = np.bincount(a, minlength=n)
            self.nonmanifold_vertices = np.flatnonzero(~_single_fan(F, N, self.vf, deg))
        else:
            self.nonmanifold_vertices = np.zeros(0, dtype=np.int64)

    @property
    def boundary(self) -> np.ndarray:
        """(m, 3) bool: half-edge on the boundary."""
        return self.N < 0

    def boundary_vertices(self) -> np.ndarray:
        """(n,) bool: vertex on a boundary edge."""
        out = np.zeros(self.vf.shape[0], dtype=bool)
        f, i = np.nonzero(self.N < 0)
        out[self.F[f, i]] = True
        out[self.F[f, (i + 1) % 3]] = True
        return out

    def edges(self) -> np.ndarray:
        """(e, 2) every undirected edge once (half-edges with ``f < N[f, i]`` and boundary ones)."""
        f, i = np.nonzero((self.N < 0) | (self.N > np.arange(self.F.shape[0])[:, None]))
        return np.c_[self.F[f, i], self.F[f, (i + 1) % 3]]

    def check(self, name: str = "mesh") -> "Topology":
        """Raise :class:`MeshInputError` for non-manifold or inconsistently oriented input; return self."""
        for edges, what, fix in (
            (self.nonmanifold_edges, "non-manifold: {n} edges are shared by more than two faces",
             "repair them first (MeshLab: meshing_repair_non_manifold_edges, or the shipped "
             "filters/surface_cleanup.mlx)"),
            (self.inconsistent_edges, "faces are not consistently oriented: {n} edges are used twice in "
             "the same direction", "re-orient the faces first (MeshLab: meshing_re_orient_faces_coherently)"),
        ):
            if edges.shape[0]:
                ids = ", ".join(f"{u}-{w}" for u, w in edges[:5])
                raise MeshInputError(f"{name}: {what.format(n=edges.shape[0])} (first edges as vertex pairs: "
                                     f"{ids}); {fix}")
        if self.nonmanifold_vertices.size:
            ids = first_ids(self.nonmanifold_vertices)
            raise MeshInputError(
                f"{name}: non-manifold: {self.nonmanifold_vertices.size} vertices join separate fans of faces "
                f"(first vertex ids: {ids}); split them first (MeshLab: meshing_repair_non_manifold_vertices, "
                "or the shipped filters/surface_cleanup.mlx)")
        return self


@kernel
def _match_half_edges(key, order, a, b, m):  # pragma: no cover - compiled
    """Pair the half-edges with equal (sorted) keys: neighbours, non-manifold and misoriented edges."""
    N = np.full((m, 3), -1, np.int64)
    nm_list = []
    inc_list = []
    h = 0
    total = order.shape[0]
    while h < total:
        k = key[order[h]]
        e = h + 1
        while e < total and key[order[e]] == k:
            e += 1
        size = e - h
        if size == 2:
            h1 = order[h]
            h2 = order[h + 1]
            if a[h1] == b[h2] and b[h1] == a[h2] and a[h1] != b[h1]:
                N[h1 // 3, h1 % 3] = h2 // 3
                N[h2 // 3, h2 % 3] = h1 // 3
            else:
                inc_list.append(h1)
        elif size > 2:
            nm_list.append(order[h])
        h = e
    nm = np.empty(len(nm_list), np.int64)
    for t in range(len(nm_list)):
        nm[t] = nm_list[t]
    inc = np.empty(len(inc_list), np.int64)
    for t in range(len(inc_list)):
        inc[t] = inc_list[t]
    return N, nm, inc


@kernel
def _single_fan(F, N, vf, deg):  # pragma: no cover - compiled
    """(n,) bool: the faces around every vertex form one fan (the walk from ``vf`` meets all of them)."""
    n = vf.shape[0]
    out = np.ones(n, np.bool_)
    buf = np.empty(max(1, deg.max() + 1) if n else 1, np.int64)
    for v in range(n):
        if vf[v] < 0:
            continue
        count, _ = star_nb(v, F, N, vf, buf)
        if count != deg[v]:
            out[v] = False
    return out


def build_adjacency(surface, name: str = "mesh") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, N, vf)`` writable arrays for the flip kernels (see :class:`Topology`).

    Parameters
    ----------
    surface : SurfaceMesh
        A manifold, consistently oriented mesh (else :class:`MeshInputError`).
    name : str, default "mesh"
        How the mesh is called in error messages.
    """
    topo = Topology(surface.faces, surface.n_vertices).check(name)
    return topo.F, topo.N, topo.vf


@kernel
def local_index(F, f, v):  # pragma: no cover - compiled
    """Position (0, 1, 2) of vertex ``v`` in face ``f``, or -1."""
    if F[f, 0] == v:
        return 0
    if F[f, 1] == v:
        return 1
    if F[f, 2] == v:
        return 2
    return -1


@kernel
def append_unique_nb(buf, k, x):  # pragma: no cover - compiled
    """Append ``x`` to the first ``k`` entries of ``buf`` unless it is among them; returns the new
    count."""
    for q in range(k):
        if buf[q] == x:
            return k
    buf[k] = x
    return k + 1


@kernel
def replace_neighbor_nb(F, N, h, old, new, u, w):  # pragma: no cover - compiled
    """In face ``h``, the half-edge ``u -> w`` now borders ``new`` instead of ``old`` (nothing if
    ``h`` is -1)."""
    if h < 0:
        return
    for p in range(3):
        if N[h, p] == old and F[h, p] == u and F[h, (p + 1) % 3] == w:
            N[h, p] = new
            return


@kernel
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


@kernel
def find_half_edge_nb(a, b, F, N, vf, buf):  # pragma: no cover - compiled
    """The half-edge ``(f, i)`` from ``a`` to ``b`` or, failing that, from ``b`` to ``a``, found
    in the star of ``a`` (``buf``: scratch int64 array); ``(-1, -1)`` if they are not joined by
    an edge, ``(-2, -2)`` if the star does not fit in ``buf`` (cannot tell)."""
    count, _ = star_nb(a, F, N, vf, buf)
    if count < 0:
        return -2, -2
    for t in range(count):
        f = buf[t]
        k = local_index(F, f, a)
        if F[f, (k + 1) % 3] == b:
            return f, k
        if F[f, (k + 2) % 3] == b:
            return f, (k + 2) % 3
    return -1, -1


@kernel
def has_edge_nb(a, b, F, N, vf, buf):  # pragma: no cover - compiled
    """True if vertices ``a`` and ``b`` are joined by an edge (``buf``: scratch int64 array);
    True too when the star of ``a`` is too long to tell, so that no flip creates a duplicate edge."""
    f, _ = find_half_edge_nb(a, b, F, N, vf, buf)
    return f != -1


def curve_neighbors(a: np.ndarray, b: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(first, second, degree)``: for every vertex on exactly two of the curve edges ``a[k]-b[k]``,
    its two neighbours along the curve (in the order of the edges that reach it), -1 elsewhere;
    and the number of curve edges at every vertex (``n`` vertices)."""
    ends = np.r_[a, b]
    other = np.r_[b, a]
    order = np.argsort(ends, kind="stable")
    ends, other = ends[order], other[order]
    degree = np.bincount(ends, minlength=n)
    start = np.searchsorted(ends, np.arange(n))
    first = np.full(n, -1, np.int64)
    second = np.full(n, -1, np.int64)
    two = np.flatnonzero(degree == 2)
    first[two] = other[start[two]]
    second[two] = other[start[two] + 1]
    return first, second, degree


def vertex_stars_csr(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``(indptr, faces)`` of the (unordered, ascending) faces around every vertex.

    Parameters
    ----------
    F : (m, 3) int array
        Faces.
    n : int
        Number of vertices.
    """
    return _stars_csr_nb(np.ascontiguousarray(F, dtype=np.int64), n)


@kernel
def _stars_csr_nb(F, n):  # pragma: no cover - compiled
    # a counting sort: O(m), no comparison sort
    indptr = np.zeros(n + 1, np.int64)
    for f in range(F.shape[0]):
        for k in range(3):
            indptr[F[f, k] + 1] += 1
    for v in range(n):
        indptr[v + 1] += indptr[v]
    fill = indptr[:-1].copy()
    faces = np.empty(indptr[n], np.int64)
    for f in range(F.shape[0]):
        for k in range(3):
            v = F[f, k]
            faces[fill[v]] = f
            fill[v] += 1
    return indptr, faces

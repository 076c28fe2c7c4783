"""Indexed triangle surface mesh with cached, vectorized adjacency.

:class:`SurfaceMesh` stores vertex positions (n, 3) float64, faces (m, 3)
int64 and optional per-vertex / per-face attribute arrays. Adjacency
(edges, face neighbours, one-rings, boundary, manifoldness, orientation) is
computed with numpy on first use and cached; it depends only on the faces.

* Moving vertices (``mesh.vertices[...] = ...`` or ``mesh.vertices = new``)
  never invalidates the cache: geometric quantities (normals, areas, lengths,
  planarity) are recomputed on every access.
* Changing connectivity: assign ``mesh.faces = new_faces`` (invalidates
  automatically) or edit ``mesh.faces`` in place and then call
  :meth:`SurfaceMesh.topology_changed`.

The adjacency plays the role of the half-edge structure of the reference
thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 3.2.1):
half-edge ``(f, i)`` goes from ``faces[f, i]`` to ``faces[f, (i+1) % 3]``, its
undirected edge is ``face_edges[f, i]`` and its twin face is
``face_neighbors[f, i]``.

Standard attribute names: vertex ``'color'`` (n, 4) RGBA floats in [0, 1],
``'scalar'`` (n,), ``'texcoord'`` (n, 2); face ``'color'`` (m, 4),
``'scalar'`` (m,), ``'wedge_texcoord'`` (m, 3, 2). Any other name is allowed
as long as the first dimension matches.
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as _cc

from meshlab_smooth.errors import MeshInputError, first_ids
from meshlab_smooth.jit import kernel
from meshlab_smooth.surface import geometry as _geo


class CSR(NamedTuple):
    """Compressed rows: the items of row ``i`` are ``indices[indptr[i]:indptr[i+1]]``.

    Unpacks as ``indptr, indices = mesh.vertex_faces``.
    """

    indptr: np.ndarray
    indices: np.ndarray

    def row(self, i: int) -> np.ndarray:
        """Items of row ``i``."""
        return self.indices[self.indptr[i] : self.indptr[i + 1]]

    def counts(self) -> np.ndarray:
        """Number of items of every row."""
        return np.diff(self.indptr)


def _readonly(*arrays):
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return arrays[0] if len(arrays) == 1 else arrays


def _csr_from_rows(rows: np.ndarray, items: np.ndarray, nrows: int) -> CSR:
    """Group ``items`` by ``rows`` (stable) into a CSR of ``nrows`` rows."""
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(nrows + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=nrows), out=indptr[1:])
    return CSR(*_readonly(indptr, np.ascontiguousarray(items[order], dtype=np.int64)))


@kernel
def _walk_loops(src, dst, n):  # pragma: no cover - compiled
    """Chain boundary edges (src[k] -> dst[k]) into closed vertex loops.

    Walks along the stored direction when possible (it follows the face
    orientation), otherwise along any unused incident boundary edge, so
    inconsistently oriented or pinched boundaries still give loops. Returns a
    flat vertex array and the start offset of every loop.
    """
    k = src.shape[0]
    deg = np.zeros(n + 1, np.int64)
    for e in range(k):
        deg[src[e] + 1] += 1
        deg[dst[e] + 1] += 1
    for i in range(n):
        deg[i + 1] += deg[i]
    inc = np.empty(2 * k, np.int64)
    fill = deg[:-1].copy()
    for e in range(k):
        inc[fill[src[e]]] = e
        fill[src[e]] += 1
        inc[fill[dst[e]]] = e
        fill[dst[e]] += 1
    used = np.zeros(k, np.bool_)
    flat = np.empty(k, np.int64)
    starts = np.empty(k + 1, np.int64)
    nflat = 0
    nloops = 0
    for e0 in range(k):
        if used[e0]:
            continue
        used[e0] = True
        start = src[e0]
        cur = dst[e0]
        starts[nloops] = nflat
        nloops += 1
        flat[nflat] = start
        nflat += 1
        while cur != start:
            flat[nflat] = cur
            nflat += 1
            nxt = -1
            other = -1
            for j in range(deg[cur], deg[cur + 1]):
                e = inc[j]
                if used[e]:
                    continue
                if src[e] == cur:  # follows the orientation: preferred
                    nxt = e
                    break
                if nxt == -1 and other == -1:
                    other = e
            if nxt == -1:
                nxt = other
            if nxt == -1:
                break  # open chain (should not happen for a closed boundary)
            used[nxt] = True
            cur = dst[nxt] if src[nxt] == cur else src[nxt]
    starts[nloops] = nflat
    return flat[:nflat], starts[: nloops + 1]


@kernel
def _vertex_faces_csr(F, n):  # pragma: no cover - compiled
    """Incident faces of every vertex (each face once per vertex, ascending), by counting sort."""
    m = F.shape[0]
    ptr = np.zeros(n + 1, np.int64)
    for f in range(m):
        for k in range(3):
            v = F[f, k]
            if (k == 0 or v != F[f, 0]) and (k < 2 or v != F[f, 1]):
                ptr[v + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    fill = ptr[:-1].copy()
    idx = np.empty(ptr[n], np.int64)
    for f in range(m):
        for k in range(3):
            v = F[f, k]
            if (k == 0 or v != F[f, 0]) and (k < 2 or v != F[f, 1]):
                idx[fill[v]] = f
                fill[v] += 1
    return ptr, idx


@kernel
def _local_fans_nb(F, ptr, idx, fan_of, nm_edges):  # pragma: no cover - compiled
    """Around every vertex v, alone: its faces' fans (faces linked through the
    edges incident to v; all faces of an edge are linked) and the edges (v, w), w > v, of more
    than two faces. ``fan_of[j]`` gets the fan of the face ``idx[j]`` at v, numbered 0, 1, ...;
    ``nm_edges[v]`` the count of those edges."""
    n = ptr.shape[0] - 1
    for v in range(n):
        lo, hi = ptr[v], ptr[v + 1]
        k = hi - lo
        if k == 0:
            continue
        parent = np.arange(k)
        # the two other corners of every incident face
        other = np.empty((k, 2), np.int64)
        for j in range(k):
            f = idx[lo + j]
            t = 0
            for c in range(3):
                if F[f, c] != v and t < 2:
                    other[j, t] = F[f, c]
                    t += 1
            if t < 2:  # a face repeating v: link nothing through its missing corner
                other[j, 1] = -1
                if t == 0:
                    other[j, 0] = -1
        count = 0
        for j in range(k):
            for t in range(2):
                w = other[j, t]
                if w < 0:
                    continue
                # faces j2 > j sharing edge (v, w): link them; count the edge's faces once
                first = True
                for j0 in range(j):
                    if other[j0, 0] == w or other[j0, 1] == w:
                        first = False
                        break
                faces = 1
                for j2 in range(j + 1, k):
                    if other[j2, 0] == w or other[j2, 1] == w:
                        faces += 1
                        a = j
                        while parent[a] != a:
                            a = parent[a]
                        b = j2
                        while parent[b] != b:
                            b = parent[b]
                        if a != b:
                            parent[max(a, b)] = min(a, b)
                if first and faces > 2 and w > v:
                    count += 1
        nm_edges[v] = count
        # number the fans 0, 1, ... by their smallest face position
        label = np.full(k, -1, np.int64)
        nf = 0
        for j in range(k):
            a = j
            while parent[a] != a:
                a = parent[a]
            if label[a] < 0:
                label[a] = nf
                nf += 1
            fan_of[lo + j] = label[a]


def local_fans(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per vertex of faces ``F`` (m, 3) over ``n`` vertices: the CSR of incident faces (ptr, idx),
    the fan (0, 1, ...) of each incident face at the vertex, and the number of edges (v, w), w > v,
    shared by more than two faces. One pass over the vertices, no global sort."""
    F = np.ascontiguousarray(F, dtype=np.int64)
    ptr, idx = _vertex_faces_csr(F, int(n))
    fan_of = np.zeros(idx.size, np.int64)
    nm_edges = np.zeros(int(n), np.int64)
    _local_fans_nb(F, ptr, idx, fan_of, nm_edges)
    return ptr, idx, fan_of, nm_edges


#: Names of the cached (topology-only) properties, cleared by topology_changed().
_TOPOLOGY_CACHE = (
    "_edge_data",
    "edges",
    "face_edges",
    "edge_face_count",
    "edge_faces",
    "face_neighbors",
    "vertex_faces",
    "vertex_neighbors",
    "vertex_valence",
    "boundary_edges",
    "boundary_vertices",
    "boundary_loops",
    "nonmanifold_edges",
    "nonmanifold_vertices",
    "_fans",
    "corner_fans",
    "inconsistent_edges",
    "is_manifold",
    "is_consistently_oriented",
    "euler_characteristic",
    "face_components",
    "connected_components",
    "referenced_vertices",
)


class SurfaceMesh:
    """Triangle surface mesh: vertices (n, 3) float64, faces (m, 3) int64.

    Parameters
    ----------
    vertices : array_like, shape (n, 3) or (n, 2)
        Vertex positions; 2D input is padded with z = 0. Copied.
    faces : array_like of int, shape (m, 3)
        Vertex indices of each triangle (counter-clockwise seen from the
        outside / from +z for 2D meshes). Copied.
    vertex_attributes : dict[str, array_like] or None, default None
        Per-vertex arrays, first dimension n (see module docstring for names).
    face_attributes : dict[str, array_like] or None, default None
        Per-face arrays, first dimension m.

    The constructor checks shapes only; call :meth:`validate` to check the
    content (finite coordinates, indices in range, ...).
    """

    def __init__(self, vertices, faces, vertex_attributes=None, face_attributes=None):
        try:
            V = _geo.as_points3(vertices)
        except ValueError as exc:
            raise MeshInputError(f"SurfaceMesh: {exc}") from None
        F = np.asarray(faces)
        if F.size == 0:
            F = np.zeros((0, 3), dtype=np.int64)
        if F.ndim != 2 or F.shape[1] != 3:
            raise MeshInputError(f"SurfaceMesh: faces must have shape (m, 3), got {F.shape}")
        if not np.issubdtype(F.dtype, np.integer):
            if np.issubdtype(F.dtype, np.floating) and np.all(np.isfinite(F)) and np.all(F == np.round(F)):
                pass  # integral floats (e.g. from a text file) are accepted
            else:
                raise MeshInputError(f"SurfaceMesh: faces must be integer vertex indices, got dtype {F.dtype}")
        # C order always: pymeshlab hands out Fortran-ordered arrays, and a numba kernel is
        # compiled once per array layout it sees
        self._vertices = np.array(V, dtype=np.float64, order="C", copy=True)
        self._faces = np.array(F, dtype=np.int64, order="C", copy=True)
        self.vertex_attributes: dict[str, np.ndarray] = {}
        self.face_attributes: dict[str, np.ndarray] = {}
        for name, arr in (vertex_attributes or {}).items():
            self.set_vertex_attribute(name, arr)
        for name, arr in (face_attributes or {}).items():
            self.set_face_attribute(name, arr)

    # ------------------------------------------------------------------ data
    @property
    def vertices(self) -> np.ndarray:
        """Vertex positions (n, 3) float64; may be edited in place freely."""
        return self._vertices

    @vertices.setter
    def vertices(self, value) -> None:
        V = _geo.as_points3(value)
        if V.shape != self._vertices.shape:
            raise MeshInputError(
                f"SurfaceMesh.vertices: new positions must have shape {self._vertices.shape}, got {V.shape}"
                " (changing the vertex count needs a new SurfaceMesh)"
            )
        self._vertices = np.array(V, dtype=np.float64, order="C", copy=True)

    @property
    def faces(self) -> np.ndarray:
        """Faces (m, 3) int64. After editing in place call :meth:`topology_changed`."""
        return self._faces

    @faces.setter
    def faces(self, value) -> None:
        F = np.asarray(value)
        if F.size == 0:
            F = np.zeros((0, 3), dtype=np.int64)
        if F.ndim != 2 or F.shape[1] != 3:
            raise MeshInputError(f"SurfaceMesh.faces: faces must have shape (m, 3), got {F.shape}")
        F = np.array(F, dtype=np.int64, order="C", copy=True)
        if F.shape[0] != self._faces.shape[0]:
            # face attributes no longer correspond to faces: drop them
            self.face_attributes = {}
        self._faces = F
        self.topology_changed()

    @property
    def n_vertices(self) -> int:
        return int(self._vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self._faces.shape[0])

    def __repr__(self) -> str:
        return (
            f"SurfaceMesh(n_vertices={self.n_vertices}, n_faces={self.n_faces}, "
            f"vertex_attributes={sorted(self.vertex_attributes)}, face_attributes={sorted(self.face_attributes)})"
        )

    def set_vertex_attribute(self, name: str, values) -> None:
        """Store per-vertex ``values`` (first dimension n) under ``name``."""
        a = np.asarray(values)
        if a.ndim == 0 or a.shape[0] != self.n_vertices:
            raise MeshInputError(
                f"SurfaceMesh: vertex attribute '{name}' has shape {a.shape}, first dimension must be {self.n_vertices}"
            )
        self.vertex_attributes[name] = np.array(a, copy=True)

    def set_face_attribute(self, name: str, values) -> None:
        """Store per-face ``values`` (first dimension m) under ``name``."""
        a = np.asarray(values)
        if a.ndim == 0 or a.shape[0] != self.n_faces:
            raise MeshInputError(
                f"SurfaceMesh: face attribute '{name}' has shape {a.shape}, first dimension must be {self.n_faces}"
            )
        self.face_attributes[name] = np.array(a, copy=True)

    def topology_changed(self) -> None:
        """Forget all cached adjacency; call after editing ``faces`` in place."""
        for name in _TOPOLOGY_CACHE:
            self.__dict__.pop(name, None)

    def _cache_items(self) -> dict:
        return {k: self.__dict__[k] for k in _TOPOLOGY_CACHE if k in self.__dict__}

    def copy(self) -> "SurfaceMesh":
        """Deep copy of positions, faces and attributes (the read-only adjacency cache is shared)."""
        out = SurfaceMesh(self._vertices, self._faces, self.vertex_attributes, self.face_attributes)
        out.__dict__.update(self._cache_items())
        return out

    def with_vertices(self, new_vertices) -> "SurfaceMesh":
        """New mesh with positions ``new_vertices`` (n, 3) and the same faces and
        attributes (copied); the adjacency computed so far is shared, not recomputed."""
        V = _geo.as_points3(new_vertices)
        if V.shape != self._vertices.shape:
            raise MeshInputError(
                f"SurfaceMesh.with_vertices: positions must have shape {self._vertices.shape}, got {V.shape}"
            )
        out = SurfaceMesh(V, self._faces, self.vertex_attributes, self.face_attributes)
        out.__dict__.update(self._cache_items())
        return out

    # ------------------------------------------------------------- adjacency
    @cached_property
    def _edge_data(self):
        F = self._faces
        m = F.shape[0]
        he = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)  # half-edge (f, i) at row 3f + i
        lo = he.min(axis=1)
        hi = he.max(axis=1)
        base = np.int64(max(self.n_vertices, int(F.max()) + 1 if m else 0, 1))
        keys, inverse = np.unique(lo * base + hi, return_inverse=True)
        inverse = inverse.reshape(-1)
        edges = np.stack([keys // base, keys % base], axis=1)
        count = np.bincount(inverse, minlength=len(keys)).astype(np.int64)
        return _readonly(edges, inverse.reshape(m, 3), count, he)

    @cached_property
    def edges(self) -> np.ndarray:
        """Unique undirected edges (e, 2), each row sorted (a < b), rows sorted."""
        return self._edge_data[0]

    @cached_property
    def face_edges(self) -> np.ndarray:
        """(m, 3) edge id of edge (f[i], f[(i+1) % 3])."""
        return self._edge_data[1]

    @cached_property
    def edge_face_count(self) -> np.ndarray:
        """(e,) number of faces using each edge (1 boundary, 2 manifold, > 2 non-manifold)."""
        return self._edge_data[2]

    @cached_property
    def edge_faces(self) -> CSR:
        """CSR edge -> faces (ascending face ids)."""
        inv = self.face_edges.reshape(-1)
        return _csr_from_rows(inv, np.arange(inv.size) // 3, len(self.edges))

    @cached_property
    def face_neighbors(self) -> np.ndarray:
        """(m, 3) face across edge i of each face; -1 at boundary or non-manifold edges."""
        m = self.n_faces
        inv = self.face_edges.reshape(-1)
        indptr, ef = self.edge_faces
        nb = np.full(3 * m, -1, dtype=np.int64)
        two = self.edge_face_count[inv] == 2
        e = inv[two]
        own = (np.arange(3 * m) // 3)[two]
        nb[two] = ef[indptr[e]] + ef[indptr[e] + 1] - own
        return _readonly(nb.reshape(m, 3))

    @cached_property
    def vertex_faces(self) -> CSR:
        """CSR vertex -> incident faces (ascending, each face once)."""
        n, m = self.n_vertices, self.n_faces
        F = self._faces
        keys = np.unique(F.reshape(-1) * np.int64(max(m, 1)) + np.repeat(np.arange(m), 3))
        v = keys // max(m, 1)
        f = keys % max(m, 1)
        ok = (v >= 0) & (v < n)
        return _csr_from_rows(v[ok], f[ok], n)

    @cached_property
    def vertex_neighbors(self) -> CSR:
        """CSR vertex -> one-ring vertices (ascending; self loops of degenerate faces excluded)."""
        E = self.edges
        E = E[E[:, 0] != E[:, 1]]
        a = np.concatenate([E[:, 0], E[:, 1]])
        b = np.concatenate([E[:, 1], E[:, 0]])
        n = self.n_vertices
        ok = (a >= 0) & (a < n)
        a, b = a[ok], b[ok]
        order = np.lexsort((b, a))
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(a, minlength=n), out=indptr[1:])
        return CSR(*_readonly(indptr, np.ascontiguousarray(b[order])))

    @cached_property
    def vertex_valence(self) -> np.ndarray:
        """(n,) number of one-ring neighbour vertices."""
        return _readonly(np.diff(self.vertex_neighbors.indptr))

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """(e,) bool: edge used by exactly one face."""
        return _readonly(self.edge_face_count == 1)

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """(n,) bool: vertex on at least one boundary edge."""
        out = np.zeros(self.n_vertices, dtype=bool)
        be = self.edges[self.boundary_edges].reshape(-1)
        out[be[(be >= 0) & (be < self.n_vertices)]] = True
        return _readonly(out)

    @cached_property
    def boundary_loops(self) -> list[np.ndarray]:
        """Boundary loops as ordered vertex-id arrays (first vertex not repeated).

        Loops follow the face orientation (the mesh lies to the left when the
        normal points up), ordered by their first boundary edge.
        """
        inv = self.face_edges.reshape(-1)
        he = self._edge_data[3]
        mask = self.boundary_edges[inv]
        if not mask.any():
            return []
        src = np.ascontiguousarray(he[mask, 0])
        dst = np.ascontiguousarray(he[mask, 1])
        order = np.argsort(inv[mask], kind="stable")
        flat, starts = _walk_loops(src[order], dst[order], int(max(self.n_vertices, src.max() + 1, dst.max() + 1)))
        return [_readonly(flat[starts[i] : starts[i + 1]].copy()) for i in range(len(starts) - 1)]

    @cached_property
    def nonmanifold_edges(self) -> np.ndarray:
        """Ids of edges used by more than two faces."""
        return _readonly(np.flatnonzero(self.edge_face_count > 2))

    @cached_property
    def _fans(self):
        return local_fans(self._faces, self.n_vertices)

    @cached_property
    def corner_fans(self) -> np.ndarray:
        """(m, 3) fan label of every corner: corners of a vertex have the same label when their
        faces are connected around the vertex through edges incident to it (labels are global,
        so each label belongs to one vertex; non-manifold edges connect all their faces)."""
        m = self.n_faces
        if m == 0:
            return _readonly(np.zeros((0, 3), dtype=np.int64))
        ptr, idx, fan_of, _ = self._fans
        # a global label: the vertex's first slot in the CSR plus the local fan number
        v_of = np.repeat(np.arange(self.n_vertices), np.diff(ptr))
        glob = ptr[v_of] + fan_of
        key_sorted = v_of * np.int64(m) + idx  # ascending (CSR rows hold ascending faces)
        F = self._faces
        at = np.searchsorted(key_sorted, F.reshape(-1) * np.int64(m) + np.repeat(np.arange(m), 3))
        return _readonly(glob[at].reshape(m, 3).astype(np.int64))

    @cached_property
    def nonmanifold_vertices(self) -> np.ndarray:
        """Ids of vertices whose incident faces form more than one fan (see :attr:`corner_fans`;
        a vertex on a "book" edge alone is not reported here, see :attr:`nonmanifold_edges`)."""
        if self.n_faces == 0:
            return _readonly(np.zeros(0, dtype=np.int64))
        ptr, _, fan_of, _ = self._fans
        nfans = np.zeros(self.n_vertices, dtype=np.int64)
        has = np.diff(ptr) > 0
        np.maximum.at(nfans, np.repeat(np.arange(self.n_vertices), np.diff(ptr)), fan_of + 1)
        return _readonly(np.flatnonzero(has & (nfans > 1)))

    @property
    def n_nonmanifold_edges(self) -> int:
        """Number of edges shared by more than two faces (as ``nonmanifold_edges.size``, without
        building the edge list)."""
        return int(self._fans[3].sum()) if self.n_faces else 0

    @cached_property
    def inconsistent_edges(self) -> np.ndarray:
        """Ids of edges with two faces that use them in the same direction (orientation flips there)."""
        he = self._edge_data[3]
        inv = self.face_edges.reshape(-1)
        sign = np.where(he[:, 0] < he[:, 1], 1, -1)
        s = np.bincount(inv, weights=sign, minlength=len(self.edges))
        return _readonly(np.flatnonzero((self.edge_face_count == 2) & (s != 0)))

    @cached_property
    def is_manifold(self) -> bool:
        """No non-manifold edge and no non-manifold vertex."""
        return bool(self.nonmanifold_edges.size == 0 and self.nonmanifold_vertices.size == 0)

    @cached_property
    def is_consistently_oriented(self) -> bool:
        """Every edge with exactly two faces is used once in each direction."""
        return bool(self.inconsistent_edges.size == 0)

    @cached_property
    def referenced_vertices(self) -> np.ndarray:
        """(n,) bool: vertex used by at least one face."""
        return _readonly(np.diff(self.vertex_faces.indptr) > 0)

    @cached_property
    def euler_characteristic(self) -> int:
        """V - E + F with V the number of referenced vertices (2 for a sphere)."""
        return int(self.referenced_vertices.sum()) - len(self.edges) + self.n_faces

    @cached_property
    def face_components(self) -> np.ndarray:
        """(m,) component label of each face; faces are connected through shared edges."""
        m = self.n_faces
        if m == 0:
            return _readonly(np.zeros(0, dtype=np.int64))
        indptr, ef = self.edge_faces
        cnt = self.edge_face_count
        edge_of_pos = np.repeat(np.arange(len(cnt)), cnt)
        link = np.flatnonzero(edge_of_pos[:-1] == edge_of_pos[1:])
        g = coo_matrix((np.ones(link.size, dtype=np.int8), (ef[link], ef[link + 1])), shape=(m, m)).tocsr()
        _, labels = _cc(g, directed=False)
        # relabel by smallest face id so labels are deterministic
        first = np.full(labels.max() + 1, m, dtype=np.int64)
        np.minimum.at(first, labels, np.arange(m))
        rank = np.empty_like(first)
        rank[np.argsort(first)] = np.arange(first.size)
        return _readonly(rank[labels].astype(np.int64))

    @cached_property
    def connected_components(self) -> list[np.ndarray]:
        """Edge-connected components as a list of face-id arrays (ordered by smallest face id)."""
        lab = self.face_components
        if lab.size == 0:
            return []
        order = np.argsort(lab, kind="stable")
        splits = np.cumsum(np.bincount(lab))[:-1]
        return [_readonly(c) for c in np.split(order, splits)]

    @property
    def n_components(self) -> int:
        """Number of edge-connected face components."""
        return len(self.connected_components)

    # -------------------------------------------------------------- geometry
    @property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals; zero for zero-area faces."""
        return _geo.face_normals(self._vertices, self._faces)

    @property
    def face_areas(self) -> np.ndarray:
        """(m,) triangle areas."""
        return _geo.face_areas(self._vertices, self._faces)

    @property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals (zero where undefined)."""
        return _geo.vertex_normals(self._vertices, self._faces)

    @property
    def bounding_box_diagonal(self) -> float:
        """Length of the axis-aligned bounding box diagonal (0 for no vertices)."""
        if self.n_vertices == 0:
            return 0.0
        return _geo.box_diagonal(self._vertices.min(axis=0), self._vertices.max(axis=0))

    @property
    def edge_lengths(self) -> np.ndarray:
        """(e,) length of every unique edge."""
        E = self.edges
        return np.linalg.norm(self._vertices[E[:, 1]] - self._vertices[E[:, 0]], axis=1)

    @property
    def mean_edge_length(self) -> float:
        """Mean length over unique edges (0 for no edges)."""
        L = self.edge_lengths
        return float(L.mean()) if L.size else 0.0

    def planar_frame(self, tol: float = 1e-9):
        """Plane frame ``(origin, normal, u, v)`` if the mesh is planar, else None.

        Parameters
        ----------
        tol : float, default 1e-9
            Planar when every vertex is within ``tol * bounding_box_diagonal``
            of the least-squares plane through all vertices.

        ``normal`` points to the side the faces are counter-clockwise from (by
        the area-weighted face normal sum), ``u`` is the projection of the
        coordinate axis most perpendicular to ``normal``, ``v = normal x u``,
        and ``origin`` is the foot of the world origin on the plane. So a mesh
        in z = 0 with counter-clockwise faces gets origin 0, normal +z,
        u = x, v = y, and 2D coordinates ``(p - origin) @ [u, v]`` equal x, y.
        """
        V = self._vertices
        if V.shape[0] == 0 or not np.all(np.isfinite(V)):
            return None
        diag = self.bounding_box_diagonal
        lo, hi = V.min(axis=0), V.max(axis=0)
        flat_axes = np.flatnonzero(hi - lo <= tol * diag)
        centroid = V.mean(axis=0)
        if flat_axes.size:
            # axis-aligned plane: use the exact axis (no SVD rounding)
            normal = np.zeros(3)
            normal[flat_axes[0]] = 1.0
        else:
            _, _, vt = np.linalg.svd(V - centroid, full_matrices=False)
            normal = vt[2]
            dist = np.abs((V - centroid) @ normal)
            if dist.max() > tol * diag:
                return None
        fsum = _geo.face_cross(V, self._faces).sum(axis=0) if self.n_faces else np.zeros(3)
        if fsum @ normal < 0:
            normal = -normal
        k = int(np.argmin(np.abs(normal)))
        u = np.zeros(3)
        u[k] = 1.0
        u = u - (u @ normal) * normal
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        origin = normal * (normal @ centroid)
        return origin, normal, u, v

    @property
    def is_planar(self) -> bool:
        """True if :meth:`planar_frame` with the default tolerance finds a plane."""
        return self.planar_frame() is not None

    # ------------------------------------------------------------ validation
    def validate(self, require_manifold: bool = False, name: str = "mesh") -> "SurfaceMesh":
        """Raise :class:`MeshInputError` if the mesh cannot be used; return self.

        Parameters
        ----------
        require_manifold : bool, default False
            Also reject non-manifold edges and non-manifold vertices.
        name : str, default "mesh"
            How the mesh is called in messages (e.g. the file name).

        Checks: at least one vertex and one face, finite coordinates, face
        indices in range, no face repeating a vertex index, and (if required)
        manifoldness.
        """
        n, m = self.n_vertices, self.n_faces
        if n == 0 or m == 0:
            raise MeshInputError(f"{name}: empty mesh ({n} vertices, {m} faces)")
        bad = np.flatnonzero(~np.all(np.isfinite(self._vertices), axis=1))
        if bad.size:
            raise MeshInputError(
                f"{name}: {bad.size} vertices have NaN or infinite coordinates (first ids: {first_ids(bad)})"
            )
        F = self._faces
        oor = np.flatnonzero(np.any((F < 0) | (F >= n), axis=1))
        if oor.size:
            raise MeshInputError(
                f"{name}: {oor.size} faces have vertex indices outside 0..{n - 1} (first face ids: {first_ids(oor)})"
            )
        rep = np.flatnonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0]))
        if rep.size:
            raise MeshInputError(
                f"{name}: {rep.size} faces repeat a vertex index (first face ids: {first_ids(rep)})"
            )
        if require_manifold:
            ne = self.nonmanifold_edges
            if ne.size:
                ids = ", ".join(f"{a}-{b}" for a, b in self.edges[ne[:5]])
                raise MeshInputError(
                    f"{name}: non-manifold: {ne.size} edges are shared by more than two faces "
                    f"(first edges as vertex pairs: {ids})"
                )
            nv = self.nonmanifold_vertices
            if nv.size:
                raise MeshInputError(
                    f"{name}: non-manifold: {nv.size} vertices join separate fans of faces "
                    f"(first vertex ids: {first_ids(nv)})"
                )
        return self

    def diagnose(self) -> dict:
        """Counts describing the mesh's health (plain ints / bools, JSON-serialisable).

        Keys: vertices, faces, edges, nonfinite_vertices, out_of_range_faces,
        repeated_index_faces, degenerate_faces (zero area, see
        :func:`meshlab_smooth.surface.geometry.degenerate_face_mask`),
        duplicate_faces (same vertex set), duplicate_vertices (exactly coincident
        positions beyond the first), unreferenced_vertices, nonmanifold_edges,
        nonmanifold_vertices, boundary_edges, boundary_loops, components,
        consistently_oriented, euler_characteristic. Topology entries are None
        when face indices are out of range.
        """
        V, F = self._vertices, self._faces
        n, m = self.n_vertices, self.n_faces
        finite = np.all(np.isfinite(V), axis=1)
        oor = np.any((F < 0) | (F >= n), axis=1) if m else np.zeros(0, bool)
        out = {
            "vertices": n,
            "faces": m,
            "nonfinite_vertices": int((~finite).sum()),
            "out_of_range_faces": int(oor.sum()),
            "repeated_index_faces": int(
                ((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])).sum()
            ),
            "duplicate_faces": int(m - len(np.unique(np.sort(F, axis=1), axis=0))) if m else 0,
            "duplicate_vertices": int(n - len(np.unique(V, axis=0))) if n else 0,
        }
        topo = [
            "edges", "degenerate_faces", "unreferenced_vertices", "nonmanifold_edges",
            "nonmanifold_vertices", "boundary_edges", "boundary_loops", "components",
            "consistently_oriented", "euler_characteristic",
        ]
        if oor.any():
            out.update({k: None for k in topo})
            return out
        with np.errstate(invalid="ignore", over="ignore"):
            out["degenerate_faces"] = int(_geo.degenerate_face_mask(V, F).sum())
        out["edges"] = len(self.edges)
        out["unreferenced_vertices"] = int(n - self.referenced_vertices.sum())
        out["nonmanifold_edges"] = int(self.nonmanifold_edges.size)
        out["nonmanifold_vertices"] = int(self.nonmanifold_vertices.size)
        out["boundary_edges"] = int(self.boundary_edges.sum())
        out["boundary_loops"] = len(self.boundary_loops)
        out["components"] = self.n_components
        out["consistently_oriented"] = self.is_consistently_oriented
        out["euler_characteristic"] = self.euler_characteristic
        return out

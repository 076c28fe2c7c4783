"""Tetrahedral mesh with validated orientation and cached, vectorized adjacency.

A :class:`TetMesh` holds ``points`` (n, 3) float64 and ``tets`` (m, 4) int64 whose
tetrahedra are all positively oriented, ``det[b - a, c - a, d - a] > 0``, as decided
by the exact predicate ``orient3d`` (the thesis, "A Comparative Study of Mesh
Smoothing Methods with Flipping in 2D and 3D", sec. 3.2.2: "we maintain orientation
by ordering of the vertices such that volume given by that order is positive"; and
sec. 3.2.3 on robust predicates).

Local numbering used by every array here:

* face ``i`` of a tet is the face opposite its vertex ``i``; ``LOCAL_FACES[i]`` lists
  its three local vertices in the order whose normal points out of the tet;
* edge ``k`` of a tet joins local vertices ``LOCAL_EDGES[k]``; the opposite edge of
  edge ``k`` is ``5 - k``.

Adjacency (faces, face neighbours, edges, edge rings, vertex stars, boundary) is
computed on first use with numpy sorting only and cached; it depends on ``tets``
only, which are read-only. ``points`` may be moved in place (smoothing); call
:meth:`TetMesh.orientation` again to check that no tet was inverted.
"""

from __future__ import annotations

import warnings
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshlab_smooth.errors import MeshInputError, first_ids
from meshlab_smooth.predicates import orient3d as _exact_orient3d

LOCAL_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)
LOCAL_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], dtype=np.int64)

#: how many element ids an error message names
SHOW_IDS = 10
#: tets per call of the exact orientation test (about 100 bytes of corner copies each)
ORIENT_CHUNK = 1 << 16


def orient3d(a, b, c, d) -> np.ndarray:
    """Exact orientation signs (n,) int8 of tets (a, b, c, d), +1 for positive volume.

    ``meshlab_smooth.predicates.orient3d`` (Shewchuk's adaptive exact arithmetic) on
    (n, 3) arrays, always returned as a 1-D array.
    """
    return np.asarray(_exact_orient3d(a, b, c, d), dtype=np.int8).reshape(-1)


def tet_orientation(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Exact orientation sign (m,) int8 of each tet of ``tets`` over ``points``."""
    out = np.empty(len(tets), dtype=np.int8)
    for s in range(0, len(tets), ORIENT_CHUNK):  # chunks: the corner copies of a large mesh add up
        p = points[tets[s:s + ORIENT_CHUNK]]
        out[s:s + ORIENT_CHUNK] = orient3d(p[:, 0], p[:, 1], p[:, 2], p[:, 3])
    return out


def signed_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Float signed volume det[b - a, c - a, d - a] / 6 of each tet (m,)."""
    p = points[tets]
    u, v, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    return np.einsum("ij,ij->i", u, np.cross(v, w)) / 6.0


def unique_rows(a: np.ndarray):
    """Unique rows of an int array by lexicographic sort.

    Returns ``(unique, inverse, counts)`` with ``unique[inverse] == a``; rows of
    ``unique`` are in lexicographic order. Works for any id range (no key packing).
    """
    a = np.ascontiguousarray(a)
    if len(a) == 0:
        return a.copy(), np.zeros(0, np.int64), np.zeros(0, np.int64)
    lo, hi = int(a.min()), int(a.max())
    base = hi - lo + 1
    if lo >= 0 and base ** a.shape[1] < 2**62:
        # pack each row into one int64 key: one argsort instead of a lexsort
        key = np.zeros(len(a), dtype=np.int64)
        for j in range(a.shape[1]):
            key = key * base + (a[:, j] - lo)
        order = np.argsort(key, kind="stable")
        sk = key[order]
        s = a[order]
        starts = np.empty(len(s), dtype=bool)
        starts[0] = True
        np.not_equal(sk[1:], sk[:-1], out=starts[1:])
    else:
        order = np.lexsort(a.T[::-1])
        s = a[order]
        starts = np.empty(len(s), dtype=bool)
        starts[0] = True
        np.any(s[1:] != s[:-1], axis=1, out=starts[1:])
    group = np.cumsum(starts) - 1
    inverse = np.empty(len(a), dtype=np.int64)
    inverse[order] = group
    return s[starts], inverse, np.bincount(group).astype(np.int64)


def _csr(keys: np.ndarray, n_keys: int, values: np.ndarray):
    """CSR (indptr, indices) listing ``values`` grouped by integer ``keys``."""
    order = np.argsort(keys, kind="stable")
    counts = np.bincount(keys, minlength=n_keys)
    indptr = np.zeros(n_keys + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return indptr, np.ascontiguousarray(values[order]).astype(np.int64)


def _parity3(f: np.ndarray) -> np.ndarray:
    """Parity (0 even, 1 odd) of the permutation sorting each row of an (k, 3) array."""
    return ((f[:, 0] > f[:, 1]).astype(np.int8) + (f[:, 0] > f[:, 2]) + (f[:, 1] > f[:, 2])) % 2


class FaceGroups(NamedTuple):
    """The 4m half-faces of a tet mesh (half-face ``4 t + i``: the face of tet ``t`` opposite its
    local vertex ``i``) grouped by the face they lie on, faces in lexicographic order of their
    ascending vertex ids (:func:`face_groups`)."""

    order: np.ndarray   #: (4m,) half-face ids, face by face (stable within a face)
    ptr: np.ndarray     #: (F + 1,) face f's half-faces are ``order[ptr[f]:ptr[f + 1]]``
    parity: np.ndarray  #: (4m,) int8 parity of the permutation sorting each outward half-face
    faces: np.ndarray | None  #: (F, 3) the faces' ascending ids, or None when not asked for

    @property
    def counts(self) -> np.ndarray:
        return np.diff(self.ptr)


def face_groups(tets: np.ndarray, with_faces: bool = False) -> FaceGroups:
    """Group the half-faces of ``tets`` (m, 4) by face (sorting only).

    The faces' sorted vertex triples are packed into one int64 key where the point ids allow it,
    built one local face at a time: about 9 bytes per half-face beside the result, where building
    the (4m, 3) face arrays took six times that (a million-tet mesh is validated in ~150 MB).
    """
    m = len(tets)
    n = int(tets.max()) + 1 if m else 0
    parity = np.empty(4 * m, dtype=np.int8)
    if n ** 3 < 2**62:
        key = np.empty(4 * m, dtype=np.int64)
        for i in range(4):
            f = tets[:, LOCAL_FACES[i]]
            parity[i::4] = _parity3(f)
            f = np.sort(f, axis=1)
            key[i::4] = (f[:, 0] * n + f[:, 1]) * n + f[:, 2]
        order = np.argsort(key, kind="stable")
        key = key[order]
        starts = np.empty(len(key), dtype=bool)
        starts[:1] = True
        np.not_equal(key[1:], key[:-1], out=starts[1:])
        first = np.flatnonzero(starts)
        faces = None
        if with_faces:
            k = key[first]
            faces = np.stack([k // (n * n), (k // n) % n, k % n], axis=1)
    else:  # ids too large to pack: the rows sorted by unique_rows
        oriented = tets[:, LOCAL_FACES].reshape(-1, 3)
        parity[:] = _parity3(oriented)
        uniq, inverse, counts = unique_rows(np.sort(oriented, axis=1))
        order = np.argsort(inverse, kind="stable")
        first = np.cumsum(counts) - counts
        faces = uniq if with_faces else None
    ptr = np.append(first, 4 * m).astype(np.int64)
    return FaceGroups(order, ptr, parity, faces)


def listed_reversed(points: np.ndarray, tets: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """(m,) bool: tets listed in the other vertex order than the mesh around them.

    Two tets sharing a face agree when they list it in opposite orders. The tets are split
    into classes that agree with each other (a connected mesh is orientable: two classes); in
    every connected part the class holding most of the volume is the right order, the other
    is reversed. A tet inverted by its vertex *positions* in a consistent mesh (a tangled mesh)
    agrees with its neighbours and is not reversed; it stays inverted. Where a part cannot be
    oriented, each of its tets is judged by its own sign ``sign`` (m,).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(tets)
    groups = face_groups(tets)
    order, ptr = groups.order, groups.ptr
    pair = np.flatnonzero(groups.counts == 2)
    h0, h1 = order[ptr[pair]], order[ptr[pair] + 1]
    a, b = h0 // 4, h1 // 4
    disagree = groups.parity[h0] == groups.parity[h1]
    del groups
    # nodes t (as listed) and m + t (reversed): agreeing tets join t-t, disagreeing ones t-(m+t')
    src = np.r_[a, a + m]
    dst = np.r_[np.where(disagree, b + m, b), np.where(disagree, b, b + m)]
    g = coo_matrix((np.ones(src.size), (src, dst)), shape=(2 * m, 2 * m))
    _, lab = connected_components(g, directed=False)
    fwd, rev = lab[:m], lab[m:]
    part = np.minimum(fwd, rev)
    flipped_class = fwd != part
    vol = signed_volumes(points, tets)
    score = np.bincount(part, weights=np.where(flipped_class, -vol, vol), minlength=2 * m)
    out = flipped_class ^ (score[part] < 0)
    bad_part = fwd == rev  # not orientable: judge each tet alone
    out[bad_part] = sign[bad_part] < 0
    return out


class TetMesh:
    """Positively oriented tetrahedral mesh with cached adjacency.

    Parameters
    ----------
    points : array_like (n, 3)
        Vertex coordinates; must be finite. Copied to float64.
    tets : array_like (m, 4)
        Vertex ids per tet, 0-based. Copied to int64 and made read-only.
    orient : {"fix", "reject"}, default "fix"
        "fix": tets *listed* in the other order than the tets around them are reordered
        (local vertices 2 and 3 swapped; :func:`listed_reversed`), and tets *inverted* by
        their positions in a consistently listed mesh (a tangled mesh) are kept and listed
        in ``inverted_tets`` (:func:`meshlab_smooth.tet.untangle.untangle_tet_mesh` and
        ``improve_tet_mesh`` repair them by moving interior vertices); "reject" raises
        :class:`MeshInputError` listing every negative tet.
    unreferenced : {"drop", "report"}, default "drop"
        Points used by no tet are removed with "drop" (``point_map`` maps input
        ids to new ids, -1 for dropped) or kept and listed in
        ``unreferenced_points`` with "report".
    allow_degenerate : bool, default False
        Zero-volume tets (exactly coplanar vertices) raise unless True; when
        True they are kept and listed in ``degenerate_tets``.
    manifold_boundary : {"error", "allow"}, default "error"
        Non-manifold boundary edges (more than two boundary faces) and vertices
        (boundary faces around the vertex forming more than one fan) raise with
        "error"; with "allow" they are kept (and count as feature edges).
    cell_data : dict of str -> array (m,), optional
        Per-tet data (region ids, quality...) carried along; default none.
    name : str, default "tet mesh"
        How error messages name this mesh (a reader passes the file name).
    source : path, optional
        File the mesh was read from; writers refuse to overwrite it unless asked.

    Raises
    ------
    MeshInputError
        Bad shapes, non-finite points, out-of-range ids, tets with a repeated
        vertex, inverted ("reject") or zero-volume tets, duplicate tets,
        non-conforming faces (shared by more than two tets), overlapping tets
        (two tets on the same side of their shared face), non-manifold boundary.

    Attributes
    ----------
    points, tets, cell_data, name, source
    point_map : ndarray (n_input,) int64
        Input point id -> id in ``points`` (-1 if dropped).
    flipped_tets : ndarray of int64
        Tets whose vertex order was fixed (listed reversed).
    inverted_tets : ndarray of int64
        Tets with negative volume in a consistently listed mesh (tangled), kept as they are.
    degenerate_tets : ndarray of int64
        Zero-volume tets kept because ``allow_degenerate`` was True.
    unreferenced_points : ndarray of int64
        With ``unreferenced="drop"``: input ids dropped; with "report": ids kept.
    """

    def __init__(
        self,
        points,
        tets,
        *,
        orient: str = "fix",
        unreferenced: str = "drop",
        allow_degenerate: bool = False,
        manifold_boundary: str = "error",
        cell_data: dict | None = None,
        name: str = "tet mesh",
        source: str | Path | None = None,
    ):
        if orient not in ("fix", "reject"):
            raise MeshInputError(f"orient must be 'fix' or 'reject', got {orient!r}")
        if unreferenced not in ("drop", "report"):
            raise MeshInputError(f"unreferenced must be 'drop' or 'report', got {unreferenced!r}")
        if manifold_boundary not in ("error", "allow"):
            raise MeshInputError(
                f"manifold_boundary must be 'error' or 'allow', got {manifold_boundary!r}"
            )
        self.name = str(name)
        self.source = Path(source) if source is not None else None
        pts = np.array(points, dtype=np.float64, copy=True)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise MeshInputError(f"{self.name}: points must have shape (n, 3), got {pts.shape}")
        bad = np.flatnonzero(~np.isfinite(pts).all(axis=1))
        if bad.size:
            raise MeshInputError(
                f"{self.name}: {bad.size} points have non-finite coordinates (ids {first_ids(bad, SHOW_IDS)})"
            )
        t = np.asarray(tets)
        if t.ndim != 2 or t.shape[1] != 4:
            raise MeshInputError(f"{self.name}: tets must have shape (m, 4), got {t.shape}")
        if len(t) == 0:
            raise MeshInputError(f"{self.name}: the mesh has no tetrahedra")
        if not np.issubdtype(t.dtype, np.integer):
            if not np.all(np.mod(t, 1) == 0):
                raise MeshInputError(f"{self.name}: tet vertex ids must be integers")
        t = np.array(t, dtype=np.int64, copy=True)
        out = np.flatnonzero(((t < 0) | (t >= len(pts))).any(axis=1))
        if out.size:
            raise MeshInputError(
                f"{self.name}: {out.size} tets reference point ids outside [0, {len(pts)}) "
                f"(tet ids {first_ids(out, SHOW_IDS)})"
            )
        st = np.sort(t, axis=1)
        rep = np.flatnonzero((st[:, 1:] == st[:, :-1]).any(axis=1))
        if rep.size:
            raise MeshInputError(
                f"{self.name}: {rep.size} tets repeat a vertex (tet ids {first_ids(rep, SHOW_IDS)})"
            )
        self.cell_data = {}
        for key, val in (cell_data or {}).items():
            arr = np.asarray(val)
            if len(arr) != len(t):
                raise MeshInputError(
                    f"{self.name}: cell_data {key!r} has {len(arr)} values for {len(t)} tets"
                )
            self.cell_data[str(key)] = arr.copy()

        # Orientation, decided exactly.
        sign = tet_orientation(pts, t)
        zero = np.flatnonzero(sign == 0)
        neg = np.flatnonzero(sign < 0)
        if zero.size and not allow_degenerate:
            raise MeshInputError(
                f"{self.name}: {zero.size} tets have zero volume (tet ids {first_ids(zero, SHOW_IDS)}); "
                "pass allow_degenerate=True to keep them"
            )
        if neg.size and orient == "reject":
            raise MeshInputError(
                f"{self.name}: {neg.size} tets are inverted (negative volume; tet ids {first_ids(neg)})"
            )
        flip = np.zeros(len(t), dtype=bool)
        if neg.size:
            flip = listed_reversed(pts, t, sign)
            t[flip, 2], t[flip, 3] = t[flip, 3].copy(), t[flip, 2].copy()
            sign = np.where(flip, -sign, sign)
        self.flipped_tets = np.flatnonzero(flip)
        self.inverted_tets = np.flatnonzero(sign < 0)
        self.degenerate_tets = zero

        # Unreferenced points.
        used = np.zeros(len(pts), dtype=bool)
        used[t.ravel()] = True
        unused = np.flatnonzero(~used)
        self.unreferenced_points = unused
        if unused.size and unreferenced == "drop":
            pmap = np.full(len(pts), -1, dtype=np.int64)
            pmap[used] = np.arange(int(used.sum()))
            pts = pts[used]
            t = pmap[t]
        else:
            pmap = np.arange(len(pts), dtype=np.int64)
        self.point_map = pmap
        self.points = np.ascontiguousarray(pts)
        t.flags.writeable = False
        self.tets = t
        self._validate_topology(manifold_boundary)

    # ------------------------------------------------------------------ basics
    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_tets(self) -> int:
        return len(self.tets)

    def __repr__(self) -> str:
        return f"TetMesh({self.name!r}: {self.n_points} points, {self.n_tets} tets)"

    def signed_volumes(self) -> np.ndarray:
        """Float signed volume of each tet (m,), from the current ``points``."""
        return signed_volumes(self.points, self.tets)

    def orientation(self) -> np.ndarray:
        """Exact orientation sign (m,) int8 of each tet for the current ``points``."""
        return tet_orientation(self.points, self.tets)

    def check_orientation(self) -> dict:
        """Inverted and zero-volume tets for the current ``points``.

        Returns ``{"inverted": ids, "degenerate": ids}`` (int64 arrays); use after
        moving points to verify a smoothing step.
        """
        s = self.orientation()
        return {"inverted": np.flatnonzero(s < 0), "degenerate": np.flatnonzero(s == 0)}

    def copy(self) -> "TetMesh":
        """Independent copy (points and cell data copied; topology caches shared)."""
        return self.with_points(self.points, check=False)

    def with_points(self, points, *, check: bool = True) -> "TetMesh":
        """Same topology with new point coordinates.

        Parameters
        ----------
        points : array_like (n_points, 3)
            New coordinates.
        check : bool, default True
            Raise :class:`MeshInputError` if a tet becomes inverted or flat.
        """
        pts = np.array(points, dtype=np.float64, copy=True)
        if pts.shape != self.points.shape:
            raise MeshInputError(
                f"{self.name}: new points have shape {pts.shape}, expected {self.points.shape}"
            )
        new = object.__new__(TetMesh)
        new.__dict__.update(self.__dict__)  # shares read-only topology caches
        new.points = pts
        new.cell_data = {k: v.copy() for k, v in self.cell_data.items()}
        bad = new.check_orientation()
        if check:
            nbad = np.concatenate([bad["inverted"], bad["degenerate"]])
            if nbad.size:
                raise MeshInputError(
                    f"{self.name}: {bad['inverted'].size} tets inverted and "
                    f"{bad['degenerate'].size} flat after moving points (tet ids {first_ids(nbad)})"
                )
        new.inverted_tets = bad["inverted"]
        return new

    # ------------------------------------------------------------------- faces
    @cached_property
    def _face_data(self):
        # faces as entities, built on first use only: validation keeps just the neighbours and
        # the boundary half-faces (:attr:`_adjacency`), a sixth of this for a large mesh
        m = len(self.tets)
        g = face_groups(self.tets, with_faces=True)
        counts = g.counts
        face_of = np.empty(4 * m, dtype=np.int64)
        face_of[g.order] = np.repeat(np.arange(len(counts)), counts)
        face_tets = np.full((len(counts), 2), -1, dtype=np.int64)
        face_tets[:, 0] = g.order[g.ptr[:-1]] // 4
        two = np.flatnonzero(counts >= 2)
        face_tets[two, 1] = g.order[g.ptr[two] + 1] // 4
        return {"faces": g.faces, "tet_faces": face_of.reshape(m, 4), "face_counts": counts,
                "face_tets": face_tets}

    @property
    def faces(self) -> np.ndarray:
        """Unique triangular faces (F, 3), vertex ids ascending within a row."""
        return self._face_data["faces"]

    @property
    def tet_faces(self) -> np.ndarray:
        """Face id (m, 4) of the face of each tet opposite its local vertex i."""
        return self._face_data["tet_faces"]

    @property
    def face_tets(self) -> np.ndarray:
        """The (up to) two tets of each face (F, 2); second is -1 on the boundary."""
        return self._face_data["face_tets"]

    @property
    def tet_neighbors(self) -> np.ndarray:
        """Neighbour tet (m, 4) across the face opposite local vertex i; -1 on boundary."""
        return self._adjacency["tet_neighbors"]

    @cached_property
    def boundary_face_ids(self) -> np.ndarray:
        """Ids (into :attr:`faces`) of faces with one tet."""
        return np.flatnonzero(self._face_data["face_counts"] == 1)

    @cached_property
    def boundary_face_tets(self) -> np.ndarray:
        """Tet owning each boundary face (B,)."""
        return self._adjacency["boundary_half"] // 4

    @cached_property
    def boundary_face_local(self) -> np.ndarray:
        """Local index (opposite vertex) of each boundary face in its tet (B,)."""
        return self._adjacency["boundary_half"] % 4

    @cached_property
    def boundary_faces(self) -> np.ndarray:
        """Boundary faces (B, 3) as point ids, ordered so the normal points outward."""
        t, i = self.boundary_face_tets, self.boundary_face_local
        return self.tets[t[:, None], LOCAL_FACES[i]]

    # ------------------------------------------------------------------- edges
    @cached_property
    def _edge_data(self):
        m = len(self.tets)
        e = np.sort(self.tets[:, LOCAL_EDGES].reshape(-1, 2), axis=1)
        edges, inv, _ = unique_rows(e)
        ptr, idx = _csr(inv, len(edges), np.arange(6 * m) // 6)
        return {"edges": edges, "tet_edges": inv.reshape(m, 6), "ptr": ptr, "idx": idx}

    @property
    def edges(self) -> np.ndarray:
        """Unique edges (E, 2), vertex ids ascending within a row, rows sorted."""
        return self._edge_data["edges"]

    @property
    def tet_edges(self) -> np.ndarray:
        """Edge id (m, 6) of each tet's local edge k (``LOCAL_EDGES[k]``)."""
        return self._edge_data["tet_edges"]

    @property
    def edge_tets_csr(self) -> tuple[np.ndarray, np.ndarray]:
        """Tets around each edge as CSR ``(indptr (E+1,), indices)``."""
        d = self._edge_data
        return d["ptr"], d["idx"]

    def edge_tets(self, e: int) -> np.ndarray:
        """Tets containing edge ``e`` (unordered)."""
        ptr, idx = self.edge_tets_csr
        return idx[ptr[e] : ptr[e + 1]]

    def edge_ring(self, e: int) -> tuple[np.ndarray, bool]:
        """Tets around edge ``e`` in cyclic order, walking across shared faces.

        Returns ``(tets, closed)``; ``closed`` is False for a boundary edge, whose
        ring starts at a tet with a boundary face through the edge.
        """
        ring = self.edge_tets(e)
        a, b = self.edges[e]
        tets, nb = self.tets, self.tet_neighbors

        def through(t):  # the two neighbours of t across its faces containing edge ab
            loc = [i for i in range(4) if tets[t, i] != a and tets[t, i] != b]
            return nb[t, loc[0]], nb[t, loc[1]]

        start = ring[0]
        for t in ring:  # a boundary edge's walk must start at an end of the ring
            if -1 in through(t):
                start = t
                break
        out, prev, cur = [start], -1, start
        while True:
            n1, n2 = through(cur)
            nxt = n2 if n1 == prev else n1
            if nxt == -1 or nxt == start:
                return np.asarray(out, dtype=np.int64), bool(nxt == start)
            out.append(nxt)
            prev, cur = cur, nxt

    # ---------------------------------------------------------------- vertices
    @cached_property
    def vertex_tets_csr(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertex stars: tets around each point as CSR ``(indptr (n+1,), indices)``."""
        return _csr(self.tets.ravel(), self.n_points, np.arange(self.tets.size) // 4)

    def vertex_star(self, v: int) -> np.ndarray:
        """Tets incident to point ``v``."""
        ptr, idx = self.vertex_tets_csr
        return idx[ptr[v] : ptr[v + 1]]

    @cached_property
    def vertex_neighbors_csr(self) -> tuple[np.ndarray, np.ndarray]:
        """Points joined to each point by an edge, CSR ``(indptr (n+1,), indices)``."""
        e = self.edges
        keys = np.concatenate([e[:, 0], e[:, 1]])
        vals = np.concatenate([e[:, 1], e[:, 0]])
        return _csr(keys, self.n_points, vals)

    def vertex_neighbors(self, v: int) -> np.ndarray:
        """Points joined to point ``v`` by an edge."""
        ptr, idx = self.vertex_neighbors_csr
        return idx[ptr[v] : ptr[v + 1]]

    @cached_property
    def boundary_vertex_mask(self) -> np.ndarray:
        """True for points on a boundary face (n,)."""
        mask = np.zeros(self.n_points, dtype=bool)
        mask[self.boundary_faces.ravel()] = True
        return mask

    @cached_property
    def vertex_class(self) -> np.ndarray:
        """Per point (n,) int8: 1 boundary, 0 interior, -1 unreferenced."""
        cls = np.full(self.n_points, -1, dtype=np.int8)
        cls[self.tets.ravel()] = 0
        cls[self.boundary_vertex_mask] = 1
        return cls

    @property
    def boundary_vertices(self) -> np.ndarray:
        """Ids of boundary points."""
        return np.flatnonzero(self.vertex_class == 1)

    @property
    def interior_vertices(self) -> np.ndarray:
        """Ids of interior points (used by a tet, on no boundary face)."""
        return np.flatnonzero(self.vertex_class == 0)

    # ---------------------------------------------------------------- boundary
    @cached_property
    def _boundary_edge_data(self):
        bf = self.boundary_faces
        nb = len(bf)
        occ = bf[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)  # (3B, 2) face-edge occurrences
        be, inv, counts = unique_rows(np.sort(occ, axis=1))
        return {"edges": be, "inv": inv, "counts": counts, "occ": occ, "n_faces": nb}

    @property
    def boundary_edges(self) -> np.ndarray:
        """Edges of the boundary surface (Eb, 2), ids ascending."""
        return self._boundary_edge_data["edges"]

    @cached_property
    def nonmanifold_boundary_edges(self) -> np.ndarray:
        """Boundary edges (k, 2) shared by more than two boundary faces."""
        d = self._boundary_edge_data
        return d["edges"][d["counts"] != 2]

    @cached_property
    def nonmanifold_boundary_vertices(self) -> np.ndarray:
        """Boundary points whose boundary faces form more than one edge-connected fan."""
        d = self._boundary_edge_data
        if d["n_faces"] == 0:
            return np.zeros(0, dtype=np.int64)
        occ, inv, counts = d["occ"], d["inv"], d["counts"]
        n_occ = len(occ)
        face = np.arange(n_occ) // 3
        k = np.arange(n_occ) % 3
        # incidence (vertex, face) ids: face*3 + local position of the vertex
        inc_first = face * 3 + k
        inc_second = face * 3 + (k + 1) % 3
        small_first = occ[:, 0] < occ[:, 1]
        inc_small = np.where(small_first, inc_first, inc_second)
        inc_large = np.where(small_first, inc_second, inc_first)
        # join the two face occurrences of every manifold boundary edge
        order = np.argsort(inv, kind="stable")
        ptr = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=ptr[1:])
        man = np.flatnonzero(counts == 2)
        o1, o2 = order[ptr[man]], order[ptr[man] + 1]
        rows = np.concatenate([inc_small[o1], inc_large[o1]])
        cols = np.concatenate([inc_small[o2], inc_large[o2]])
        g = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n_occ, n_occ))
        _, label = connected_components(g, directed=False)
        vert = self.boundary_faces.ravel()  # vertex of incidence j
        pairs, _, _ = unique_rows(np.stack([vert, label], axis=1))
        fans = np.bincount(pairs[:, 0], minlength=self.n_points)
        return np.flatnonzero(fans > 1)

    def feature_edges(self, angle_deg: float = 30.0) -> np.ndarray:
        """Sharp and non-manifold edges of the boundary surface.

        Parameters
        ----------
        angle_deg : float, default 30.0
            An edge is a feature when the angle between the outward normals of its
            two boundary faces exceeds this (degrees). Non-manifold boundary edges
            are always features.

        Returns
        -------
        ndarray (k, 2) of point ids, ascending within a row.
        """
        d = self._boundary_edge_data
        inv, counts = d["inv"], d["counts"]
        p = self.points[self.boundary_faces]
        normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        order = np.argsort(inv, kind="stable")
        ptr = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=ptr[1:])
        man = np.flatnonzero(counts == 2)
        f1, f2 = order[ptr[man]] // 3, order[ptr[man] + 1] // 3
        n1, n2 = normals[f1], normals[f2]
        angle = np.degrees(
            np.arctan2(np.linalg.norm(np.cross(n1, n2), axis=1), np.einsum("ij,ij->i", n1, n2))
        )
        sharp = np.zeros(len(counts), dtype=bool)
        sharp[man[angle > angle_deg]] = True
        sharp[counts != 2] = True
        return d["edges"][sharp]

    def boundary_surface(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The boundary as a triangle mesh.

        Returns
        -------
        vertices : ndarray (nb, 3)
        faces : ndarray (B, 3)
            Into ``vertices``, outward oriented; row j is boundary face j
            (``boundary_face_tets[j]`` is its tet).
        point_ids : ndarray (nb,)
            Tet point id of each surface vertex.
        """
        bf = self.boundary_faces
        point_ids, inv = np.unique(bf.ravel(), return_inverse=True)
        return self.points[point_ids].copy(), inv.reshape(-1, 3).astype(np.int64), point_ids

    # -------------------------------------------------------------- validation
    def _validate_topology(self, manifold_boundary: str) -> None:
        g = face_groups(self.tets)
        order, ptr, counts = g.order, g.ptr, g.counts
        over = np.flatnonzero(counts > 2)
        if over.size:
            def face(f):
                h = order[ptr[f]]
                return tuple(sorted(int(x) for x in self.tets[h // 4, LOCAL_FACES[h % 4]]))

            detail = "; ".join(f"face {face(f)} in tets {first_ids(order[ptr[f]:ptr[f + 1]] // 4)}"
                               for f in over[:3])
            raise MeshInputError(
                f"{self.name}: {over.size} non-conforming faces are shared by more than two "
                f"tets ({detail}{'; ...' if over.size > 3 else ''})"
            )
        pair = np.flatnonzero(counts == 2)
        h0, h1 = order[ptr[pair]], order[ptr[pair] + 1]
        del pair
        # Two tets sharing a face and the vertex opposite it are the same tet twice.
        same_apex = self.tets[h0 // 4, h0 % 4] == self.tets[h1 // 4, h1 % 4]
        if same_apex.any():
            dup = np.unique(np.r_[h0[same_apex], h1[same_apex]] // 4)
            raise MeshInputError(f"{self.name}: {dup.size} tets are duplicates (tet ids {first_ids(dup)})")
        # Two positive tets sharing a face must see it with opposite orientations;
        # the same orientation means they lie on the same side (overlap).
        same = g.parity[h0] == g.parity[h1]
        if self.degenerate_tets.size:  # a flat tet has no side
            flat = np.zeros(len(self.tets), dtype=bool)
            flat[self.degenerate_tets] = True
            same &= ~(flat[h0 // 4] | flat[h1 // 4])
        same = np.flatnonzero(same)
        if same.size:
            raise MeshInputError(
                f"{self.name}: {same.size} faces have both their tets on the same side "
                f"(overlapping tets; tet pairs "
                + ", ".join(f"({a}, {b})" for a, b in zip(h0[same[:SHOW_IDS]] // 4, h1[same[:SHOW_IDS]] // 4))
                + (", ...)" if same.size > SHOW_IDS else ")")
            )
        nb = np.full(4 * len(self.tets), -1, dtype=np.int64)
        nb[h0], nb[h1] = h1 // 4, h0 // 4
        #: what validation found and every later user needs: face neighbours, and the
        #: boundary half-faces in face order (the order of :attr:`boundary_faces`)
        self._adjacency = {"tet_neighbors": nb.reshape(-1, 4),
                           "boundary_half": order[ptr[np.flatnonzero(counts == 1)]]}
        if manifold_boundary == "error":
            nme = self.nonmanifold_boundary_edges
            if len(nme):
                raise MeshInputError(
                    f"{self.name}: {len(nme)} non-manifold boundary edges (more than two "
                    f"boundary faces; edges "
                    + ", ".join(f"({a}, {b})" for a, b in nme[:SHOW_IDS])
                    + (", ...)" if len(nme) > SHOW_IDS else ")")
                    + "; pass manifold_boundary='allow' to keep them"
                )
            nmv = self.nonmanifold_boundary_vertices
            if len(nmv):
                raise MeshInputError(
                    f"{self.name}: {len(nmv)} non-manifold boundary vertices (their boundary "
                    f"faces form several fans; point ids {first_ids(nmv)}); "
                    "pass manifold_boundary='allow' to keep them"
                )


def warn_fixed(mesh: TetMesh, stacklevel: int = 3) -> None:
    """Warn (one UserWarning) about tets reoriented and points dropped while building ``mesh``.

    ``stacklevel`` (default 3) is passed to :func:`warnings.warn`, counted from here.
    """
    parts = []
    if mesh.flipped_tets.size:
        parts.append(f"reordered {mesh.flipped_tets.size} tets listed in the other vertex order")
    if mesh.inverted_tets.size:
        parts.append(f"kept {mesh.inverted_tets.size} tets inverted by their positions (a tangled mesh; "
                     f"tet ids {first_ids(mesh.inverted_tets)}; improve_tet_mesh untangles them)")
    if mesh.unreferenced_points.size and (mesh.point_map < 0).any():
        parts.append(f"dropped {mesh.unreferenced_points.size} unreferenced points")
    if parts:
        warnings.warn(f"{mesh.name}: " + " and ".join(parts), stacklevel=stacklevel)

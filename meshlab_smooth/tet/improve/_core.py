"""Mutable tetrahedral mesh in flat arrays for O(1) local updates.

The improvement operations (smoothing, flips, edge removal, node insertion and
contraction) work on a :class:`WorkMesh`: points ``P`` (pcap, 3), tets ``T``
(tcap, 4) and face neighbours ``N`` (tcap, 4) (``N[t, i]`` is the tet across the
face opposite local vertex ``i``, -1 on the boundary), one incident tet per
vertex ``VT``, vertex classes ``VF``, the cached quality ``Q`` of every tet, and a
free list of tet slots. Every topological change is one call of
:func:`replace_cavity`, which swaps a set of tets for another set filling the same
region: it matches the new faces against each other and against the outer faces
of the old set *before* it writes anything, so a change either happens whole or
not at all, never adds or removes a boundary face, and keeps every interior face
shared by exactly two tets. Slots are reused, so a change costs O(size of the
cavity), independent of the mesh size.

Orientation convention (as :mod:`meshlab_smooth.tet.mesh`): a tet (a, b, c, d)
is valid iff det[b-a, c-a, d-a] > 0 by the exact ``orient3d``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from meshlab_smooth.errors import MeshInputError, first_ids
from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.topology import curve_neighbors
from meshlab_smooth.tet.improve._kernels import F1, I1, I2, QUALITY_CODES, signature, tet_quality
from meshlab_smooth.tet.mesh import TetMesh

# vertex classes (VF)
V_INTERIOR = 0
V_SURFACE = 1   # boundary vertex that may slide on its (planar) boundary fan
V_FEATURE = 2   # on a feature curve: slides along it
V_FIXED = 3     # corner, or any boundary vertex in frozen (and surface) mode

#: what the boundary may do (:class:`WorkMesh`)
BOUNDARY_MODES = ("frozen", "slide", "surface")
#: the combined pipeline's (``improve_tet_mesh``): also the boundary remeshed and the mesh rebuilt
IMPROVE_BOUNDARY_MODES = (*BOUNDARY_MODES, "remesh")
#: the modes only the combined pipeline runs (the boundary moving within a distance bound)
PIPELINE_ONLY_MODES = ("surface", "remesh")
# boundary kinds in surface mode (WorkMesh.BK)
B_INTERIOR = 0
B_SURFACE = 1  # moves on the input boundary surface
B_CURVE = 2    # on a feature curve: moves along it
B_CORNER = 3   # fixed


def check_boundary_mode(boundary: str, who: str | None = None, modes: tuple = BOUNDARY_MODES) -> None:
    """Refuse a ``boundary`` that is not one of ``modes`` (default :data:`BOUNDARY_MODES`, the work
    mesh's; :data:`IMPROVE_BOUNDARY_MODES` for the combined pipeline), or, for ``who`` (a function
    whose boundary is frozen or slides), the modes only the combined pipeline runs."""
    if who is not None and boundary in PIPELINE_ONLY_MODES:
        raise MeshInputError(f"{who}: boundary={boundary!r} (the boundary moving within a distance bound) is a mode "
                             "of improve_tet_mesh; here the boundary is 'frozen' or 'slide'")
    if boundary not in modes:
        raise MeshInputError(f"boundary must be one of {modes}, got {boundary!r}")


class BoundaryArrays(NamedTuple):
    """The surface mode's per-vertex boundary state as the kernels read it (one argument)."""

    BK: np.ndarray    #: (pcap,) int8 boundary kind (B_*)
    CV: np.ndarray    #: (pcap, 2) a curve vertex's two neighbours along its curve (-1: none)
    feet: np.ndarray  #: (pcap,) the input boundary face under every boundary vertex
    segs: np.ndarray  #: (pcap,) the input curve segment under every curve vertex
    size: np.ndarray  #: (pcap,) local boundary edge length (the median of the input's at a vertex)

# counters (cnt)
C_NPTS = 0    # points in use
C_HIGH = 1    # tet slots ever used (high-water mark)
C_NFREE = 2   # free tet slots on the free list
C_STAMP = 3   # visit stamp for MARK

#: largest cavity (old or new tets) one replace_cavity call handles
MAX_CAVITY = 256
#: largest vertex star gathered
MAX_STAR = 1024


@kernel(inline="always")
def local_index(T, t, v):
    """Local index of vertex v in tet t, or -1."""
    for i in range(4):
        if T[t, i] == v:
            return i
    return -1


@kernel(inline="always")
def neighbor_index(N, u, t):
    """Local face index j of tet u with N[u, j] == t, or -1."""
    for j in range(4):
        if N[u, j] == t:
            return j
    return -1


@kernel
def new_stamp(MARK, cnt):
    """A fresh visit stamp (MARK entries equal to it mean 'visited')."""
    cnt[C_STAMP] += 1
    if cnt[C_STAMP] > 2**62:
        MARK[:] = 0
        cnt[C_STAMP] = 1
    return cnt[C_STAMP]


@kernel
def gather_star(v, T, N, VT, MARK, cnt, out):
    """Tets incident to vertex v into ``out``; returns their count (-1 if > len(out))."""
    t0 = VT[v]
    if t0 < 0 or local_index(T, t0, v) < 0:
        return 0
    stamp = new_stamp(MARK, cnt)
    out[0] = t0
    MARK[t0] = stamp
    n = 1
    k = 0
    while k < n:
        t = out[k]
        k += 1
        for i in range(4):
            if T[t, i] == v:
                continue
            u = N[t, i]  # faces opposite the other vertices contain v
            if u >= 0 and MARK[u] != stamp:
                if n >= out.shape[0]:
                    return -1
                MARK[u] = stamp
                out[n] = u
                n += 1
    return n


@kernel
def even_pair(T, t, a, b):
    """(x, y) such that (a, b, x, y) is an even permutation of tet t."""
    ia = local_index(T, t, a)
    ib = local_index(T, t, b)
    ix = -1
    iy = -1
    for i in range(4):
        if i != ia and i != ib:
            if ix < 0:
                ix = i
            else:
                iy = i
    perm = (ia, ib, ix, iy)
    inv = 0
    for i in range(4):
        for j in range(i + 1, 4):
            if perm[i] > perm[j]:
                inv += 1
    if inv % 2 == 0:
        return T[t, ix], T[t, iy]
    return T[t, iy], T[t, ix]


@kernel
def edge_ring(a, b, t0, T, N, ring_v, ring_t):
    """Tets around edge (a, b) starting at tet t0 (which contains a and b).

    Fills ``ring_t[i]`` with the tets and ``ring_v`` with the ring vertices so that
    tet ``ring_t[i]`` is (a, b, ring_v[i], ring_v[i+1]) positively. Returns n > 0
    for a closed ring of n tets (interior edge), -n for an open ring (boundary
    edge, n tets, n + 1 ring vertices), 0 if longer than the buffers.
    """
    cap = ring_t.shape[0]
    # walk backwards first so that an open ring starts at its boundary end
    t = t0
    for _ in range(cap + 2):
        x, y = even_pair(T, t, a, b)
        prev = N[t, local_index(T, t, y)]  # across face (a, b, x)
        if prev < 0 or prev == t0:
            break
        t = prev
    start = t
    n = 0
    t = start
    while True:
        if n >= cap or n + 1 >= ring_v.shape[0]:
            return 0
        x, y = even_pair(T, t, a, b)
        ring_t[n] = t
        ring_v[n] = x
        n += 1
        nxt = N[t, local_index(T, t, x)]  # across face (a, b, y)
        if nxt == start:
            return n
        if nxt < 0:
            ring_v[n] = y
            return -n
        t = nxt


@kernel
def find_edge_tet(a, b, T, N, VT, MARK, cnt, buf):
    """A tet containing both a and b, or -1."""
    ns = gather_star(a, T, N, VT, MARK, cnt, buf)
    for k in range(ns):
        if local_index(T, buf[k], b) >= 0:
            return buf[k]
    return -1


@kernel
def _sorted3(x, y, z):
    if x > y:
        x, y = y, x
    if y > z:
        y, z = z, y
    if x > y:
        x, y = y, x
    return x, y, z


_LF = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))


@kernel(inline="always")
def outward_face(T, t, i):
    """The face of tet t opposite local vertex i, ordered so that its normal points away from
    that vertex (out of the mesh for a boundary face of a positive tet)."""
    lf = _LF[i]
    return T[t, lf[0]], T[t, lf[1]], T[t, lf[2]]


@kernel
def face_parity(x0, x1, x2, x3, i):
    """Parity of the outward-oriented face opposite local vertex i of tet
    (x0, x1, x2, x3): two positive tets sharing a face lie on opposite sides iff
    their parities differ."""
    xs = (x0, x1, x2, x3)
    lf = _LF[i]
    a = xs[lf[0]]
    b = xs[lf[1]]
    c = xs[lf[2]]
    return ((a > b) + (a > c) + (b > c)) % 2


@kernel
def free_capacity(T, cnt):
    return cnt[C_NFREE] + (T.shape[0] - cnt[C_HIGH])


@kernel
def best_subtrees(nn, child, stop, entry, val):  # pragma: no cover - compiled
    """The dynamic program of Shewchuk's cavity and face-removal searches, bottom up: nodes
    ``0..nn-1`` of a tree (children after their parents), each with slots; slot ``i`` of node ``k``
    (not ``entry[k]``, the slot its parent is across; -1 at the root) either stops there, with the
    quality ``stop[k, i]`` of the tet that closes it, or grows into ``child[k, i]`` (-1: none),
    whichever gives the better worst quality. ``val[k]`` receives the best worst quality of node
    ``k``'s subtree; the caller then grows slot ``i`` exactly where ``val[child[k, i]] > stop[k, i]``."""
    for k in range(nn - 1, -1, -1):
        worst = np.inf
        for i in range(child.shape[1]):
            if i == entry[k]:
                continue
            f = stop[k, i]
            c = child[k, i]
            if c >= 0 and val[c] > f:
                f = val[c]
            if f < worst:
                worst = f
        val[k] = worst


@kernel
def chosen_subtree(child, stop, entry, val, out):  # pragma: no cover - compiled
    """After :func:`best_subtrees`: the nodes of the best subtree of node 0 (a slot grows where its
    child's value beats its stop quality) into ``out`` (root first, each node before its children);
    returns their count."""
    stack = np.empty(out.shape[0], np.int64)
    stack[0] = 0
    ns = 1
    nc = 0
    while ns > 0:
        ns -= 1
        k = stack[ns]
        out[nc] = k
        nc += 1
        for i in range(child.shape[1]):
            c = child[k, i]
            if i != entry[k] and c >= 0 and val[c] > stop[k, i]:
                stack[ns] = c
                ns += 1
    return nc


@kernel(signature("int64", I2, I2, I1, F1, I1, I1, I1, I1, "int64", I2, "int64", F1, I1, "boolean"))
def replace_cavity(T, N, VT, Q, FREE, MARK, cnt, old, nold, new, nnew, newq, slots_out, bchange):
    """Replace tets ``old[:nold]`` by the tets ``new[:nnew]`` (rows of vertex ids,
    positively oriented, qualities ``newq``); the slots of the new tets are
    written to ``slots_out``. With ``bchange`` (boundary 2-2 flips only) new faces
    matching nothing become boundary faces and old boundary faces may vanish;
    the caller must have checked that the boundary surface keeps its shape.

    Returns 1 on success, 0 if the new tets do not fill the same cavity
    (unmatched or over-matched face: nothing is changed), 2 if the tet arrays
    are full (nothing is changed; grow and retry).
    """
    if nold > MAX_CAVITY or nnew > MAX_CAVITY:
        return 0
    stamp = new_stamp(MARK, cnt)
    for k in range(nold):
        MARK[old[k]] = stamp
    # outer faces of the cavity
    nof = 0
    of_key = np.empty((4 * nold, 3), dtype=np.int64)
    of_nb = np.empty(4 * nold, dtype=np.int64)
    of_j = np.empty(4 * nold, dtype=np.int64)
    of_used = np.zeros(4 * nold, dtype=np.bool_)
    for k in range(nold):
        o = old[k]
        for i in range(4):
            u = N[o, i]
            if u >= 0 and MARK[u] == stamp:
                continue
            f0 = T[o, (i + 1) % 4]
            f1 = T[o, (i + 2) % 4]
            f2 = T[o, (i + 3) % 4]
            s0, s1, s2 = _sorted3(f0, f1, f2)
            of_key[nof, 0] = s0
            of_key[nof, 1] = s1
            of_key[nof, 2] = s2
            of_nb[nof] = u
            of_j[nof] = neighbor_index(N, u, o) if u >= 0 else -1
            nof += 1
    # match the faces of the new tets
    nk = np.empty((nnew, 4, 3), dtype=np.int64)
    for s in range(nnew):
        for i in range(4):
            s0, s1, s2 = _sorted3(new[s, (i + 1) % 4], new[s, (i + 2) % 4], new[s, (i + 3) % 4])
            nk[s, i, 0] = s0
            nk[s, i, 1] = s1
            nk[s, i, 2] = s2
    NN = np.full((nnew, 4), -3, dtype=np.int64)  # >= 0: new index; <= -10: outer face
    for s in range(nnew):
        for i in range(4):
            if NN[s, i] != -3:
                continue
            found = -1
            for r in range(s + 1, nnew):
                for j in range(4):
                    if (nk[r, j, 0] == nk[s, i, 0] and nk[r, j, 1] == nk[s, i, 1]
                            and nk[r, j, 2] == nk[s, i, 2]):
                        if found >= 0 or NN[r, j] != -3:
                            return 0
                        if face_parity(new[s, 0], new[s, 1], new[s, 2], new[s, 3], i) == face_parity(
                                new[r, 0], new[r, 1], new[r, 2], new[r, 3], j):
                            return 0  # both tets on the same side: overlap
                        found = r * 4 + j
            if found >= 0:
                NN[s, i] = found // 4
                NN[found // 4, found % 4] = s
                continue
            for f in range(nof):
                if (of_key[f, 0] == nk[s, i, 0] and of_key[f, 1] == nk[s, i, 1]
                        and of_key[f, 2] == nk[s, i, 2]):
                    if of_used[f]:
                        return 0
                    u = of_nb[f]
                    if u >= 0 and face_parity(new[s, 0], new[s, 1], new[s, 2], new[s, 3], i) == face_parity(
                            T[u, 0], T[u, 1], T[u, 2], T[u, 3], of_j[f]):
                        return 0
                    of_used[f] = True
                    found = f
                    break
            if found < 0:
                if not bchange:
                    return 0
                NN[s, i] = -1
                continue
            NN[s, i] = -10 - found
    for f in range(nof):
        if not of_used[f] and not (bchange and of_nb[f] < 0):
            return 0
    if nnew - nold > free_capacity(T, cnt):
        return 2
    # commit: reuse the old slots, then free-list / fresh ones
    slot = np.empty(nnew, dtype=np.int64)
    for s in range(nnew):
        if s < nold:
            slot[s] = old[s]
        elif cnt[C_NFREE] > 0:
            cnt[C_NFREE] -= 1
            slot[s] = FREE[cnt[C_NFREE]]
        else:
            slot[s] = cnt[C_HIGH]
            cnt[C_HIGH] += 1
    for k in range(nnew, nold):
        o = old[k]
        for i in range(4):
            VT[T[o, i]] = -1 if VT[T[o, i]] == o else VT[T[o, i]]
            T[o, i] = -1
            N[o, i] = -1
        Q[o] = np.inf
        FREE[cnt[C_NFREE]] = o
        cnt[C_NFREE] += 1
    for s in range(nnew):
        t = slot[s]
        slots_out[s] = t
        for i in range(4):
            T[t, i] = new[s, i]
        Q[t] = newq[s]
    for s in range(nnew):
        t = slot[s]
        for i in range(4):
            r = NN[s, i]
            if r >= 0:
                N[t, i] = slot[r]
            elif r == -1:
                N[t, i] = -1
            else:
                f = -10 - r
                u = of_nb[f]
                N[t, i] = u
                if u >= 0:
                    N[u, of_j[f]] = t
            VT[T[t, i]] = t
    return 1


@kernel
def all_qualities(P, T, Q, high, qm):
    for t in range(high):
        if T[t, 0] >= 0:
            Q[t] = tet_quality(P, T[t, 0], T[t, 1], T[t, 2], T[t, 3], qm)
        else:
            Q[t] = np.inf


def median_edge_length(points: np.ndarray, edges: np.ndarray, n: int) -> np.ndarray:
    """(n,) the median length of the ``edges`` (k, 2) at every point (inf at a point on none): a
    local size that one long edge at a vertex does not move."""
    length = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    v, L = np.r_[edges[:, 0], edges[:, 1]], np.r_[length, length]
    order = np.lexsort((L, v))
    v, L = v[order], L[order]
    counts = np.bincount(v, minlength=n)
    start = np.cumsum(counts) - counts
    out = np.full(n, np.inf)
    has = counts > 0
    out[has] = L[start[has] + (counts[has] - 1) // 2]
    return out


class WorkMesh:
    """A :class:`TetMesh` unpacked into growable flat arrays.

    Parameters
    ----------
    tet : TetMesh
        The input (not modified).
    quality : {"min_dihedral", "solid_angle", "combined", "radius_ratio"}, default "combined"
        Measure cached in ``Q`` and driving every quality decision.
    boundary : {"frozen", "slide", "surface"}, default "frozen"
        "frozen": boundary vertices fixed (boundary triangles unchanged);
        "slide": boundary vertices may slide on planar parts of the boundary and
        along straight feature curves, corners fixed;
        "surface": boundary vertices move on the input boundary surface and along its
        feature curves, boundary edges flip, within ``max_distance`` of the input
        (:mod:`~meshlab_smooth.tet.improve.boundary_surface`: the kinds ``BK``, the input
        ``surface``, the input faces ``feet`` and curve segments ``segs`` under the
        vertices); ``VF`` marks them fixed, so the other operations keep them.
    feature_angle : float, default 30.0
        Boundary edges whose faces meet at more than this (degrees) are features
        (slide and surface modes); vertices on more than two feature edges are corners, and in
        the slide mode those on one too (in the surface mode a curve's end moves on the surface).
    spare : float, default 1.0
        Extra capacity (as a fraction of the input size) for inserted tets/points.
    max_distance : float, optional
        Surface mode: the largest distance (absolute) of a changed boundary triangle from
        the input boundary, both ways; None: no bound.
    """

    def __init__(self, tet: TetMesh, quality: str = "combined", boundary: str = "frozen",
                 feature_angle: float = 30.0, spare: float = 1.0, max_distance: float | None = None):
        if not isinstance(tet, TetMesh):
            raise MeshInputError(f"expected a TetMesh, got {type(tet).__name__}")
        if quality not in QUALITY_CODES:
            raise MeshInputError(f"quality must be one of {sorted(QUALITY_CODES)}, got {quality!r}")
        check_boundary_mode(boundary)
        inverted = tet.orientation() < 0
        if inverted.any():
            raise MeshInputError(
                f"{tet.name}: {int(inverted.sum())} tets are inverted by their positions (a tangled mesh; tet ids "
                f"{first_ids(np.flatnonzero(inverted))}): untangle it first (improve_tet_mesh does, or "
                "meshlab_smooth.tet.untangle.untangle_tet_mesh)")
        self.name = tet.name
        self.quality = quality
        self.qm = QUALITY_CODES[quality]
        self.boundary = boundary
        n, m = tet.n_points, tet.n_tets
        pcap = int(n * (1 + spare)) + 64
        tcap = int(m * (1 + 2 * spare)) + 256
        self.P = np.zeros((pcap, 3))
        self.P[:n] = tet.points
        self.T = np.full((tcap, 4), -1, dtype=np.int64)
        self.T[:m] = tet.tets
        self.N = np.full((tcap, 4), -1, dtype=np.int64)
        self.N[:m] = tet.tet_neighbors
        self.VT = np.full(pcap, -1, dtype=np.int64)
        self.VT[tet.tets.ravel()] = np.repeat(np.arange(m), 4)
        self.VF = np.zeros(pcap, dtype=np.int8)
        bnd = tet.boundary_vertex_mask
        # boundary kinds of the surface mode (all interior in the others)
        self.BK = np.zeros(pcap, dtype=np.int8)
        self.surface = None
        self.max_distance = None if max_distance is None else float(max_distance)
        if boundary == "frozen":
            self.VF[:n][bnd] = V_FIXED
        else:
            fe = tet.feature_edges(feature_angle)
            deg = np.bincount(fe.ravel(), minlength=n) if len(fe) else np.zeros(n, np.int64)
            # the end of a curve (one feature edge) is where a crease fades out, not a point of the
            # shape: in the surface mode it moves on the input surface as the boundary around it,
            # within the distance bound (held fixed, such ends pinned blub's worst tets: 14.2 deg
            # -> 18.2). Junctions of three or more feature edges stay
            corner = deg > 2
            if boundary == "surface":
                deg[deg == 1] = 0
            else:
                corner |= deg == 1
            corner[tet.nonmanifold_boundary_vertices] = True
            if boundary == "slide":
                self.VF[:n][bnd] = V_SURFACE
                self.VF[:n][deg == 2] = V_FEATURE
                self.VF[:n][corner] = V_FIXED
            else:
                self.VF[:n][bnd] = V_FIXED
                self.BK[:n][bnd] = B_SURFACE
                self.BK[:n][deg == 2] = B_CURVE
                self.BK[:n][corner] = B_CORNER
                self.surface = InputSurface(tet.points, tet.boundary_faces, curve_edges=fe,
                                            curve_through=(deg == 2) & ~corner)
        self.feet = np.full(pcap, -1, dtype=np.int64)
        self.segs = np.full(pcap, -1, dtype=np.int64)
        self.CV = np.full((pcap, 2), -1, dtype=np.int64)
        self.size = np.full(pcap, np.inf)
        if self.surface is not None:
            self.size[:n] = median_edge_length(tet.points, tet.boundary_edges, n)
            self.feet[:n] = self.surface.initial_feet()
            self.segs[:n] = self.surface.initial_segments()
            curve = self.BK[:n] == B_CURVE
            ends = np.asarray(fe, np.int64).reshape(-1, 2)
            first, second, _ = curve_neighbors(ends[:, 0], ends[:, 1], n)
            self.CV[:n][curve] = np.c_[first, second][curve]
        self.Q = np.full(tcap, np.inf)
        self.FREE = np.zeros(tcap, dtype=np.int64)
        self.MARK = np.zeros(tcap, dtype=np.int64)
        self.cnt = np.array([n, m, 0, 0], dtype=np.int64)
        self.source = tet.source
        all_qualities(self.P, self.T, self.Q, m, self.qm)

    # --------------------------------------------------------------- capacity
    def ensure(self, n_tets: int, n_points: int = 0) -> None:
        """Grow the arrays so that ``n_tets`` more tets and ``n_points`` more points fit."""
        if free_capacity(self.T, self.cnt) < n_tets:
            extra = max(n_tets, len(self.T) // 2)
            self.T = np.concatenate([self.T, np.full((extra, 4), -1, np.int64)])
            self.N = np.concatenate([self.N, np.full((extra, 4), -1, np.int64)])
            self.Q = np.concatenate([self.Q, np.full(extra, np.inf)])
            self.FREE = np.concatenate([self.FREE, np.zeros(extra, np.int64)])
            self.MARK = np.concatenate([self.MARK, np.zeros(extra, np.int64)])
        if len(self.P) - self.cnt[C_NPTS] < n_points:
            extra = max(n_points, len(self.P) // 2)
            self.P = np.concatenate([self.P, np.zeros((extra, 3))])
            self.VT = np.concatenate([self.VT, np.full(extra, -1, np.int64)])
            self.VF = np.concatenate([self.VF, np.zeros(extra, np.int8)])
            self.BK = np.concatenate([self.BK, np.zeros(extra, np.int8)])
            self.feet = np.concatenate([self.feet, np.full(extra, -1, np.int64)])
            self.segs = np.concatenate([self.segs, np.full(extra, -1, np.int64)])
            self.CV = np.concatenate([self.CV, np.full((extra, 2), -1, np.int64)])
            self.size = np.concatenate([self.size, np.full(extra, np.inf)])

    @property
    def arrays(self):
        """(P, T, N, VT, VF, Q, FREE, MARK, cnt): the arguments of the kernels."""
        return self.P, self.T, self.N, self.VT, self.VF, self.Q, self.FREE, self.MARK, self.cnt

    @property
    def boundary_arrays(self) -> BoundaryArrays:
        """The surface mode's boundary state (:class:`BoundaryArrays`) of the current arrays."""
        return BoundaryArrays(self.BK, self.CV, self.feet, self.segs, self.size)

    # --------------------------------------------------------------- queries
    @property
    def high(self) -> int:
        return int(self.cnt[C_HIGH])

    def alive(self) -> np.ndarray:
        """Slot ids of the tets in use."""
        return np.flatnonzero(self.T[: self.high, 0] >= 0)

    @property
    def n_tets(self) -> int:
        return self.high - int(self.cnt[C_NFREE])

    def min_quality(self) -> float:
        q = self.Q[: self.high]
        return float(q[self.T[: self.high, 0] >= 0].min())

    def bad_mask(self, threshold: float) -> np.ndarray:
        """(high,) bool: the live tets below ``threshold``."""
        high = self.high
        return (self.Q[:high] < threshold) & (self.T[:high, 0] >= 0)

    def bad_sorted(self, threshold: float, touching: np.ndarray | None = None) -> np.ndarray:
        """The live tets below ``threshold`` (with a vertex in ``touching``, point ids, if given),
        worst first."""
        mask = self.bad_mask(threshold)
        if touching is not None:
            mark = np.zeros(self.P.shape[0], dtype=bool)
            mark[touching] = True
            mask &= mark[np.maximum(self.T[: self.high], 0)].any(axis=1)
        ids = np.flatnonzero(mask)
        return ids[np.argsort(self.Q[ids], kind="stable")]

    def sweep_passes(self, sweep, threshold: float, max_passes: int, *args) -> tuple[int, int]:
        """Run ``sweep(*arrays, tets, *args)`` over the tets below ``threshold`` (worst first), pass after
        pass until one changes nothing or ``max_passes``; a sweep that reports the arrays full is
        run again on grown arrays. Returns (changes, passes)."""
        total = passes = 0
        for _ in range(max_passes):
            passes += 1
            ids = self.bad_sorted(threshold)
            while True:
                n, full = sweep(*self.arrays, ids, *args)
                total += n
                if not full:
                    break
                self.ensure(len(self.T) // 2)
            if n == 0:
                break
        return total, passes

    def to_tetmesh(self, name: str | None = None, release: bool = False) -> TetMesh:
        """Compact into a new, validated :class:`TetMesh` (unused points dropped).

        ``release`` (default False): the work arrays are given up before the new mesh is
        validated (the work mesh is then empty), so that the two do not coexist: a caller
        that is done with the work mesh halves its peak memory at the end.
        """
        alive = self.alive()
        tets = self.T[alive]
        del alive
        npts = int(self.cnt[C_NPTS])
        used = np.zeros(npts, dtype=bool)
        used[tets.ravel()] = True
        # the input's points keep their ids (dropped ones leave no gap only at the end)
        pmap = np.full(npts, -1, dtype=np.int64)
        pmap[used] = np.arange(int(used.sum()))
        points, tets = self.P[:npts][used], pmap[tets]
        del used, pmap
        if release:
            self.release()
        return TetMesh(points, tets, orient="reject", name=name or self.name, source=None)

    #: the arrays :meth:`state` copies (every one that a change writes)
    STATE = ("P", "T", "N", "VT", "VF", "Q", "FREE", "MARK", "cnt", "BK", "CV", "feet", "segs", "size")

    def state(self) -> dict:
        """A copy of the mesh as it is now, for :meth:`restore`."""
        return {k: getattr(self, k).copy() for k in self.STATE}

    def restore(self, state: dict) -> None:
        """Go back to a :meth:`state` (the arrays are the copies: do not restore one twice)."""
        for k in self.STATE:
            setattr(self, k, state[k])

    def release(self) -> None:
        """Drop the work arrays (the work mesh is empty afterwards)."""
        for k in self.STATE:
            if k != "cnt":
                a = getattr(self, k)
                setattr(self, k, np.zeros((0,) + a.shape[1:], a.dtype))
        self.surface = None
        self.cnt[:] = 0

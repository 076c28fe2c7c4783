"""Topology-changing operators on a triangle surface: edge split and edge collapse.

They edit the face adjacency of :mod:`meshlab_smooth.surface.topology` (``F``, ``N``,
``vf``, ``locked``) in place, in arrays with spare rows (:class:`EditableMesh`), so that a
remesher splits and collapses many edges in one compiled loop and compacts once at the end
(:func:`compact`). Flips (:mod:`meshlab_smooth.flips.surface_flip`) run on the same arrays.

* :func:`split_edge_nb` puts a new vertex on an edge (at a position the caller chooses: on the
  input surface, or exactly on a feature curve) and splits the one or two faces of the edge in
  two. It never fails except when the spare rows are used up.
* :func:`collapse_edge_nb` removes one end of an edge by merging it into the other, which moves
  to a given position. It is refused (the mesh is left as it was) unless it keeps
  the surface a manifold of the same topology: the **link condition** (the vertices adjacent to
  both ends are exactly the edge's opposite vertices), no interior edge between two boundary
  vertices (it would pinch the boundary), no opposite vertex of valence 3 (a tetrahedron-like
  cap would fold into a double face) and no face left without neighbours; and unless every face
  that changes stays usable by :func:`meshlab_smooth.surface.geometry.move_breaks_face` (not
  nearly degenerate, not inverted, within the given angle of its reference normal).

Feature and boundary rules (which vertex may go, which edge may collapse) are the caller's: the
operators keep ``locked`` on the edges that survive (a collapsed face's two other edges merge into
one, locked if either was).

References: H. Hoppe, T. DeRose, T. Duchamp, J. McDonald, W. Stuetzle, "Mesh optimization",
SIGGRAPH 1993 (edge collapse, split and swap as the three operators of surface remeshing); T. K.
Dey, H. Edelsbrunner, S. Guha, D. V. Nekhayev, "Topology preserving edge contraction", 1999 (the
link condition).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.geometry import move_breaks_face
from meshlab_smooth.surface.topology import append_unique_nb, local_index, replace_neighbor_nb, star_nb

#: ``vf`` value of a vertex that a collapse removed (``-1`` stays "unreferenced from the start")
REMOVED = -2
#: longest star walked (faces around one vertex); a larger star refuses the collapse
MAX_STAR = 256


class EditableMesh(NamedTuple):
    """A triangle surface with spare rows, edited in place by the operators (one argument).

    Rows past ``cnt`` are spare; a removed face has ``F[f, 0] == -1``, a removed vertex
    ``vf[v] == REMOVED``."""

    V: np.ndarray  #: (capacity_v, 3) float64 positions
    F: np.ndarray  #: (capacity_f, 3) int64 faces
    N: np.ndarray  #: (capacity_f, 3) int64 face across each half-edge (-1: boundary)
    vf: np.ndarray  #: (capacity_v,) int64 one face at every vertex
    locked: np.ndarray  #: (capacity_f, 3) bool half-edges on feature or other kept edges
    RN: np.ndarray  #: (capacity_f, 3) unit reference normal of every face (the input's)
    origin: np.ndarray  #: (capacity_f,) int64 input face every face descends from
    cnt: np.ndarray  #: (2,) int64 vertices and faces in use (including removed ones)


def editable_mesh(V, F, N, vf, locked, RN, spare_vertices: int, spare_faces: int | None = None) -> EditableMesh:
    """Copy a mesh and its adjacency into an :class:`EditableMesh` with spare rows.

    Parameters
    ----------
    V, F, N, vf, locked, RN : arrays
        Positions (n, 3), faces (m, 3), their adjacency (:class:`~meshlab_smooth.surface.topology.Topology`),
        locked half-edges (m, 3) bool and unit reference normals (m, 3).
    spare_vertices : int
        Rows for new vertices (each split adds one).
    spare_faces : int or None, default None
        Rows for new faces; None: twice ``spare_vertices`` (a split adds at most two).
    """
    n, m = V.shape[0], F.shape[0]
    sv = max(int(spare_vertices), 0)
    sf = 2 * sv if spare_faces is None else max(int(spare_faces), 0)
    return EditableMesh(
        V=grown_rows(np.asarray(V, np.float64), sv, 0.0),
        F=grown_rows(np.asarray(F, np.int64), sf, -1),
        N=grown_rows(np.asarray(N, np.int64), sf, -1),
        vf=grown_rows(np.asarray(vf, np.int64), sv, -1),
        locked=grown_rows(np.asarray(locked, bool), sf, False),
        RN=grown_rows(np.asarray(RN, np.float64), sf, 0.0),
        origin=grown_rows(np.arange(m, dtype=np.int64), sf, -1),
        cnt=np.array([n, m], np.int64),
    )


def grown_rows(a: np.ndarray, rows: int, fill) -> np.ndarray:
    """A copy of ``a`` with ``rows`` spare rows set to ``fill`` at the end (same dtype): the
    per-vertex and per-face arrays that travel with an :class:`EditableMesh`."""
    out = np.full((a.shape[0] + rows,) + a.shape[1:], fill, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


def more_rows(M: EditableMesh, spare_vertices: int) -> EditableMesh:
    """A copy of ``M`` with ``spare_vertices`` more vertex rows and twice as many more face rows
    (the mesh in use unchanged): when a pass ran out of spare rows."""
    sv = max(int(spare_vertices), 0)
    return EditableMesh(V=grown_rows(M.V, sv, 0.0), F=grown_rows(M.F, 2 * sv, -1), N=grown_rows(M.N, 2 * sv, -1),
                        vf=grown_rows(M.vf, sv, -1), locked=grown_rows(M.locked, 2 * sv, False),
                        RN=grown_rows(M.RN, 2 * sv, 0.0), origin=grown_rows(M.origin, 2 * sv, -1), cnt=M.cnt.copy())


class CompactMesh(NamedTuple):
    """The live part of an :class:`EditableMesh`, renumbered (:func:`compact`)."""

    V: np.ndarray  #: (n, 3) positions
    F: np.ndarray  #: (m, 3) faces
    N: np.ndarray  #: (m, 3) face across each half-edge, in the new numbering (-1: boundary)
    locked: np.ndarray  #: (m, 3) bool
    RN: np.ndarray  #: (m, 3) reference normals
    origin: np.ndarray  #: (m,) input face each face descends from
    vertex_source: np.ndarray  #: (n,) row of ``M.V`` of each vertex (input vertices first, in order)
    face_source: np.ndarray  #: (m,) row of ``M.F`` of each face


def compact(M: EditableMesh) -> CompactMesh:
    """The live mesh of ``M``, renumbered: removed faces and vertices dropped, order kept."""
    nv, nf = int(M.cnt[0]), int(M.cnt[1])
    live_f = np.nonzero(M.F[:nf, 0] >= 0)[0]
    keep_v = np.nonzero(M.vf[:nv] != REMOVED)[0]
    new_v = np.full(nv, -1, np.int64)
    new_v[keep_v] = np.arange(keep_v.size)
    new_f = np.full(nf + 1, -1, np.int64)  # the extra last entry maps -1 to -1
    new_f[live_f] = np.arange(live_f.size)
    return CompactMesh(M.V[keep_v].copy(), new_v[M.F[live_f]], new_f[M.N[live_f]], M.locked[live_f].copy(),
                       M.RN[live_f].copy(), M.origin[live_f].copy(), keep_v, live_f)


@kernel
def _other(F, f, u, w):  # pragma: no cover - compiled
    """The vertex of face ``f`` that is neither ``u`` nor ``w``."""
    for k in range(3):
        x = F[f, k]
        if x != u and x != w:
            return x
    return -1


@kernel
def _set_locked(F, locked, h, u, w, value):  # pragma: no cover - compiled
    """Set the lock of half-edge ``u -> w`` of face ``h`` (nothing if ``h`` is -1)."""
    if h < 0:
        return
    for p in range(3):
        if F[h, p] == u and F[h, (p + 1) % 3] == w:
            locked[h, p] = value
            return


@kernel
def _split_half_nb(M, f, i, m, new, twin_first, twin_second, lock):  # pragma: no cover - compiled
    """Face ``f = (u, w, o)`` from slot ``i``, split at vertex ``m`` of edge u-w: ``f`` becomes
    ``(u, m, o)`` and row ``new`` ``(m, w, o)``; ``twin_first`` / ``twin_second`` are the faces
    across u-m and m-w, ``lock`` the lock of both halves."""
    F, N, locked, RN, origin, vf = M.F, M.N, M.locked, M.RN, M.origin, M.vf
    i1, i2 = (i + 1) % 3, (i + 2) % 3
    u, w, o = F[f, i], F[f, i1], F[f, i2]
    h_wo, h_ou = N[f, i1], N[f, i2]
    l_wo, l_ou = locked[f, i1], locked[f, i2]
    F[f, 0], F[f, 1], F[f, 2] = u, m, o
    N[f, 0], N[f, 1], N[f, 2] = twin_first, new, h_ou
    locked[f, 0], locked[f, 1], locked[f, 2] = lock, False, l_ou
    F[new, 0], F[new, 1], F[new, 2] = m, w, o
    N[new, 0], N[new, 1], N[new, 2] = twin_second, h_wo, f
    locked[new, 0], locked[new, 1], locked[new, 2] = lock, l_wo, False
    RN[new, 0], RN[new, 1], RN[new, 2] = RN[f, 0], RN[f, 1], RN[f, 2]
    origin[new] = origin[f]
    replace_neighbor_nb(F, N, h_wo, f, new, o, w)
    if vf[w] == f:
        vf[w] = new


@kernel
def split_edge_nb(M, f, i, x, y, z):  # pragma: no cover - compiled
    """Split the edge of half-edge ``(f, i)`` at a new vertex placed at ``(x, y, z)``.

    ``f = (a, b, c)`` becomes ``(a, m, c)`` and ``(m, b, c)``; the twin face ``(b, a, d)``, if any,
    becomes ``(b, m, d)`` and ``(m, a, d)``. The two halves keep the edge's lock, the new spokes
    are unlocked; new faces copy their parent's reference normal and origin. Returns the new
    vertex, or -1 (nothing changed) when the spare rows are used up."""
    F, N, cnt = M.F, M.N, M.cnt
    g = N[f, i]
    need = 2 if g >= 0 else 1
    if cnt[0] >= M.V.shape[0] or cnt[1] + need > F.shape[0]:
        return -1
    lock = M.locked[f, i]
    j = local_index(F, g, F[f, (i + 1) % 3]) if g >= 0 else -1  # g = (b, a, d) from slot j
    m = cnt[0]
    cnt[0] += 1
    M.V[m, 0], M.V[m, 1], M.V[m, 2] = x, y, z
    f2 = cnt[1]
    cnt[1] += 1
    g2 = -1
    if g >= 0:
        g2 = cnt[1]
        cnt[1] += 1
    _split_half_nb(M, f, i, m, f2, g2, g, lock)
    if g >= 0:
        _split_half_nb(M, g, j, m, g2, f2, f, lock)
    M.vf[m] = f
    return m


@kernel
def _neighbors(v, F, star, count, out):  # pragma: no cover - compiled
    """The vertices around ``v`` (each once) from its ``count`` star faces; returns how many."""
    k = 0
    for t in range(count):
        f = star[t]
        for s in range(3):
            if F[f, s] != v:
                k = append_unique_nb(out, k, F[f, s])
    return k


@kernel
def _closed_valence3(v, F, N, vf, buf):  # pragma: no cover - compiled
    count, is_open = star_nb(v, F, N, vf, buf)
    return count == 3 and not is_open


@kernel
def _face_breaks(M, h, a, b, px, py, pz, cos_ref):  # pragma: no cover - compiled
    """True if face ``h`` becomes unusable when ``a`` is renamed ``b`` and ``b`` moves to ``p``."""
    F, V, RN = M.F, M.V, M.RN
    qx = np.empty(3)
    qy = np.empty(3)
    qz = np.empty(3)
    ox = np.empty(3)
    oy = np.empty(3)
    oz = np.empty(3)
    for s in range(3):
        v = F[h, s]
        ox[s], oy[s], oz[s] = V[v, 0], V[v, 1], V[v, 2]
        if v == a or v == b:
            qx[s], qy[s], qz[s] = px, py, pz
        else:
            qx[s], qy[s], qz[s] = V[v, 0], V[v, 1], V[v, 2]
    ux, uy, uz = qx[1] - qx[0], qy[1] - qy[0], qz[1] - qz[0]
    wx, wy, wz = qx[2] - qx[0], qy[2] - qy[0], qz[2] - qz[0]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    l2 = max(ux * ux + uy * uy + uz * uz, wx * wx + wy * wy + wz * wz,
             (wx - ux) ** 2 + (wy - uy) ** 2 + (wz - uz) ** 2)
    ux, uy, uz = ox[1] - ox[0], oy[1] - oy[0], oz[1] - oz[0]
    wx, wy, wz = ox[2] - ox[0], oy[2] - oy[0], oz[2] - oz[0]
    o0, o1, o2 = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    return move_breaks_face(cx, cy, cz, l2, o0, o1, o2, RN[h, 0], RN[h, 1], RN[h, 2], cos_ref)


@kernel
def collapse_ok_nb(M, f, i, px, py, pz, cos_ref, star_a, star_b, ring_a, ring_b):  # pragma: no cover
    """Whether :func:`collapse_edge_nb` would collapse half-edge ``(f, i)`` with the kept vertex
    at ``p`` (see the module docstring); ``star_*`` and ``ring_*`` are int64 scratch arrays of
    :data:`MAX_STAR` rows. Changes nothing."""
    F, N, vf = M.F, M.N, M.vf
    if F[f, 0] < 0:
        return False
    a, b = F[f, i], F[f, (i + 1) % 3]
    c = F[f, (i + 2) % 3]
    g = N[f, i]
    d = -1 if g < 0 else _other(F, g, a, b)
    na, open_a = star_nb(a, F, N, vf, star_a)
    nb, open_b = star_nb(b, F, N, vf, star_b)
    if na <= 0 or nb <= 0:
        return False
    if g >= 0 and open_a and open_b:
        return False  # an interior edge joining two boundary points: the boundary would pinch
    # link condition: the common neighbours of a and b are the opposite vertices
    ka = _neighbors(a, F, star_a, na, ring_a)
    kb = _neighbors(b, F, star_b, nb, ring_b)
    common = 0
    for p in range(ka):
        x = ring_a[p]
        for q in range(kb):
            if ring_b[q] == x:
                if x != c and x != d:
                    return False
                common += 1
                break
    if common != (2 if g >= 0 else 1):
        return False
    # an opposite vertex of closed valence 3, or one whose only face is f or g, would be left
    # with a double face or no face
    for x in (c, d):
        if x < 0:
            continue
        cnt_x, _ = star_nb(x, F, N, vf, ring_a)
        if cnt_x <= 1 or _closed_valence3(x, F, N, vf, ring_a):
            return False
    for t in range(na):
        h = star_a[t]
        if h != f and h != g and _face_breaks(M, h, a, b, px, py, pz, cos_ref):
            return False
    for t in range(nb):
        h = star_b[t]
        if h != f and h != g and _face_breaks(M, h, a, b, px, py, pz, cos_ref):
            return False
    return True


@kernel
def collapse_edge_nb(M, f, i, remove_first, px, py, pz, cos_ref, star_a, star_b, ring_a,
                     ring_b):  # pragma: no cover - compiled
    """Collapse the edge of half-edge ``(f, i)`` from ``a = F[f, i]`` to ``b = F[f, i + 1]``: the
    first vertex goes (``remove_first``; else the second), the other moves to ``p`` and takes its
    faces; the edge's one or two faces are removed. Returns False (nothing changed) when
    :func:`collapse_ok_nb` refuses."""
    if not collapse_ok_nb(M, f, i, px, py, pz, cos_ref, star_a, star_b, ring_a, ring_b):
        return False
    F, N, vf, locked = M.F, M.N, M.vf, M.locked
    i1, i2 = (i + 1) % 3, (i + 2) % 3
    a, b, c = F[f, i], F[f, i1], F[f, i2]
    gone, kept = (a, b) if remove_first else (b, a)
    g = N[f, i]
    ng, _ = star_nb(gone, F, N, vf, star_a)
    h_bc, h_ca = N[f, i1], N[f, i2]
    l_c = locked[f, i1] or locked[f, i2]
    d = -1
    h_ad, h_db = -1, -1
    l_d = False
    if g >= 0:
        j = local_index(F, g, b)
        j1, j2 = (j + 1) % 3, (j + 2) % 3
        d = F[g, j2]
        h_ad, h_db = N[g, j1], N[g, j2]
        l_d = locked[g, j1] or locked[g, j2]
    for t in range(ng):
        h = star_a[t]
        if h == f or h == g:
            continue
        for s in range(3):
            if F[h, s] == gone:
                F[h, s] = kept
    # f's edges b-c and c-a become one edge between h_bc (now c -> kept) and h_ca (kept -> c)
    replace_neighbor_nb(F, N, h_ca, f, h_bc, kept, c)
    replace_neighbor_nb(F, N, h_bc, f, h_ca, c, kept)
    _set_locked(F, locked, h_ca, kept, c, l_c)
    _set_locked(F, locked, h_bc, c, kept, l_c)
    keep_c = h_bc if h_bc >= 0 else h_ca
    vf[c] = keep_c
    vf[kept] = keep_c
    if g >= 0:
        # g's edges a-d and d-b become one edge between h_ad (now d -> kept) and h_db (kept -> d)
        replace_neighbor_nb(F, N, h_ad, g, h_db, d, kept)
        replace_neighbor_nb(F, N, h_db, g, h_ad, kept, d)
        _set_locked(F, locked, h_ad, d, kept, l_d)
        _set_locked(F, locked, h_db, kept, d, l_d)
        vf[d] = h_db if h_db >= 0 else h_ad
    vf[gone] = REMOVED
    for h in (f, g):
        if h >= 0:
            for s in range(3):
                F[h, s] = -1
                N[h, s] = -1
                locked[h, s] = False
    M.V[kept, 0], M.V[kept, 1], M.V[kept, 2] = px, py, pz
    return True


def scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four scratch arrays the collapse kernels take."""
    return tuple(np.empty(MAX_STAR, np.int64) for _ in range(4))

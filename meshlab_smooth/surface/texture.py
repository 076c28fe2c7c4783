"""Texture coordinates through vertex moves and edge flips: seams, wedges, resampling.

A textured surface stores texture coordinates per wedge (face corner,
MeshLab's per-wedge texcoords, attribute ``'wedge_texcoord'``) or per vertex
(``'texcoord'``). An edge is a *seam* when its two faces give different
coordinates to one of its vertices. Smoothing keeps the texture valid by

* holding seam vertices fixed and never flipping seam edges (:func:`seam_halfedges`),
  so the pieces of the texture atlas keep their outlines;
* giving every corner of the result the coordinates of its vertex in the same
  sector of the vertex's fan (between the same seam edges) as in the input
  (:func:`carry_wedge_texcoords`): flips move faces around a vertex but never
  across a seam;
* re-sampling the coordinates of moved vertices from the input at their new
  place (:func:`resample_texcoords`): the point of the input surface closest to
  the new position, among the input faces reachable from the vertex's star
  without crossing a seam, gives barycentric weights for the input's
  coordinates. The texture stays where it was on the surface.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel
from meshlab_smooth.surface.mesh import SurfaceMesh


def seam_halfedges(surface: SurfaceMesh, wedges: np.ndarray) -> np.ndarray:
    """(m, 3) bool: half-edge ``(f, i)`` (from ``faces[f, i]`` to ``faces[f, (i+1) % 3]``) lies on
    a seam of the per-wedge coordinates ``wedges`` (m, 3, 2). Boundary and non-manifold
    edges are not seams."""
    F = surface.faces
    N = np.asarray(surface.face_neighbors)
    m = F.shape[0]
    out = np.zeros((m, 3), dtype=bool)
    f, i = np.nonzero(N >= 0)
    g = N[f, i]
    a, b = F[f, i], F[f, (i + 1) % 3]
    ja = np.argmax(F[g] == a[:, None], axis=1)
    jb = np.argmax(F[g] == b[:, None], axis=1)
    differ = np.any(wedges[f, i] != wedges[g, ja], axis=1) | np.any(wedges[f, (i + 1) % 3] != wedges[g, jb], axis=1)
    out[f[differ], i[differ]] = True
    return out


def seam_vertices(surface: SurfaceMesh, seams: np.ndarray) -> np.ndarray:
    """(n,) bool: vertex on a seam half-edge of ``seams`` (m, 3)."""
    F = surface.faces
    f, i = np.nonzero(seams)
    out = np.zeros(surface.n_vertices, dtype=bool)
    out[F[f, i]] = True
    out[F[f, (i + 1) % 3]] = True
    return out


@kernel
def _carry_nb(F_out, N_out, n, seam_keys, he_keys, he_face, he_corner, W_in, vertex_uv, on_seam):  # pragma: no cover - compiled
    m = F_out.shape[0]
    W = np.empty((m, 3, 2))
    for f in range(m):
        for k in range(3):
            v = F_out[f, k]
            if not on_seam[v]:
                W[f, k, 0] = vertex_uv[v, 0]
                W[f, k, 1] = vertex_uv[v, 1]
                continue
            # turn around v through non-seam edges until a seam or boundary half-edge v -> w
            cur, kk = f, k
            done = False
            for _ in range(256):
                w = F_out[cur, (kk + 1) % 3]
                lo, hi = min(v, w), max(v, w)
                key = lo * n + hi
                p = np.searchsorted(seam_keys, key)
                is_seam = p < seam_keys.size and seam_keys[p] == key
                if is_seam or N_out[cur, kk] < 0:
                    hk = v * n + w
                    q = np.searchsorted(he_keys, hk)
                    if q < he_keys.size and he_keys[q] == hk:
                        W[f, k, 0] = W_in[he_face[q], he_corner[q], 0]
                        W[f, k, 1] = W_in[he_face[q], he_corner[q], 1]
                        done = True
                    break
                g = N_out[cur, kk]
                kg = -1
                for j in range(3):
                    if F_out[g, j] == v:
                        kg = j
                if kg < 0:
                    break
                cur, kk = g, kg
                if cur == f:
                    break
            if not done:
                W[f, k, 0] = vertex_uv[v, 0]
                W[f, k, 1] = vertex_uv[v, 1]
    return W


def carry_wedge_texcoords(before: SurfaceMesh, after: SurfaceMesh, seams: np.ndarray) -> np.ndarray:
    """Per-wedge coordinates (m, 3, 2) for ``after`` (``before`` with flipped faces and vertices
    that did not cross a seam), from ``before``'s ``'wedge_texcoord'``; ``seams`` is
    :func:`seam_halfedges` of ``before`` (seam edges must not have been flipped)."""
    W_in = np.ascontiguousarray(before.face_attributes["wedge_texcoord"], dtype=np.float64)
    F_in = before.faces
    n = np.int64(max(before.n_vertices, 1))
    on_seam = seam_vertices(before, seams)
    f, i = np.nonzero(seams)
    a, b = F_in[f, i], F_in[f, (i + 1) % 3]
    seam_keys = np.unique(np.minimum(a, b) * n + np.maximum(a, b))
    src = F_in.reshape(-1)
    dst = np.roll(F_in, -1, axis=1).reshape(-1)
    he = src * n + dst
    order = np.argsort(he, kind="stable")
    vertex_uv = np.zeros((before.n_vertices, 2))
    vertex_uv[src] = W_in.reshape(-1, 2)
    return _carry_nb(np.ascontiguousarray(after.faces), np.ascontiguousarray(after.face_neighbors), n,
                     seam_keys, he[order], (order // 3).astype(np.int64), (order % 3).astype(np.int64),
                     W_in, vertex_uv, on_seam)


@kernel
def _closest_on_triangle(p, a, b, c):  # pragma: no cover - compiled
    """Barycentric weights of the point of triangle abc closest to p (Ericson, Real-Time
    Collision Detection, 5.1.5) and the squared distance."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = ab @ ap
    d2 = ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        w = np.array([1.0, 0.0, 0.0])
    else:
        bp = p - b
        d3 = ab @ bp
        d4 = ac @ bp
        vc = d1 * d4 - d3 * d2
        cp = p - c
        d5 = ab @ cp
        d6 = ac @ cp
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            w = np.array([0.0, 1.0, 0.0])
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            t = d1 / (d1 - d3)
            w = np.array([1.0 - t, t, 0.0])
        elif d6 >= 0.0 and d5 <= d6:
            w = np.array([0.0, 0.0, 1.0])
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            t = d2 / (d2 - d6)
            w = np.array([1.0 - t, 0.0, t])
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            w = np.array([0.0, 1.0 - t, t])
        else:
            den = va + vb + vc
            if den == 0.0:
                w = np.array([1.0, 0.0, 0.0])
            else:
                w = np.array([va / den, vb / den, vc / den])
    q = w[0] * a + w[1] * b + w[2] * c
    d = p - q
    return w, d @ d


@kernel
def _resample_nb(verts, P, V_in, F_in, N_in, seams, vptr, vidx, W_in, depth):  # pragma: no cover - compiled
    out = np.empty((verts.shape[0], 2))
    found = np.zeros(verts.shape[0], np.bool_)
    mark = np.full(F_in.shape[0], -1, np.int64)
    queue = np.empty(F_in.shape[0], np.int64)
    for t in range(verts.shape[0]):
        v = verts[t]
        head = 0
        tail = 0
        for j in range(vptr[v], vptr[v + 1]):
            f = vidx[j]
            mark[f] = t
            queue[tail] = f
            tail += 1
        level_end = tail
        level = 0
        best = np.inf
        p = P[t]
        while head < tail:
            f = queue[head]
            head += 1
            w, d2 = _closest_on_triangle(p, V_in[F_in[f, 0]], V_in[F_in[f, 1]], V_in[F_in[f, 2]])
            if d2 < best:
                best = d2
                found[t] = True
                for c in range(2):
                    out[t, c] = w[0] * W_in[f, 0, c] + w[1] * W_in[f, 1, c] + w[2] * W_in[f, 2, c]
            if level < depth:
                for i in range(3):
                    g = N_in[f, i]
                    if g >= 0 and not seams[f, i] and mark[g] != t:
                        mark[g] = t
                        queue[tail] = g
                        tail += 1
            if head == level_end:
                level += 1
                level_end = tail
    return out, found


def resample_texcoords(before: SurfaceMesh, positions: np.ndarray, moved: np.ndarray, wedges: np.ndarray,
                       seams: np.ndarray, depth: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Texture coordinates (k, 2) of the ``moved`` vertices of ``before`` at their new
    ``positions`` (k, 3), interpolated from the per-wedge coordinates ``wedges`` (m, 3, 2)
    of ``before`` over the input faces within ``depth`` faces of the vertex's star, without
    crossing the ``seams`` (m, 3). Returns the coordinates and a found mask."""
    vptr, vidx = before.vertex_faces
    return _resample_nb(np.ascontiguousarray(moved, dtype=np.int64), np.ascontiguousarray(positions, dtype=np.float64),
                        np.ascontiguousarray(before.vertices), np.ascontiguousarray(before.faces),
                        np.ascontiguousarray(before.face_neighbors), np.ascontiguousarray(seams),
                        vptr, vidx, np.ascontiguousarray(wedges, dtype=np.float64), int(depth))


def carry_texture(before: SurfaceMesh, after: SurfaceMesh, seams: np.ndarray | None) -> None:
    """Give ``after`` (``before`` smoothed: same vertex count, face slots kept, seam vertices
    fixed and seam edges not flipped) valid texture coordinates, in place: per-wedge ones
    carried and re-sampled, per-vertex ones re-sampled (module docstring)."""
    moved = np.flatnonzero(np.any(after.vertices != before.vertices, axis=1))
    if "wedge_texcoord" in before.face_attributes:
        W_in = before.face_attributes["wedge_texcoord"]
        if seams is None:
            seams = seam_halfedges(before, W_in)
        W = carry_wedge_texcoords(before, after, seams)
        if moved.size:
            uv, ok = resample_texcoords(before, after.vertices[moved], moved, W_in, seams)
            vertex_uv = np.full((before.n_vertices, 2), np.nan)
            vertex_uv[moved[ok]] = uv[ok]
            corner_uv = vertex_uv[after.faces]
            new = ~np.isnan(corner_uv[..., 0])
            W[new] = corner_uv[new]
        after.face_attributes["wedge_texcoord"] = W
    if "texcoord" in before.vertex_attributes and moved.size:
        T_in = before.vertex_attributes["texcoord"]
        uv, ok = resample_texcoords(before, after.vertices[moved], moved, T_in[before.faces],
                                    np.zeros((before.n_faces, 3), dtype=bool))
        T = np.array(after.vertex_attributes["texcoord"], copy=True)
        T[moved[ok]] = uv[ok]
        after.vertex_attributes["texcoord"] = T

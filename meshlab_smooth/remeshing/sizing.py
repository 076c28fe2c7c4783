"""Target edge lengths for remeshing: fine where the surface curves, coarse where it is flat.

The chord of length ``h`` across a surface of curvature radius ``r`` deviates from it by about
``h^2 / (8 r)``; asking for an approximation error ``eps`` gives the classical size
``h = sqrt(6 eps r - 3 eps^2)`` (used, for instance, by pmp-library's adaptive remeshing after
Dunyach et al., "Adaptive remeshing for real-time mesh deformation", Eurographics 2013).

The curvature at an input vertex is the largest bend of the surface across its smooth edges: the
angle between the two face normals over the distance between the face centroids. Feature and
boundary edges are left out (their curves are kept exactly, they need no sampling); so are edges
of needles and caps, whose normals are noise, unless they share a plane with a neighbour (the
thin strips CAD exporters put on cylinders). The sizes are then limited to
``[min_length, max_length]``, optionally kept above a fraction of the input's local edge length
(``input_resolution``: refining a coarse scan far below its own resolution samples its facets, not
the surface), and made to vary slowly (``h_v <= h_u + gradation * |uv|``), so that
one tiny feature does not leave a cliff of sizes around it.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.surface.geometry import face_areas, face_normals, sin_min_angle

#: edges of faces whose smallest angle is below this (degrees) do not measure curvature
NOISY_FACE_ANGLE = 10.0
#: ... unless they lie within this (degrees) of a neighbour's plane
COPLANAR_ANGLE = 0.5
#: default slope of the size field: neighbouring sizes differ by at most this times their distance
GRADATION = 0.5


def curvature(V: np.ndarray, F: np.ndarray, N: np.ndarray, curve_half_edges: np.ndarray) -> np.ndarray:
    """(n,) largest curvature (1 / length) of the surface at every vertex across smooth edges.

    Parameters
    ----------
    V, F : (n, 3) positions and (m, 3) faces.
    N : (m, 3) face across each half-edge (-1 on the boundary).
    curve_half_edges : (m, 3) bool
        Feature half-edges (left out, as is the boundary).
    """
    m = F.shape[0]
    fn = face_normals(V, F)
    cen = V[F].mean(axis=1)
    # a thin face's normal is noise unless it shares its plane with a neighbour (a CAD strip on a
    # cylinder: two thin triangles per facet, their normal exact)
    g_all = np.maximum(N, 0)
    coplanar = ((N >= 0) & (np.einsum("ijk,ik->ij", fn[g_all], fn) > np.cos(np.radians(COPLANAR_ANGLE)))).any(axis=1)
    trusted = (sin_min_angle(V, F) >= np.sin(np.radians(NOISY_FACE_ANGLE))) | coplanar
    f, i = np.nonzero((N > np.arange(m)[:, None]) & ~curve_half_edges)
    g = N[f, i]
    ok = trusted[f] & trusted[g]
    f, i, g = f[ok], i[ok], g[ok]
    cosang = np.clip(np.einsum("ij,ij->i", fn[f], fn[g]), -1.0, 1.0)
    dist = np.linalg.norm(cen[f] - cen[g], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(dist > 0, np.arccos(cosang) / dist, 0.0)
    out = np.zeros(V.shape[0])
    np.maximum.at(out, F[f, i], k)
    np.maximum.at(out, F[f, (i + 1) % 3], k)
    return out


def graded(h: np.ndarray, edges: np.ndarray, V: np.ndarray, gradation: float = GRADATION,
           max_passes: int = 100) -> np.ndarray:
    """Sizes ``h`` lowered until ``h_v <= h_u + gradation * |uv|`` along every edge (u, v)."""
    h = h.copy()
    if edges.size == 0:
        return h
    a, b = edges[:, 0], edges[:, 1]
    slack = gradation * np.linalg.norm(V[a] - V[b], axis=1)
    for _ in range(max_passes):
        before = h.copy()
        np.minimum.at(h, a, h[b] + slack)
        np.minimum.at(h, b, h[a] + slack)
        if np.array_equal(before, h):
            break
    return h


def adaptive_lengths(V: np.ndarray, F: np.ndarray, N: np.ndarray, curve_half_edges: np.ndarray,
                     approx_error: float, min_length: float, max_length: float,
                     gradation: float = GRADATION, input_resolution: float = 0.0) -> np.ndarray:
    """(n,) target edge length at every input vertex (see the module docstring).

    Parameters
    ----------
    V, F, N, curve_half_edges
        As in :func:`curvature`.
    approx_error : float
        Largest distance wanted between an edge and the curved surface under it (length).
    min_length, max_length : float
        Bounds of the target length.
    gradation : float, default 0.5
        Largest slope of the size field.
    input_resolution : float, default 0
        Keep every length above this times the input's local edge length (the equilateral edge of
        the mean area of the faces at the vertex, which CAD slivers do not inflate). 0: no floor.
        About 0.5 steadies coarse marching-cubes scans; on CAD exports it costs quality.
    """
    k = curvature(V, F, N, curve_half_edges)
    eps = float(approx_error)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(k > 0, 1.0 / k, np.inf)
        h2 = 6.0 * eps * r - 3.0 * eps * eps
        h = np.sqrt(np.maximum(h2, 0.0))
    once = N > np.arange(F.shape[0])[:, None]
    f, i = np.nonzero(once | (N < 0))
    edges = np.c_[F[f, i], F[f, (i + 1) % 3]]
    # refining far below the input's own resolution samples its facets, not the surface
    if input_resolution > 0:
        h = np.maximum(h, input_resolution * _area_length(V, F))
    h = np.clip(np.where(np.isfinite(h), h, max_length), min_length, max_length)
    return graded(h, edges, V, gradation)


def _area_length(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(n,) edge length of the equilateral triangle with the mean area of the faces at every vertex:
    the input's resolution there (a sliver is thin, not long, so CAD slivers do not inflate it)."""
    area = face_areas(V, F)
    total = np.bincount(F.reshape(-1), np.repeat(area, 3), minlength=V.shape[0])
    count = np.bincount(F.reshape(-1), minlength=V.shape[0])
    mean = np.where(count > 0, total / np.maximum(count, 1), 0.0)
    return np.sqrt(4.0 * mean / np.sqrt(3.0))


def expected_vertex_count(V: np.ndarray, F: np.ndarray, h: np.ndarray) -> int:
    """Vertices of a mesh of equilateral triangles with side ``h`` (per vertex) over the surface
    ``(V, F)``: about half its faces, each face's area over that of the triangle of its mean size."""
    hf = h[F].mean(axis=1)
    faces = face_areas(V, F) / (np.sqrt(3.0) / 4.0 * np.maximum(hf, 1e-300) ** 2)
    return int(np.ceil(0.5 * faces.sum()))

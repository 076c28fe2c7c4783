"""Target edge lengths for remeshing: fine where the surface curves, coarse where it is flat.

The chord of length ``h`` across a surface of curvature radius ``r`` deviates from it by about
``h^2 / (8 r)``; asking for an approximation error ``eps`` gives the classical size
``h = sqrt(6 eps r - 3 eps^2)`` (used, for instance, by pmp-library's adaptive remeshing after
Dunyach et al., "Adaptive remeshing for real-time mesh deformation", Eurographics 2013).

The curvature at an input vertex is the largest bend of the surface across its smooth edges: the
angle between the two face normals over the distance between the face centroids across the edge. Feature and
boundary edges are left out (their curves are kept exactly, they need no sampling); so are edges
of needles and caps, whose normals are noise, unless they share a plane with a neighbour (the
thin strips CAD exporters put on cylinders). The sizes are then limited to
``[min_length, max_length]``, optionally kept above a fraction of the spacing the curvature was
measured at (``input_resolution``: refining a coarse scan far below its own resolution samples its
facets, not the surface), and made to vary slowly (``h_v <= h_u + gradation * |uv|``), so that
one tiny feature does not leave a cliff of sizes around it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from meshlab_smooth.surface.geometry import face_areas, face_normals, sin_min_angle

#: edges of faces whose smallest angle is below this (degrees) do not measure curvature
NOISY_FACE_ANGLE = 10.0
#: ... unless they lie within this (degrees) of a neighbour's plane
COPLANAR_ANGLE = 0.5
#: default slope of the size field: neighbouring sizes differ by at most this times their distance
GRADATION = 0.5


class Curvature(NamedTuple):
    """What :func:`curvature` measures."""

    vertex: np.ndarray  #: (n,) largest curvature (1 / length) across the smooth edges at each vertex
    spacing: np.ndarray  #: (n,) the spacing it was measured at (inf where nothing bends)
    face: np.ndarray  #: (m,) largest curvature across each face's own edges
    face_spacing: np.ndarray  #: (m,) the spacing that was measured at


def curvature(V: np.ndarray, F: np.ndarray, N: np.ndarray, curve_half_edges: np.ndarray) -> Curvature:
    """Largest curvature (1 / length) of the surface at every vertex and face across smooth edges,
    and the spacing it was measured at.

    The spacing is the smallest, over the bent edges at the vertex, of sqrt(3) times the distance
    between the two face centroids across the edge (the edge length, for equilateral faces; the facet width, for
    the thin strips of a CAD cylinder); inf where nothing bends.

    Parameters
    ----------
    V, F : (n, 3) positions and (m, 3) faces.
    N : (m, 3) face across each half-edge (-1 on the boundary).
    curve_half_edges : (m, 3) bool
        Feature half-edges (left out, as is the boundary).
    """
    m = F.shape[0]
    fn = face_normals(V, F)
    # a thin face's normal is noise unless it shares its plane with a neighbour (a CAD strip on a
    # cylinder: two thin triangles per facet, their normal exact); such a normal belongs to the
    # facet, so it sits at the area centroid of the face and its coplanar neighbours
    g_all = np.maximum(N, 0)
    same_plane = (N >= 0) & (np.einsum("ijk,ik->ij", fn[g_all], fn) > np.cos(np.radians(COPLANAR_ANGLE)))
    coplanar = same_plane.any(axis=1)
    area = face_areas(V, F)
    centroid = V[F].mean(axis=1)
    weight = np.where(same_plane, area[g_all], 0.0)
    cen = (area[:, None] * centroid + np.einsum("ij,ijk->ik", weight, centroid[g_all])) / (
        area + weight.sum(axis=1))[:, None]
    cen = np.where(np.isfinite(cen), cen, centroid)
    trusted = (sin_min_angle(V, F) >= np.sin(np.radians(NOISY_FACE_ANGLE))) | coplanar
    f, i = np.nonzero((N > np.arange(m)[:, None]) & ~curve_half_edges)
    g = N[f, i]
    ok = trusted[f] & trusted[g]
    f, i, g = f[ok], i[ok], g[ok]
    cosang = np.clip(np.einsum("ij,ij->i", fn[f], fn[g]), -1.0, 1.0)
    # the centroids' distance across the edge, not along it (a CAD strip's two triangles on either
    # side of a long edge have their centroids a third of its length apart along it)
    e = V[F[f, (i + 1) % 3]] - V[F[f, i]]
    e /= np.maximum(np.linalg.norm(e, axis=1), 1e-300)[:, None]
    dc = cen[f] - cen[g]
    dist = np.linalg.norm(dc - np.einsum("ij,ij->i", dc, e)[:, None] * e, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(dist > 0, np.arccos(cosang) / dist, 0.0)
    out = np.zeros(V.shape[0])
    np.maximum.at(out, F[f, i], k)
    np.maximum.at(out, F[f, (i + 1) % 3], k)
    spacing = np.full(V.shape[0], np.inf)
    bent = k > 0
    np.minimum.at(spacing, F[f[bent], i[bent]], np.sqrt(3.0) * dist[bent])
    np.minimum.at(spacing, F[f[bent], (i[bent] + 1) % 3], np.sqrt(3.0) * dist[bent])
    per_face = np.zeros(m)
    np.maximum.at(per_face, f, k)
    np.maximum.at(per_face, g, k)
    face_spacing = np.full(m, np.inf)
    np.minimum.at(face_spacing, f[bent], np.sqrt(3.0) * dist[bent])
    np.minimum.at(face_spacing, g[bent], np.sqrt(3.0) * dist[bent])
    return Curvature(out, spacing, per_face, face_spacing)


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
                     gradation: float = GRADATION, input_resolution: float = 0.0,
                     upper: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Target edge lengths (see the module docstring): ``(per_vertex, per_face)``.

    ``per_vertex`` (n,) is the graded size at every input vertex; ``per_face`` (m,) the size the
    curvature of the face's own edges asks for all over it (not graded, no ``upper``), which :class:`SizeField` reads where the corners are far.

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
        Keep every length above this times the spacing at which the input's curvature was measured
        there (:func:`curvature`): curvature read off a coarse scan's facets is not resolved
        finer than the facets. 0: no floor.
    upper : (n,) array or None, default None
        Per-vertex upper bounds applied after ``min_length`` and before the grading (see
        :func:`fixed_curve_spacing`).
    """
    c = curvature(V, F, N, curve_half_edges)
    eps = float(approx_error)

    def size(k, spacing):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(k > 0, 1.0 / k, np.inf)
            h = np.sqrt(np.maximum(6.0 * eps * r - 3.0 * eps * eps, 0.0))
        # refining far below the input's own resolution samples its facets, not the surface
        if input_resolution > 0:
            h = np.maximum(h, input_resolution * np.where(np.isfinite(spacing), spacing, 0.0))
        return np.clip(np.where(np.isfinite(h), h, max_length), min_length, max_length)

    once = N > np.arange(F.shape[0])[:, None]
    f, i = np.nonzero(once | (N < 0))
    edges = np.c_[F[f, i], F[f, (i + 1) % 3]]
    h = size(c.vertex, c.spacing)
    # a face's own bends hold all along it (a cylinder's long strip)
    per_face = size(c.face, c.face_spacing)
    if upper is not None:  # below min_length too: faces along a fine chain need its spacing
        h = np.minimum(h, upper)
    return graded(h, edges, V, gradation), per_face


def fixed_curve_spacing(V: np.ndarray, curve_edges: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """(n,) the longest curve edge between two fixed vertices at every vertex (inf elsewhere).

    Such an edge can only be split, never coarsened, so the faces along it need edges of about its
    length: a finely tessellated bend of a feature curve sets the size next to it."""
    out = np.full(V.shape[0], np.inf)
    e = curve_edges[fixed[curve_edges[:, 0]] & fixed[curve_edges[:, 1]]]
    if e.size:
        length = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)
        longest = np.zeros(V.shape[0])
        np.maximum.at(longest, e[:, 0], length)
        np.maximum.at(longest, e[:, 1], length)
        out = np.where(longest > 0, longest, np.inf)
    return out


class SizeField:
    """Target length anywhere on the input: ``h(x) = min(face_size[f], min_k (h_k + gradation
    |x - p_k|))`` for a point ``x`` over input face ``f``, over the input vertices ``p_k``
    nearest to ``x`` (sizes from :func:`adaptive_lengths`).

    A new vertex thus feels a small size at a nearby curve even when the input face under it is a
    long CAD sliver whose corners are far away, and the curvature of a long cylinder strip all
    along it."""

    #: input vertices consulted per point
    NEIGHBORS = 16

    def __init__(self, points: np.ndarray, sizes: np.ndarray, face_sizes: np.ndarray,
                 gradation: float = GRADATION):
        self.points = np.asarray(points, float)
        self.sizes = np.asarray(sizes, float)
        self.face_sizes = np.asarray(face_sizes, float)
        self.gradation = float(gradation)
        self.tree = cKDTree(self.points)

    def __call__(self, X: np.ndarray, feet: np.ndarray) -> np.ndarray:
        k = min(self.NEIGHBORS, self.points.shape[0])
        d, i = self.tree.query(np.asarray(X, float), k=k)
        d, i = d.reshape(len(X), k), i.reshape(len(X), k)
        cone = (self.sizes[i] + self.gradation * d).min(axis=1)
        return np.minimum(cone, np.where(feet >= 0, self.face_sizes[np.maximum(feet, 0)], np.inf))

    def expected_faces(self, V: np.ndarray, F: np.ndarray) -> int:
        """Faces of a mesh of equilateral triangles of these sizes over the input ``(V, F)``."""
        h = self(V[F].mean(axis=1), np.arange(F.shape[0]))
        return int(np.ceil((face_areas(V, F) / (np.sqrt(3.0) / 4.0 * np.maximum(h, 1e-300) ** 2)).sum()))

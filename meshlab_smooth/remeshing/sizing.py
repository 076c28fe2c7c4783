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

The feature and boundary curves limit the sizes too: across the gap between two curves that face
each other (a thin wall, a hole near an edge: :func:`curve_gaps`), along a finely tessellated rim
that may only be coarsened within the curve tolerance (:func:`curve_bend_spacing`) or not at all
(:func:`fixed_curve_spacing`). :class:`SizeField` reads the sizes anywhere from the nearest size
sources: the input vertices, samples along the input edges (:func:`edge_sources`: a CAD strip's
size reaches the faces beside it all along the strip) and the gap samples.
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
#: two curve points face each other across a gap when the segment between them is within this
#: (degrees) of perpendicular to the first one's curve and the two curves are within
#: PARALLEL_ANGLE of parallel (a wall between two feature curves, a hole near a plate's edge)
ACROSS_ANGLE = 30.0
PARALLEL_ANGLE = 45.0
#: the target length at a curve point is at most this times the gap across it: one row of
#: near-equilateral triangles fits in the gap
GAP_RATIO = 1.0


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
        :func:`fixed_curve_spacing`, :func:`curve_bend_spacing`).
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


def curve_bend_spacing(V: np.ndarray, curve_prev: np.ndarray, curve_next: np.ndarray, sliding: np.ndarray,
                       curve_tolerance: float, corner_angle: float) -> np.ndarray:
    """(n,) the longest curve edge the curve's bend allows at every sliding vertex (inf elsewhere).

    A chord of length ``s`` across a curve of radius ``r`` is ``s^2 / (8 r)`` from it, so a curve
    kept within ``curve_tolerance`` of the input is sampled at ``sqrt(8 r curve_tolerance)`` or
    finer: the finely tessellated rim of a small hole keeps many short edges, and the faces along
    it need edges of that length (a coarser size leaves spikes from the rim). ``r`` is read from
    the turn between the vertex's two curve edges, to ``curve_prev`` and ``curve_next`` (as
    :func:`meshlab_smooth.surface.features.vertex_constraints` gives them); turns sharper than
    ``corner_angle`` (degrees) are corners, not bends. Vertices that do not slide (``sliding``
    False) keep their input spacing instead (:func:`fixed_curve_spacing`)."""
    out = np.full(V.shape[0], np.inf)
    v = np.flatnonzero(sliding & (curve_prev >= 0) & (curve_next >= 0))
    a = V[curve_prev[v]] - V[v]
    b = V[curve_next[v]] - V[v]
    la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    cos = np.clip(-np.einsum("ij,ij->i", a, b) / np.maximum(la * lb, 1e-300), -1.0, 1.0)
    turn = np.arccos(cos)
    bend = (turn > 0) & (turn <= np.radians(corner_angle))
    radius = 0.5 * (la + lb)[bend] / turn[bend]
    out[v[bend]] = np.sqrt(8.0 * radius * curve_tolerance)
    return out


#: most sample points of one kind of size source: far finer spacings (a min_length in the wrong unit)
#: are coarsened to this many rather than filling the memory
MAX_SAMPLES = 4_000_000


def _samples_along(a: np.ndarray, b: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``count`` (>= 2) evenly spaced points on every segment ``a``-``b``, both ends included (at most
    about :data:`MAX_SAMPLES` in all: larger counts are scaled down): the points and the segment of each."""
    total = int(count.sum()) if count.size else 0
    if total > MAX_SAMPLES:
        count = np.maximum(np.ceil(count * (MAX_SAMPLES / total)).astype(np.int64), 2)
    edge = np.repeat(np.arange(count.size), count)
    first = np.cumsum(count) - count
    t = (np.arange(edge.size) - first[edge]) / (count[edge] - 1)
    return a[edge] + t[:, None] * (b - a)[edge], edge


class SizeSources(NamedTuple):
    """Points that carry a target length, for :class:`SizeField` (besides the input vertices)."""

    points: np.ndarray  #: (k, 3) sample points
    sizes: np.ndarray  #: (k,) the target length at each (inf: none)


def edge_sources(V: np.ndarray, F: np.ndarray, N: np.ndarray, face_sizes: np.ndarray) -> SizeSources:
    """Samples along the input edges carrying the smaller size of the two faces on them.

    A CAD fillet or cylinder is a row of long strips whose vertices sit only at its ends; the
    size its curvature asks for must reach the faces beside it all along its length (the flat
    wall next to a fillet), not only near its far corners. Samples are ``face size`` apart on
    every edge longer than that size."""
    m = F.shape[0]
    f, i = np.nonzero((N > np.arange(m)[:, None]) | (N < 0))
    g = N[f, i]
    size = np.where(g >= 0, np.minimum(face_sizes[f], face_sizes[np.maximum(g, 0)]), face_sizes[f])
    a, b = V[F[f, i]], V[F[f, (i + 1) % 3]]
    length = np.linalg.norm(b - a, axis=1)
    long = np.isfinite(size) & (length > size)
    a, b, length, size = a[long], b[long], length[long], size[long]
    P, edge = _samples_along(a, b, np.ceil(length / size).astype(np.int64) + 1)
    return SizeSources(P, size[edge])


def curve_gaps(V: np.ndarray, curve_edges: np.ndarray, spacing: float, reach: float,
               min_length: float = 0.0, ratio: float = GAP_RATIO) -> SizeSources:
    """Target lengths from the distance between feature and boundary curves (the local feature
    size of a CAD part: a 3 mm wall between two long edges, a hole's rim near a plate's edge).

    Every curve edge is sampled at ``spacing`` or finer; at each sample ``p`` on edge ``e`` the
    gap is the distance to the nearest point of another curve edge ``e'`` (not sharing a vertex
    with ``e``) that lies across ``e`` (the segment within ACROSS_ANGLE of perpendicular to ``e``)
    on a curve running along it (within PARALLEL_ANGLE of parallel). Two ends of one curve facing
    each other count (a slot), the same curve near ``p`` does not (it runs along ``e``, not
    across it). The size there is ``ratio`` times the gap, at least ``min_length``.

    Parameters
    ----------
    V : (n, 3) positions.
    curve_edges : (k, 2) vertex pairs of the curve edges.
    spacing : float
        Longest distance between samples along an edge.
    reach : float
        Gaps wider than this are not looked for (they ask for no smaller size than ``reach``).
    min_length : float, default 0
        Lower bound of the sizes.
    ratio : float, default GAP_RATIO
        Size per unit of gap.
    """
    empty = SizeSources(np.zeros((0, 3)), np.zeros(0))
    if curve_edges.shape[0] < 2 or not reach > 0:
        return empty
    a, b = V[curve_edges[:, 0]], V[curve_edges[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    tangent = (b - a) / np.maximum(length, 1e-300)[:, None]
    # samples: both ends and interior points at most ``spacing`` apart (half the reach at least,
    # so that every edge within ``reach`` of a sample has a sample within ``reach`` too; a 64th of it at
    # most, and MAX_SAMPLES in all, so that a tiny spacing cannot make the pairs within reach fill the memory)
    step = max(min(spacing, 0.5 * reach), reach / 64.0, length.sum() / MAX_SAMPLES)
    P, edge = _samples_along(a, b, np.maximum(np.ceil(length / step).astype(np.int64), 1) + 1)
    # a sample within reach of any point of an edge is within reach + step of one of its samples
    pairs = cKDTree(P).query_pairs(reach + step, output_type="ndarray")
    if pairs.size == 0:
        return SizeSources(P, np.full(P.shape[0], np.inf))
    i, j = np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]]
    ei, ej = edge[i], edge[j]
    ce = curve_edges
    adjacent = ((ce[ei, 0:1] == ce[ej]) | (ce[ei, 1:2] == ce[ej])).any(axis=1)
    parallel = np.abs(np.einsum("ij,ij->i", tangent[ei], tangent[ej])) > np.cos(np.radians(PARALLEL_ANGLE))
    keep = ~adjacent & parallel
    i, ej = i[keep], ej[keep]
    # the nearest point of edge ej to sample i
    d = b[ej] - a[ej]
    s = np.clip(np.einsum("ij,ij->i", P[i] - a[ej], d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
    w = a[ej] + s[:, None] * d - P[i]
    gap = np.linalg.norm(w, axis=1)
    across = np.abs(np.einsum("ij,ij->i", w, tangent[edge[i]])) <= gap * np.sin(np.radians(ACROSS_ANGLE))
    i, gap = i[across & (gap <= reach)], gap[across & (gap <= reach)]
    sizes = np.full(P.shape[0], np.inf)
    np.minimum.at(sizes, i, np.maximum(ratio * gap, min_length))
    return SizeSources(P, sizes)


class SizeField:
    """Target length anywhere on the input: ``h(x) = min(face_size[f], min_k (h_k + gradation
    |x - p_k|))`` for a point ``x`` over input face ``f``, over the size sources ``p_k`` nearest
    to ``x``: the input vertices (sizes from :func:`adaptive_lengths`) and, if given, further
    sources (:func:`edge_sources`, :func:`curve_gaps`).

    A new vertex thus feels a small size at a nearby curve even when the input face under it is a
    long CAD sliver whose corners are far away, the curvature of a long cylinder strip all along
    it, and the gap across a thin wall all along the wall."""

    #: size sources consulted per point, of each kind
    NEIGHBORS = 16

    def __init__(self, points: np.ndarray, sizes: np.ndarray, face_sizes: np.ndarray,
                 gradation: float = GRADATION, sources: tuple[SizeSources, ...] = ()):
        self.gradation = float(gradation)
        self.face_sizes = np.asarray(face_sizes, float)
        self.sources = []
        for extra in sources:
            finite = np.isfinite(extra.sizes)
            if finite.any():
                self.sources.append((cKDTree(extra.points[finite]), extra.sizes[finite]))
        # the vertices' own sizes take the other sources in
        if self.sources:
            sizes = np.minimum(sizes, self._cone(np.asarray(points, float)))
        self.sources.append((cKDTree(np.asarray(points, float)), np.asarray(sizes, float)))
        #: (n,) the size at every input vertex, the other sources taken in
        self.vertex_sizes = np.asarray(sizes, float)

    def _cone(self, X: np.ndarray) -> np.ndarray:
        out = np.full(len(X), np.inf)
        for tree, sizes in self.sources:
            k = min(self.NEIGHBORS, sizes.shape[0])
            d, i = tree.query(X, k=k, workers=-1)  # the same result on every core
            d, i = d.reshape(len(X), k), i.reshape(len(X), k)
            out = np.minimum(out, (sizes[i] + self.gradation * d).min(axis=1))
        return out

    def __call__(self, X: np.ndarray, feet: np.ndarray) -> np.ndarray:
        cone = self._cone(np.asarray(X, float))
        return np.minimum(cone, np.where(feet >= 0, self.face_sizes[np.maximum(feet, 0)], np.inf))

    def expected_faces(self, V: np.ndarray, F: np.ndarray) -> int:
        """Faces of a mesh of equilateral triangles of these sizes over the input ``(V, F)``."""
        return faces_for_sizes(V, F, self(V[F].mean(axis=1), np.arange(F.shape[0])))


def faces_for_sizes(V: np.ndarray, F: np.ndarray, face_sizes: np.ndarray) -> int:
    """Faces of a mesh of equilateral triangles of edge ``face_sizes[f]`` over every input face ``f``."""
    area = np.sqrt(3.0) / 4.0 * np.maximum(face_sizes, 1e-300) ** 2
    return int(np.ceil(min((face_areas(V, F) / area).sum(), 1e300)))

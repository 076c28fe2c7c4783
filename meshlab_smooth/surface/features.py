"""Which vertices may move, and how: free, sliding along a curve, or fixed.

The reference thesis smooths interior vertices only and leaves boundary handling
to future work (T. Prasad, "A comparative study of mesh smoothing methods with
flipping in 2D and 3D", ch. 4 and 5.3). Here:

* **curve edges** are the boundary edges (when boundary vertices slide) and the
  feature edges: interior edges whose dihedral angle (between the two face
  normals) is larger than ``feature_angle`` and whose two faces have trusted
  normals. The normal of a nearly degenerate triangle on a curved surface is
  noise (its tilt is the surface's sagitta over the triangle's tiny height),
  up to 90 degrees off the surface's, so its edges look sharp on a smooth
  surface; marching cubes and jittered grids make such needles and caps. A
  face's normal is trusted if its smallest angle is at least ``NOISE_ANGLE``
  (0.001 degrees) and it agrees within ``AGREE_ANGLE`` (20 degrees) with at
  least one of its neighbours (a triangle on a CAD face has a coplanar
  neighbour, a needle on a smooth surface disagrees with all of them). Sharp
  edges that form very short curves (fewer than ``min_feature_edges`` edges in a
  connected component) are noise too and are dropped;
* a vertex on exactly two curve edges of the same kind **slides** along its curve,
  unless the curve turns there by more than ``corner_angle`` (a corner);
* a vertex on one or on more than two curve edges, on a boundary and a feature
  edge at once, or a corner, is **fixed**, and so, where asked (remeshing), is a cone point
  (an interior vertex whose face angles sum to less than 360 - ``CONE_DEFICIT`` degrees: a
  cone's tip, which sliding would blunt); boundary vertices are fixed when ``boundary="fixed"``;
* every other vertex is **free**: it moves in its tangent plane and is
  projected back onto the input surface.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshlab_smooth.errors import FilterError
from meshlab_smooth.surface.geometry import dot3, face_corner_angles, sin_min_angle
from meshlab_smooth.surface.stars import FaceGeometry
from meshlab_smooth.surface.topology import Topology

FREE, SLIDE, FIXED = 0, 1, 2
#: degrees; edges of triangles with a smaller smallest angle are never features (their normal is noise)
NOISE_ANGLE = 1e-3
#: degrees; a face's normal is trusted only if some neighbour's normal is within this angle of it
AGREE_ANGLE = 20.0
BOUNDARY_MODES = ("fixed", "slide")
#: degrees; a curve vertex sliding by d past a turn of angle a cuts the curve by about d sin(a):
#: curves that turn more than this per vertex (the holes of plate_holes.stl turn by 5-15 deg)
#: keep their vertices, and the input's feature curves stay exact
CORNER_ANGLE = 5.0
#: degrees; an interior vertex whose faces' angles sum to less than 360 minus this is a cone point
#: (the tip of a cone or a spike): a corner. A 90-degree-opening cone's apex falls 106 deg short, the
#: vertices of a coarse smooth surface far less (an icosahedron's: 60)
CONE_DEFICIT = 90.0


def halfedge_dihedral_angles(V: np.ndarray, F: np.ndarray, N: np.ndarray, geom=None) -> np.ndarray:
    """(m, 3) angle in degrees between the normals of face ``f`` and of the face across its
    half-edge ``(f, i)`` (0 on the boundary and next to a zero-area face).

    Parameters
    ----------
    V, F : positions (n, 3) and faces (m, 3).
    N : (m, 3) int array
        Face across every half-edge (-1 on the boundary), e.g. :attr:`Topology.N`.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of ``V, F``.
    """
    if geom is None:
        geom = FaceGeometry(V, F)
    nrm, ok = geom.normal, geom.ok
    out = np.zeros(F.shape)
    g = np.maximum(N, 0)
    for i in range(3):
        d = dot3(nrm, nrm[g[:, i]])
        good = (N[:, i] >= 0) & ok & ok[g[:, i]]
        out[good, i] = np.degrees(np.arccos(np.clip(d[good], -1.0, 1.0)))
    return out


def edge_dihedral_angles(surface) -> np.ndarray:
    """(e,) :func:`halfedge_dihedral_angles` of every edge of ``surface.edges``
    (0 for boundary and non-manifold edges).

    Parameters
    ----------
    surface : SurfaceMesh
        The mesh.
    """
    N = np.asarray(surface.face_neighbors)
    he = halfedge_dihedral_angles(surface.vertices, surface.faces, N)
    out = np.zeros(len(surface.edges))
    np.maximum.at(out, surface.face_edges.reshape(-1), he.reshape(-1))
    return out


def feature_halfedges(V: np.ndarray, F: np.ndarray, N: np.ndarray, feature_angle: float | None,
                      min_feature_edges: int = 3, geom=None, folded=None) -> np.ndarray:
    """(m, 3) bool: half-edges on interior edges sharper than ``feature_angle`` degrees between
    two faces with trusted normals (see module docstring), that belong to a curve of at least
    ``min_feature_edges`` such edges. Both half-edges of a feature edge are set.

    Parameters
    ----------
    V, F : positions (n, 3) and faces (m, 3).
    N : (m, 3) int array
        Face across every half-edge (-1 on the boundary).
    feature_angle : float or None
        Degrees; None or >= 180 means no features.
    min_feature_edges : int, default 3
        Connected groups of sharp edges smaller than this are dropped as noise.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of ``V, F``.
    folded : (m,) bool array or None, default None
        Faces folded against the surface around them
        (:func:`meshlab_smooth.surface.orientation.folded_faces`): never trusted, as the edge
        between a fold and its neighbours is a defect, not a feature.
    """
    m = F.shape[0]
    if feature_angle is None or feature_angle >= 180.0:
        return np.zeros((m, 3), dtype=bool)
    if geom is None:
        geom = FaceGeometry(V, F)
    nrm, ok = geom.normal, geom.ok
    g = np.maximum(N, 0)
    inner = N >= 0
    # compare cosines, not angles: no arccos over every half-edge
    cos_sharp = np.cos(np.radians(float(feature_angle)))
    cosd = np.stack([dot3(nrm, nrm[g[:, i]]) for i in range(3)], axis=1)
    valid = inner & ok[:, None] & ok[g]
    sharp = valid & (cosd < cos_sharp)
    if not sharp.any():
        return sharp
    # trust only faces that are not needles and agree with some neighbour (module docstring)
    cand = np.unique(np.concatenate([np.flatnonzero(sharp.any(axis=1)), g[sharp]]))
    trusted = np.zeros(m, dtype=bool)
    agree = (valid[cand] & (cosd[cand] > np.cos(np.radians(AGREE_ANGLE)))).any(axis=1)
    trusted[cand] = agree & (sin_min_angle(V, F[cand]) >= np.sin(np.radians(NOISE_ANGLE)))
    if folded is not None:
        trusted &= ~np.asarray(folded, dtype=bool)
    sharp &= trusted[:, None] & trusted[g]
    f, i = np.nonzero(sharp & (N > np.arange(m)[:, None]))
    if f.size == 0 or min_feature_edges <= 1:
        return sharp
    a, b = F[f, i], F[f, (i + 1) % 3]
    n = V.shape[0]
    graph = coo_matrix((np.ones(f.size), (a, b)), shape=(n, n))
    _, lab = connected_components(graph, directed=False)
    comp_size = np.bincount(lab[a], minlength=lab.max() + 1)
    small = comp_size[lab[a]] < min_feature_edges
    # drop both half-edges of the edges of small groups
    fs, is_, a_s, b_s = f[small], i[small], a[small], b[small]
    sharp[fs, is_] = False
    g2 = N[fs, is_]
    twin = np.argmax((F[g2] == b_s[:, None]) & (np.roll(F[g2], -1, axis=1) == a_s[:, None]), axis=1)
    sharp[g2, twin] = False
    return sharp


def feature_edges(surface, feature_angle: float | None, min_feature_edges: int = 3) -> np.ndarray:
    """(e,) bool over ``surface.edges``: the edges of :func:`feature_halfedges`.

    Parameters
    ----------
    surface : SurfaceMesh
        The input mesh.
    feature_angle : float or None
        Degrees; None or >= 180 means no features.
    min_feature_edges : int, default 3
        Connected groups of sharp edges smaller than this are dropped as noise.
    """
    he = feature_halfedges(surface.vertices, surface.faces, np.asarray(surface.face_neighbors), feature_angle,
                           min_feature_edges)
    out = np.zeros(len(surface.edges), dtype=bool)
    out[surface.face_edges[he]] = True
    return out


def pinned_halfedges(F: np.ndarray, N: np.ndarray, pinned: np.ndarray) -> np.ndarray:
    """(m, 3) bool: both half-edges of every edge of a face touching a ``pinned`` vertex (n,).
    Locking them means no flip removes or creates an edge at a pinned vertex."""
    near = np.asarray(pinned, dtype=bool)[F].any(axis=1)
    lock = np.zeros(F.shape, dtype=bool)
    lock[near] = True
    f, i = np.nonzero(near[:, None] & (N >= 0))
    g = N[f, i]
    # the twin of half-edge a -> b in face g starts at b
    j = np.argmax(F[g] == F[f, (i + 1) % 3][:, None], axis=1)
    lock[g, j] = True
    return lock


class VertexMoves(NamedTuple):
    """How every vertex may move, as the one-vertex kernels read it (one argument)."""

    kind: np.ndarray  #: (n,) int8, FREE / SLIDE / FIXED
    prev: np.ndarray  #: (n,) int64, a sliding vertex's neighbours along its curve (-1 otherwise)
    nxt: np.ndarray


@dataclass
class VertexConstraints:
    """How every vertex may move.

    Attributes
    ----------
    kind : (n,) int8
        FREE (0), SLIDE (1) or FIXED (2).
    curve_edges : (k, 2) int64
        Vertex pairs of the curve edges (boundary and feature edges of the input).
    curve_prev, curve_next : (n,) int64
        For sliding vertices, their two neighbours along their curve (-1 otherwise).
    feature : (m, 3) bool
        Feature half-edges of the input faces.
    on_boundary : (n,) bool
        Input boundary vertices.
    locked : (m, 3) bool
        Half-edges never flipped: the features, the given locked half-edges and every
        half-edge of a face touching a pinned vertex (both sides of each edge).
    """

    kind: np.ndarray
    curve_edges: np.ndarray
    curve_prev: np.ndarray
    curve_next: np.ndarray
    feature: np.ndarray
    on_boundary: np.ndarray
    locked: np.ndarray

    @property
    def moves(self) -> VertexMoves:
        """``kind`` and the curve neighbours as one kernel argument."""
        return VertexMoves(self.kind, self.curve_prev, self.curve_next)

    @property
    def n_free(self) -> int:
        return int((self.kind == FREE).sum())

    @property
    def n_slide(self) -> int:
        return int((self.kind == SLIDE).sum())

    @property
    def n_fixed(self) -> int:
        return int((self.kind == FIXED).sum())

    @property
    def n_feature_edges(self) -> int:
        return int(self.feature.sum() // 2)


def cone_points(V: np.ndarray, F: np.ndarray, on_boundary: np.ndarray, deficit: float = CONE_DEFICIT) -> np.ndarray:
    """(n,) bool: the interior vertices whose face angles sum to less than 360 - ``deficit``
    degrees (boundary vertices: never)."""
    total = np.bincount(F.reshape(-1), weights=face_corner_angles(V, F).reshape(-1), minlength=V.shape[0])
    used = np.bincount(F.reshape(-1), minlength=V.shape[0]) > 0
    return used & ~on_boundary & (total < 2.0 * np.pi - np.radians(deficit))


def vertex_constraints(surface, boundary: str = "fixed", feature_angle: float | None = 60.0,
                       corner_angle: float = CORNER_ANGLE, min_feature_edges: int = 3,
                       selected=None, pinned=None, locked=None, topology=None, geom=None,
                       folded=None, cone_deficit: float | None = None) -> VertexConstraints:
    """Classify the vertices of ``surface`` (see module docstring).

    Parameters
    ----------
    surface : SurfaceMesh
        Manifold input mesh.
    boundary : {"fixed", "slide"}, default "fixed"
        Boundary vertices stay put, or slide along their boundary curve.
    feature_angle : float or None, default 60
        Degrees; edges with a larger dihedral angle are features (None: no features).
    corner_angle : float, default 5
        Degrees; a curve vertex where the curve direction turns by more than this is a fixed corner.
    min_feature_edges : int, default 3
        See :func:`feature_halfedges`.
    selected : (n,) bool array or None, default None
        If given, unselected vertices are fixed.
    pinned : (n,) bool array or None, default None
        Vertices held fixed with no flip in the faces around them (non-manifold spots).
    locked : (m, 3) bool array or None, default None
        Half-edges never flipped (both sides of each edge given); their vertices are fixed
        (texture seams).
    topology : :class:`meshlab_smooth.surface.topology.Topology` or None, default None
        The mesh's half-edge adjacency, if already computed.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of the surface.
    folded : (m,) bool array or None, default None
        Folded faces, whose edges are never features (see :func:`feature_halfedges`).
    cone_deficit : float or None, default None
        Degrees; if given, cone points (:func:`cone_points`) are fixed too. Remeshing fixes them
        (a CAD cone's tip); smoothing does not: on a noisy scan a spike or a fold is a cone point
        by this measure, and smoothing is what removes it.
    """
    if boundary not in BOUNDARY_MODES:
        raise FilterError(f"boundary mode must be one of {', '.join(BOUNDARY_MODES)}, got {boundary!r}")
    if topology is None:
        topology = Topology(surface.faces, surface.n_vertices)
    V, F, N = surface.vertices, topology.F, topology.N
    n, m = V.shape[0], F.shape[0]
    feat = feature_halfedges(V, F, N, feature_angle, min_feature_edges, geom, folded)
    bnd = N < 0
    on_boundary = topology.boundary_vertices()
    kind = np.zeros(n, dtype=np.int8)
    kind[topology.vf < 0] = FIXED
    # every curve edge once: features from the half-edge with f < g, boundary half-edges as they are
    take_f = feat & (N > np.arange(m)[:, None])
    f1, i1 = np.nonzero(take_f)
    if boundary == "slide":
        f2, i2 = np.nonzero(bnd)
    else:
        f2 = i2 = np.zeros(0, dtype=np.int64)
    cf = np.concatenate([f1, f2])
    ci = np.concatenate([i1, i2])
    CE = np.c_[F[cf, ci], F[cf, (ci + 1) % 3]].astype(np.int64)
    is_b = np.r_[np.zeros(f1.size, bool), np.ones(f2.size, bool)]
    deg = np.bincount(CE.reshape(-1), minlength=n)
    deg_b = np.bincount(CE[is_b].reshape(-1), minlength=n)
    # the (up to) two curve neighbours of every vertex
    a = np.concatenate([CE[:, 0], CE[:, 1]])
    b = np.concatenate([CE[:, 1], CE[:, 0]])
    order = np.lexsort((b, a))
    a, b = a[order], b[order]
    first = np.searchsorted(a, np.arange(n))
    prev = np.full(n, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    two = np.flatnonzero(deg == 2)
    prev[two] = b[first[two]]
    nxt[two] = b[first[two] + 1]
    slide = np.zeros(n, dtype=bool)
    slide[two] = True
    slide &= ~((deg_b > 0) & (deg_b < deg))  # a boundary and a feature meet: a corner
    # sharp turns are corners
    t1 = V[two] - V[prev[two]]
    t2 = V[nxt[two]] - V[two]
    cosang = np.einsum("ij,ij->i", t1, t2) / np.maximum(
        np.linalg.norm(t1, axis=1) * np.linalg.norm(t2, axis=1), 1e-300)
    turn = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    slide[two[turn > corner_angle]] = False
    kind[deg > 0] = FIXED
    kind[slide] = SLIDE
    if cone_deficit is not None:
        kind[cone_points(V, F, on_boundary, cone_deficit)] = FIXED
    if boundary == "fixed":
        kind[on_boundary] = FIXED
    if selected is not None:
        sel = np.asarray(selected, dtype=bool)
        if sel.shape != (n,):
            raise FilterError(f"selected must be a boolean array of {n} vertices, got shape {sel.shape}")
        kind[~sel] = FIXED
    lock = feat.copy()
    if locked is not None:
        locked = np.asarray(locked, dtype=bool)
        lock |= locked
        f, i = np.nonzero(locked)
        kind[F[f, i]] = FIXED
        kind[F[f, (i + 1) % 3]] = FIXED
    if pinned is not None:
        kind[np.asarray(pinned, dtype=bool)] = FIXED
        lock |= pinned_halfedges(F, N, pinned)
    prev[kind != SLIDE] = -1
    nxt[kind != SLIDE] = -1
    return VertexConstraints(kind=kind, curve_edges=np.ascontiguousarray(CE), curve_prev=prev,
                             curve_next=nxt, feature=feat, on_boundary=on_boundary, locked=lock)

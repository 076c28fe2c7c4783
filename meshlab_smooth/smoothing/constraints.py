"""Which vertices may move, and how: free, sliding along a curve, or fixed.

The reference thesis smooths interior vertices only and leaves boundary handling
to future work (Shinde, "A comparative study of mesh smoothing methods with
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
  edge at once, or a corner, is **fixed**; boundary vertices are fixed when
  ``boundary="fixed"``;
* every other vertex is **free**: it moves in its tangent plane and is
  projected back onto the input surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshlab_smooth.errors import FilterError

FREE, SLIDE, FIXED = 0, 1, 2
#: degrees; edges of triangles with a smaller smallest angle are never features (their normal is noise)
NOISE_ANGLE = 1e-3
#: degrees; a face's normal is trusted only if some neighbour's normal is within this angle of it
AGREE_ANGLE = 20.0
BOUNDARY_MODES = ("fixed", "slide")


def edge_dihedral_angles(surface) -> np.ndarray:
    """(e,) angle in degrees between the normals of the two faces of every edge
    of ``surface.edges`` (0 for boundary and non-manifold edges, and for edges
    next to a zero-area face)."""
    n = surface.face_normals
    cnt = surface.edge_face_count
    indptr, ef = surface.edge_faces
    out = np.zeros(len(cnt))
    two = np.flatnonzero(cnt == 2)
    f0, f1 = ef[indptr[two]], ef[indptr[two] + 1]
    d = np.einsum("ij,ij->i", n[f0], n[f1])
    ok = (np.linalg.norm(n[f0], axis=1) > 0) & (np.linalg.norm(n[f1], axis=1) > 0)
    out[two[ok]] = np.degrees(np.arccos(np.clip(d[ok], -1.0, 1.0)))
    return out


def feature_edges(surface, feature_angle: float | None, min_feature_edges: int = 3) -> np.ndarray:
    """(e,) bool: interior edges sharper than ``feature_angle`` degrees between two faces with
    trusted normals (see module docstring), that belong to a curve of at least
    ``min_feature_edges`` such edges.

    Parameters
    ----------
    surface : SurfaceMesh
        The input mesh.
    feature_angle : float or None
        Degrees; None or >= 180 means no features.
    min_feature_edges : int, default 3
        Connected groups of sharp edges smaller than this are dropped as noise.
    """
    ne = len(surface.edges)
    if feature_angle is None or feature_angle >= 180.0:
        return np.zeros(ne, dtype=bool)
    dih = edge_dihedral_angles(surface)
    two = surface.edge_face_count == 2
    sharp = (dih > float(feature_angle)) & two
    if sharp.any():
        from meshlab_smooth.quality.triangle import min_angle

        fe = surface.face_edges
        trusted = (min_angle(surface.vertices, surface.faces) >= NOISE_ANGLE)
        trusted &= ((dih < AGREE_ANGLE) & two)[fe].any(axis=1)
        sharp[np.unique(fe[~trusted])] = False
    ids = np.flatnonzero(sharp)
    if ids.size == 0 or min_feature_edges <= 1:
        return sharp
    E = surface.edges[ids]
    n = surface.n_vertices
    g = coo_matrix((np.ones(ids.size), (E[:, 0], E[:, 1])), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    comp_size = np.bincount(lab[E[:, 0]], minlength=lab.max() + 1)
    sharp[ids[comp_size[lab[E[:, 0]]] < min_feature_edges]] = False
    return sharp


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
    feature : (e,) bool
        Feature edges, indexed like ``surface.edges`` of the input (locked for flips).
    on_boundary : (n,) bool
        Input boundary vertices.
    """

    kind: np.ndarray
    curve_edges: np.ndarray
    curve_prev: np.ndarray
    curve_next: np.ndarray
    feature: np.ndarray
    on_boundary: np.ndarray

    @property
    def n_free(self) -> int:
        return int((self.kind == FREE).sum())

    @property
    def n_slide(self) -> int:
        return int((self.kind == SLIDE).sum())

    @property
    def n_fixed(self) -> int:
        return int((self.kind == FIXED).sum())


def vertex_constraints(surface, boundary: str = "fixed", feature_angle: float | None = 60.0,
                       corner_angle: float = 35.0, min_feature_edges: int = 3,
                       selected=None) -> VertexConstraints:
    """Classify the vertices of ``surface`` (see module docstring).

    Parameters
    ----------
    surface : SurfaceMesh
        Manifold input mesh.
    boundary : {"fixed", "slide"}, default "fixed"
        Boundary vertices stay put, or slide along their boundary curve.
    feature_angle : float or None, default 60
        Degrees; edges with a larger dihedral angle are features (None: no features).
    corner_angle : float, default 35
        Degrees; a curve vertex where the curve direction turns by more than this is a fixed corner.
    min_feature_edges : int, default 3
        See :func:`feature_edges`.
    selected : (n,) bool array or None, default None
        If given, unselected vertices are fixed.
    """
    if boundary not in BOUNDARY_MODES:
        raise FilterError(f"boundary mode must be one of {', '.join(BOUNDARY_MODES)}, got {boundary!r}")
    n = surface.n_vertices
    E = surface.edges
    feat = feature_edges(surface, feature_angle, min_feature_edges)
    bnd = surface.boundary_edges
    on_boundary = np.array(surface.boundary_vertices, copy=True)
    kind = np.zeros(n, dtype=np.int8)
    kind[~surface.referenced_vertices] = FIXED
    curve = feat | (bnd if boundary == "slide" else np.zeros_like(bnd))
    CE = E[curve]
    is_b = bnd[curve]
    deg = np.bincount(CE.reshape(-1), minlength=n)
    deg_b = np.bincount(CE[is_b].reshape(-1), minlength=n)
    # collect the (up to) two curve neighbours of every vertex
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
    mixed = (deg_b > 0) & (deg_b < deg)
    slide &= ~mixed
    # sharp turns are corners
    V = surface.vertices
    t1 = V[two] - V[prev[two]]
    t2 = V[nxt[two]] - V[two]
    cosang = np.einsum("ij,ij->i", t1, t2) / np.maximum(
        np.linalg.norm(t1, axis=1) * np.linalg.norm(t2, axis=1), 1e-300)
    turn = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    slide[two[turn > corner_angle]] = False
    kind[deg > 0] = FIXED
    kind[slide] = SLIDE
    if boundary == "fixed":
        kind[on_boundary] = FIXED
    if selected is not None:
        sel = np.asarray(selected, dtype=bool)
        if sel.shape != (n,):
            raise FilterError(f"selected must be a boolean array of {n} vertices, got shape {sel.shape}")
        kind[~sel] = FIXED
    prev[kind != SLIDE] = -1
    nxt[kind != SLIDE] = -1
    return VertexConstraints(kind=kind, curve_edges=np.ascontiguousarray(CE, dtype=np.int64),
                             curve_prev=prev, curve_next=nxt, feature=feat, on_boundary=on_boundary)

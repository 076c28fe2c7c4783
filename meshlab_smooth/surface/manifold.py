"""The manifold part of a surface, so that algorithms needing one still treat the rest.

MeshLab's own smoothing works on meshes with non-manifold spots; ours needs a
manifold, consistently oriented mesh (flips walk half-edges, tangent moves need
a normal). :func:`manifold_part` takes out what is not:

* faces on an edge shared by more than two faces (a "book" edge) or on an edge
  whose two faces disagree on orientation are left out;
* vertices whose remaining faces form several fans are split into one vertex
  per fan;
* every vertex of a left-out face and every vertex that had to be split is
  *held*: it keeps its position, and edges of faces touching it are not
  flipped (a flip there could create an edge that already exists elsewhere).

The part is an ordinary manifold SurfaceMesh; :func:`merge_back` puts its
result back into the full mesh (held vertices did not move, so the copies of a
split vertex agree).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshlab_smooth.surface.mesh import SurfaceMesh


@dataclass
class ManifoldPart:
    """A manifold, consistently oriented part of a surface.

    Attributes
    ----------
    surface : SurfaceMesh
        The part: face ``j`` is input face ``faces[j]``, vertex ``k`` is input vertex
        ``vertex_origin[k]``; it carries the input's vertex and face attributes.
    faces : (k,) int64
        Input faces in the part.
    vertex_origin : (n_part,) int64
        Input vertex of every part vertex (split vertices have several copies).
    held : (n_part,) bool
        Part vertices that must stay fixed, with no flip in the faces around them.
    held_input : (n,) bool
        The input vertices held (what the filters report).
    """

    surface: SurfaceMesh
    faces: np.ndarray
    vertex_origin: np.ndarray
    held: np.ndarray
    held_input: np.ndarray


def needs_part(surface: SurfaceMesh) -> bool:
    """True unless ``surface`` is manifold and consistently oriented."""
    return not (surface.is_manifold and surface.is_consistently_oriented)


def manifold_part(surface: SurfaceMesh) -> ManifoldPart:
    """The manifold part of ``surface`` (module docstring); its faces' indices must be in range."""
    n = surface.n_vertices
    bad_edge = np.zeros(len(surface.edges), dtype=bool)
    bad_edge[surface.nonmanifold_edges] = True
    bad_edge[surface.inconsistent_edges] = True
    bad_face = bad_edge[surface.face_edges].any(axis=1)
    held_input = np.zeros(n, dtype=bool)
    held_input[surface.faces[bad_face].reshape(-1)] = True
    keep = np.flatnonzero(~bad_face)
    va = surface.vertex_attributes
    fa = {k: v[keep] for k, v in surface.face_attributes.items()}
    good = SurfaceMesh(surface.vertices, surface.faces[keep], va, fa)
    split = good.nonmanifold_vertices
    held_input[split] = True
    if split.size == 0:
        part, origin = good, np.arange(n)
    else:
        # one vertex per fan: a vertex's first fan keeps its id, the others get new ones
        F = good.faces
        fans = good.corner_fans
        corner_v = F.reshape(-1)
        key = corner_v * np.int64(3 * F.shape[0] + 1) + fans.reshape(-1)
        uniq, inv = np.unique(key, return_inverse=True)
        fan_v = uniq // np.int64(3 * F.shape[0] + 1)
        first = np.r_[True, fan_v[1:] != fan_v[:-1]]
        new_id = np.where(first, fan_v, 0)
        extra = np.flatnonzero(~first)
        new_id[extra] = n + np.arange(extra.size)
        origin = np.r_[np.arange(n), fan_v[extra]]
        part = SurfaceMesh(surface.vertices[origin], new_id[inv].reshape(-1, 3),
                           {k: v[origin] for k, v in va.items()}, fa)
    return ManifoldPart(part, keep, origin, held_input[origin], held_input)


def merge_back(surface: SurfaceMesh, part: ManifoldPart, result: SurfaceMesh) -> SurfaceMesh:
    """``surface`` with the part replaced by ``result`` (a changed copy of ``part.surface`` with
    the same vertex and face counts: moved vertices, flipped faces, changed attributes)."""
    out = surface.copy()
    origin = part.vertex_origin
    V = np.array(surface.vertices, copy=True)
    V[origin] = result.vertices
    out.vertices = V
    F = np.array(surface.faces, copy=True)
    F[part.faces] = origin[result.faces]
    if not np.array_equal(F, surface.faces):
        out.faces = F
    for name, a in result.vertex_attributes.items():
        full = np.array(out.vertex_attributes.get(name, np.zeros((surface.n_vertices,) + a.shape[1:], a.dtype)))
        full[origin] = a
        out.vertex_attributes[name] = full
    for name, a in result.face_attributes.items():
        if name in out.face_attributes:
            out.face_attributes[name][part.faces] = a
    return out


def held_vertices(surface: SurfaceMesh) -> np.ndarray:
    """(n,) bool: the vertices :func:`manifold_part` holds (none for a manifold, consistently
    oriented mesh)."""
    if not needs_part(surface):
        return np.zeros(surface.n_vertices, dtype=bool)
    return manifold_part(surface).held_input

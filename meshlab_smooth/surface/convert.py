"""Conversion between :class:`SurfaceMesh` and ``pymeshlab.Mesh`` / ``trimesh.Trimesh``.

Kept across a round trip: positions, faces, vertex colour ('color', RGBA
floats in [0, 1]), vertex quality ('scalar'), vertex texture coordinates
('texcoord'), vertex and face selection ('selection', bool; read only when
something is selected), face colour ('color'), face quality ('scalar') and
wedge texture coordinates (face attribute 'wedge_texcoord', (m, 3, 2)).
pymeshlab stores colours as 8-bit RGBA, so colours come back rounded down to
multiples of 1/255 (exact when they already are). Selections, textures and
custom attributes go onto a layer through :mod:`meshlab_smooth.filters.layers`
(a ``pymeshlab.Mesh`` constructor cannot take them).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.surface.mesh import SurfaceMesh


def rgba_unit(c: np.ndarray) -> np.ndarray:
    """Colours ``c`` (k, 3 or 4) as RGBA floats clipped to [0, 1] (alpha 1 where absent)."""
    c = np.asarray(c, dtype=np.float64)
    if c.ndim == 2 and c.shape[1] == 3:
        c = np.hstack([c, np.ones((c.shape[0], 1))])
    return np.clip(c, 0.0, 1.0)


def rgba_255(c: np.ndarray) -> np.ndarray:
    """:func:`rgba_unit` scaled to 0..255 and rounded (float64; ``.astype(np.uint8)`` for bytes)."""
    return np.round(rgba_unit(c) * 255.0)


#: standard attributes: (vertex or face, name) -> the filters.layers function writing it in place
STANDARD_WRITERS = {
    ("vertex", "color"): "write_vertex_color",
    ("vertex", "scalar"): "write_vertex_quality",
    ("vertex", "texcoord"): "write_vertex_texcoords",
    ("face", "color"): "write_face_color",
    ("face", "scalar"): "write_face_quality",
    ("face", "wedge_texcoord"): "write_wedge_texcoords",
    ("vertex", "selection"): "write_vertex_selection",
    ("face", "selection"): "write_face_selection",
}


def from_pymeshlab(mesh, name: str = "mesh", attributes: bool = True) -> SurfaceMesh:
    """Copy a ``pymeshlab.Mesh`` into a new :class:`SurfaceMesh`.

    Parameters
    ----------
    mesh : pymeshlab.Mesh
        Source mesh, e.g. ``ms.current_mesh()``. All arrays are copied, so the
        result stays valid after the MeshSet is gone. A non-compact mesh
        (deleted elements) is compacted first, which modifies ``mesh`` in place.
    name : str, default "mesh"
        How the mesh is called in error messages.
    attributes : bool, default True
        Copy colours, quality, texture coordinates and selections too (False: the
        geometry only, for measures).

    Raises :class:`MeshInputError` when a face refers to a vertex that does not
    exist (pymeshlab's OFF reader, for one, keeps such faces), so that no kernel
    ever reads past the vertex array.
    """
    if not mesh.is_compact():
        mesh.compact()
    V = np.array(mesh.vertex_matrix(), dtype=np.float64, copy=True)
    F = np.array(mesh.face_matrix(), dtype=np.int64, copy=True).reshape(-1, 3)
    n, m = V.shape[0], F.shape[0]
    if m:
        bad = np.flatnonzero(((F < 0) | (F >= n)).any(axis=1))
        if bad.size:
            raise MeshInputError(
                f"{name}: {bad.size} faces refer to vertices that do not exist (the mesh has {n} vertices; "
                f"first face {int(bad[0])} = {F[bad[0]].tolist()}); the file is corrupt")
    va, fa = {}, {}
    if not attributes:
        return SurfaceMesh(V, F)
    if n and mesh.has_vertex_color():
        va["color"] = np.array(mesh.vertex_color_matrix(), dtype=np.float64, copy=True)
    if n and mesh.has_vertex_scalar():
        va["scalar"] = np.array(mesh.vertex_scalar_array(), dtype=np.float64, copy=True)
    if n and mesh.has_vertex_tex_coord():
        va["texcoord"] = np.array(mesh.vertex_tex_coord_matrix(), dtype=np.float64, copy=True)
    if n and mesh.selected_vertex_number():
        va["selection"] = np.array(mesh.vertex_selection_array(), dtype=bool, copy=True)
    if m and mesh.has_face_color():
        fa["color"] = np.array(mesh.face_color_matrix(), dtype=np.float64, copy=True)
    if m and mesh.has_face_scalar():
        fa["scalar"] = np.array(mesh.face_scalar_array(), dtype=np.float64, copy=True)
    if m and mesh.has_wedge_tex_coord():
        fa["wedge_texcoord"] = np.array(mesh.wedge_tex_coord_matrix(), dtype=np.float64, copy=True).reshape(m, 3, 2)
    if m and mesh.selected_face_number():
        fa["selection"] = np.array(mesh.face_selection_array(), dtype=bool, copy=True)
    return SurfaceMesh(V, F, va, fa)


def standard_attribute_changes(before: SurfaceMesh, after: SurfaceMesh) -> list[tuple[str, np.ndarray]]:
    """(writer name, values) for every standard attribute of ``after`` that differs from
    ``before`` (same vertices and faces); the writers are in :mod:`meshlab_smooth.filters.layers`."""
    out = []
    for (where, name), writer in STANDARD_WRITERS.items():
        new = (after.vertex_attributes if where == "vertex" else after.face_attributes).get(name)
        old = (before.vertex_attributes if where == "vertex" else before.face_attributes).get(name)
        if new is not None and (old is None or old.shape != new.shape or not np.array_equal(old, new)):
            out.append((writer, new))
    return out


def to_pymeshlab(surface: SurfaceMesh):
    """Build a new ``pymeshlab.Mesh`` from ``surface`` (arrays are copied).

    Parameters
    ----------
    surface : SurfaceMesh
        Source mesh. Standard attributes become pymeshlab components; other
        float vertex / face attributes of shape (k,) or (k, 3) become custom
        scalar / point attributes with the same name.
    """
    import pymeshlab

    n, m = surface.n_vertices, surface.n_faces
    if m and (surface.faces.min() < 0 or surface.faces.max() >= n):
        raise MeshInputError("to_pymeshlab: face indices out of range; call validate() first")
    kw = {
        "vertex_matrix": np.ascontiguousarray(surface.vertices, dtype=np.float64),
        "face_matrix": np.ascontiguousarray(surface.faces, dtype=np.int32),
    }
    va, fa = surface.vertex_attributes, surface.face_attributes
    # (attributes, name, pymeshlab.Mesh argument, columns; 0: a flat array)
    for attrs, key, arg, cols in ((va, "color", "v_color_matrix", 4), (va, "scalar", "v_scalar_array", 0),
                                  (va, "texcoord", "v_tex_coords_matrix", 2), (fa, "color", "f_color_matrix", 4),
                                  (fa, "scalar", "f_scalar_array", 0),
                                  (fa, "wedge_texcoord", "w_tex_coords_matrix", 2)):
        if key in attrs:
            a = rgba_unit(attrs[key]) if key == "color" else np.asarray(attrs[key], dtype=np.float64)
            kw[arg] = np.ascontiguousarray(a.reshape((-1, cols) if cols else -1))
    out = pymeshlab.Mesh(**kw)
    # every other numeric array becomes a custom attribute (scalar, or point for (k, 3))
    for element, attrs, standard in (("vertex", va, {"color", "scalar", "texcoord", "selection"}),
                                     ("face", fa, {"color", "scalar", "wedge_texcoord", "selection"})):
        for name, a in attrs.items():
            if name in standard or not np.issubdtype(np.asarray(a).dtype, np.number):
                continue
            a = np.ascontiguousarray(a, dtype=np.float64)
            if a.ndim == 1:
                getattr(out, f"add_{element}_custom_scalar_attribute")(a, name)
            elif a.ndim == 2 and a.shape[1] == 3:
                getattr(out, f"add_{element}_custom_point_attribute")(a, name)
    return out


def from_trimesh(tm) -> SurfaceMesh:
    """Copy a ``trimesh.Trimesh`` into a :class:`SurfaceMesh`.

    Parameters
    ----------
    tm : trimesh.Trimesh
        Source mesh. Vertex / face colours (uint8 RGBA) become 'color' floats in
        [0, 1] when they were set explicitly; texture UVs become 'texcoord'.
    """
    V = np.array(tm.vertices, dtype=np.float64, copy=True)
    F = np.array(tm.faces, dtype=np.int64, copy=True).reshape(-1, 3)
    va, fa = {}, {}
    vis = getattr(tm, "visual", None)
    kind = getattr(vis, "kind", None)
    if kind == "vertex":
        va["color"] = np.asarray(vis.vertex_colors, dtype=np.float64) / 255.0
    elif kind == "face":
        fa["color"] = np.asarray(vis.face_colors, dtype=np.float64) / 255.0
    elif kind == "texture":
        uv = getattr(vis, "uv", None)
        if uv is not None and len(uv) == len(V):
            va["texcoord"] = np.array(uv, dtype=np.float64, copy=True)
    return SurfaceMesh(V, F, va, fa)


def to_trimesh(surface: SurfaceMesh):
    """Build a ``trimesh.Trimesh`` (``process=False``: vertices are not merged)
    carrying 'color' vertex or face colours as uint8 RGBA, or 'texcoord' as UVs.

    Parameters
    ----------
    surface : SurfaceMesh
        Source mesh.
    """
    import trimesh

    va, fa = surface.vertex_attributes, surface.face_attributes
    visual = None
    if "color" in va:
        visual = trimesh.visual.ColorVisuals(vertex_colors=rgba_255(va["color"]).astype(np.uint8))
    elif "color" in fa:
        visual = trimesh.visual.ColorVisuals(face_colors=rgba_255(fa["color"]).astype(np.uint8))
    elif "texcoord" in va:
        visual = trimesh.visual.TextureVisuals(uv=np.array(va["texcoord"], dtype=np.float64))
    return trimesh.Trimesh(
        vertices=np.array(surface.vertices, copy=True),
        faces=np.array(surface.faces, copy=True),
        visual=visual,
        process=False,
    )

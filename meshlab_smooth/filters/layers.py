"""Reading and writing a MeshSet's layers without losing what the user had on them.

pymeshlab lets a layer inside a MeshSet change only through filters (its
``Mesh`` has no setters), and it gives ids to new layers only. Our filters
therefore use three mechanisms, each keeping everything MeshLab stores:

* **in place** (positions, quality, colours, texture coordinates, selections):
  the new values go into a temporary custom attribute of the layer
  (``Mesh.add_*_custom_scalar_attribute`` works on a layer), and one of
  MeshLab's own per-element function filters copies them into the real
  component (e.g. ``compute_coord_by_function(x="mls_tmp3_0", ...)``). The
  copy is exact (MeshLab's expressions and attributes are double precision).
  The layer keeps its id, selections, textures, custom attributes, transform and
  visibility. The temporary attributes stay on the layer (pymeshlab cannot
  delete a custom attribute): 8 bytes per element and value, never saved to
  files;
* **lossless copies** (``MeshSet.add_mesh(layer)``): pymeshlab's own C++ copy
  keeps everything VCG stores (selection flags, custom attributes, texture names
  and per-wedge texture indices); label, visibility, transform matrix and
  texture images are layer properties, set again (an image through MeshLab's
  ``set_texture_per_mesh``, which takes one texture: a layer with more than one
  cannot be copied whole);
* **rebuild** for a change of connectivity (flips): the new layer is made in
  a private MeshSet (geometry, colours, quality, texture coordinates, texture,
  selections and the custom attributes whose names are known), then the
  MeshSet is cleared and every layer is added back from lossless copies in id
  order, so that every id and the layer order stay as they were. When another
  layer cannot be copied whole (more than one texture) or holds custom
  attributes (a copy's would point at the original's storage, gone after the
  rebuild: :func:`holds_custom_attributes`), or the session holds rasters
  (which cannot be copied at all), the other layers are left alone instead:
  the changed layer is deleted and its new version added, with a new id at the
  end of the layer list (the filter returns the id). A failed filter or script
  puts back a layer with custom attributes rebuilt from its components, its
  named custom attributes added afresh (:func:`_add_copy`).

What cannot be kept: on a rebuild, custom attributes whose names pymeshlab
cannot report (it has no way to list them; names given to MeshLab's
``compute_new_custom_*`` filters through our MeshSet are known, and
``MeshSet.keep_custom_attribute`` names others); on a layer with more than one
texture, connectivity changes are held back (the per-face texture index is not
readable).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

import numpy as np
import pymeshlab

from meshlab_smooth.surface.convert import from_pymeshlab, rgba_255

from ..io.attributes import add_custom_attributes, read_custom_attributes
from ..io.ply import write_layer_ply
from ..io.surface import MESHLAB_LOCK, layer_ids

#: prefix of the temporary custom attributes of in-place writes
TEMP_PREFIX = "mls_tmp"


@dataclass
class LayerProperties:
    """What a copy of a layer does not carry: label, visibility, transform, texture images; and, for a
    layer with custom attributes, their named values (``custom``) and whether the copy must be put back
    without them (``rebuild_clean``, see :func:`holds_custom_attributes`)."""

    label: str
    visible: bool
    matrix: np.ndarray
    textures: dict
    custom: dict = field(default_factory=dict)
    rebuild_clean: bool = False

    @classmethod
    def of(cls, mesh: pymeshlab.Mesh) -> "LayerProperties":
        return cls(mesh.label(), bool(mesh.is_visible()), np.array(mesh.transform_matrix(), dtype=np.float64),
                   dict(mesh.textures()) if mesh.texture_number() else {})


def _layers_with_temporaries(ms) -> set[int]:
    """Ids of the layers of ``ms`` that hold temporary custom attributes of in-place writes."""
    if not hasattr(ms, "_layers_with_temporaries"):
        ms._layers_with_temporaries = set()
    return ms._layers_with_temporaries


def forget_temporaries(ms) -> None:
    """Forget the record of in-place writes: for a MeshSet whose layers are all gone (``clear``)."""
    _layers_with_temporaries(ms).clear()


def _named_custom_attributes(ms, layer_id: int) -> list[tuple[str, str]]:
    """``(kind, name)`` of the layer's named custom attributes (none on a plain pymeshlab MeshSet)."""
    return ms.custom_attribute_names(layer_id) if hasattr(ms, "custom_attribute_names") else []


def holds_custom_attributes(ms, layer_id: int) -> bool:
    """True if the layer may hold custom attributes we know of: temporary ones of in-place writes, or named
    ones (``MeshSet.custom_attribute_names``).

    Such a layer must not come back into a session as a copy made by pymeshlab's ``add_mesh`` once the
    original is gone: the copy's custom attributes keep pointing at the original's storage, and MeshLab's
    function filters (which read every custom attribute of a layer, whatever their expression names, and
    which our in-place writes use) then end the process with a segmentation fault.
    """
    return bool(_named_custom_attributes(ms, layer_id)) or layer_id in _layers_with_temporaries(ms)


def copyable(mesh: pymeshlab.Mesh) -> bool:
    """True if a copy of the layer ``mesh`` can get everything back (its texture image included)."""
    n = mesh.texture_number()
    return n == 0 or (n == 1 and mesh.has_wedge_tex_coord() and len(mesh.textures()) == 1)


class LayerCopies:
    """Copies of some layers of a MeshSet (pymeshlab's lossless C++ copy, in a private
    MeshSet) with their :class:`LayerProperties`.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
        The session.
    ids : list of int or None, default None
        Layers to copy; None: every layer.
    """

    def __init__(self, ms: pymeshlab.MeshSet, ids: list[int] | None = None) -> None:
        self.store = pymeshlab.MeshSet()
        self.entries: list[tuple[int, int, LayerProperties]] = []  # (layer id, store id, properties)
        for i in layer_ids(ms) if ids is None else ids:
            mesh = ms.mesh(i)
            self.store.add_mesh(mesh, mesh.label())
            props = LayerProperties.of(mesh)
            if holds_custom_attributes(ms, i) and copyable(mesh):
                # read now, while the original (whose storage the copy's attributes point at) exists
                props.custom = read_custom_attributes(mesh, _named_custom_attributes(ms, i))
                props.rebuild_clean = True
            self.entries.append((i, self.store.current_mesh_id(), props))
        self.current_id = ms.current_mesh_id() if ms.mesh_number() else -1

    def layers(self) -> list[tuple[int, pymeshlab.Mesh, LayerProperties]]:
        return [(i, self.store.mesh(s), props) for i, s, props in self.entries]


def rebuild(ms, layers: list[tuple[int, pymeshlab.Mesh, LayerProperties]], current_id: int) -> None:
    """Clear ``ms`` and add ``layers`` (id, mesh, properties) back so that each keeps its id.

    pymeshlab numbers layers 0, 1, ... after ``clear()``; placeholder layers fill
    the gaps left by deleted ones and are deleted again. ``ms`` is our MeshSet:
    native calls go through ``ms.native`` so its record of native filters stays
    aligned with pymeshlab's.
    """
    pymeshlab.MeshSet.clear(ms)
    forget_temporaries(ms)  # every layer comes back without them
    if not layers:
        return
    by_id = {i: (m, props) for i, m, props in layers}
    placeholders = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(max(by_id) + 1):
            if i in by_id:
                mesh, props = by_id[i]
                _add_copy(ms, mesh, props, tmp)
            else:
                ms.add_mesh(pymeshlab.Mesh(np.zeros((1, 3))), "placeholder")
                placeholders.append(i)
    for i in placeholders:
        ms.set_current_mesh(i)
        ms.delete_current_mesh()
    if current_id in by_id:
        ms.set_current_mesh(current_id)


def _add_copy(ms, mesh: pymeshlab.Mesh, props: LayerProperties, tmp: str) -> None:
    """Add a copy of ``mesh`` to ``ms`` as its new current layer with the properties ``props``. A copy
    that must come back without custom attributes (``props.rebuild_clean``) is rebuilt from its components
    (:func:`build_layer`: positions, colours, quality, texture coordinates, texture, selections), and its
    named custom attributes are added afresh from ``props.custom``."""
    if props.rebuild_clean:
        textures = props.textures if len(props.textures) == 1 else None
        scratch = build_layer(from_pymeshlab(mesh, name=props.label or "layer"), textures=textures)
        ms.add_mesh(scratch.current_mesh(), props.label)
    else:
        ms.add_mesh(mesh, props.label)
    _set_properties(ms, ms.current_mesh_id(), props, tmp)
    add_custom_attributes(ms.current_mesh(), props.custom)


def _set_properties(ms, layer_id: int, props: LayerProperties, tmp: str) -> None:
    """Give the current layer (id ``layer_id``) the transform, visibility and texture image of ``props``."""
    if not np.array_equal(props.matrix, np.eye(4)):
        ms.native("set_matrix", transformmatrix=props.matrix, compose=False, freeze=False, alllayers=False)
    if not props.visible:
        ms.set_mesh_visibility(layer_id, False)
    if len(props.textures) == 1 and ms.current_mesh().has_wedge_tex_coord():
        (name, image), = props.textures.items()
        folder = os.path.join(tmp, str(layer_id))  # the file name is the texture's name
        os.makedirs(folder, exist_ok=True)
        path = os.path.join(folder, os.path.basename(name) or "texture.png")
        image.save(path)
        # keeps the per-wedge texture indices of the copy; the image is read into memory now
        ms.native("set_texture_per_mesh", textname=path)


def restore(ms, copies: LayerCopies) -> list[str]:
    """Put back the layers in ``copies``, ids and current layer included; return the labels of
    layers whose texture images could not be put back (more than one texture)."""
    lost = [props.label for _, mesh, props in copies.layers() if len(props.textures) > 1]
    if ms.raster_number():
        # clear() would drop the rasters, which cannot be copied: swap the layers one by one
        with tempfile.TemporaryDirectory() as tmp:
            for i, mesh, props in copies.layers():
                if ms.mesh_id_exists(i):
                    ms.set_current_mesh(i)
                    ms.delete_current_mesh()
                _layers_with_temporaries(ms).discard(i)
                _add_copy(ms, mesh, props, tmp)
        return lost
    rebuild(ms, copies.layers(), copies.current_id)
    return lost


# -- in-place writes ----------------------------------------------------------------------
def _temp_names(ms, k: int) -> list[str]:
    ms._temp_counter = getattr(ms, "_temp_counter", 0) + 1
    return [f"{TEMP_PREFIX}{ms._temp_counter}_{j}" for j in range(k)]


def _add_columns(ms, columns: np.ndarray, per: str) -> list[str]:
    """Store the columns of ``columns`` (per "vertex" or per "face") as temporary custom scalar
    attributes of the current layer; return their names."""
    mesh = ms.current_mesh()
    count = mesh.vertex_number() if per == "vertex" else mesh.face_number()
    add = mesh.add_vertex_custom_scalar_attribute if per == "vertex" else mesh.add_face_custom_scalar_attribute
    columns = np.asarray(columns, dtype=np.float64).reshape(count, -1)
    names = _temp_names(ms, columns.shape[1])
    _layers_with_temporaries(ms).add(ms.current_mesh_id())
    for j, name in enumerate(names):
        add(np.ascontiguousarray(columns[:, j]), name)
    return names


def _add_vertex_columns(ms, columns: np.ndarray) -> list[str]:
    return _add_columns(ms, columns, "vertex")


def _add_face_columns(ms, columns: np.ndarray) -> list[str]:
    return _add_columns(ms, columns, "face")


def write_vertex_positions(ms, V: np.ndarray) -> None:
    """Set the current layer's vertex positions to ``V`` (n, 3), in place and exactly."""
    x, y, z = _add_vertex_columns(ms, V)
    ms.native("compute_coord_by_function", x=x, y=y, z=z, onselected=False)


def write_vertex_quality(ms, q: np.ndarray) -> None:
    """Set the current layer's per-vertex quality to ``q`` (n,), in place."""
    (name,) = _add_vertex_columns(ms, q)
    ms.native("compute_scalar_by_function_per_vertex", q=name, normalize=False, map=False, onselected=False)


def write_face_quality(ms, q: np.ndarray) -> None:
    """Set the current layer's per-face quality to ``q`` (m,), in place."""
    (name,) = _add_face_columns(ms, q)
    ms.native("compute_scalar_by_function_per_face", q=name, normalize=False, map=False, onselected=False)


def write_vertex_color(ms, rgba: np.ndarray) -> None:
    """Set the current layer's per-vertex colour to ``rgba`` (n, 3 or 4) floats in [0, 1], in place."""
    r, g, b, a = _add_vertex_columns(ms, rgba_255(rgba))
    ms.native("compute_color_by_function_per_vertex", x=r, y=g, z=b, a=a, onselected=False)


def write_face_color(ms, rgba: np.ndarray) -> None:
    """Set the current layer's per-face colour to ``rgba`` (m, 3 or 4) floats in [0, 1], in place."""
    r, g, b, a = _add_face_columns(ms, rgba_255(rgba))
    ms.native("compute_color_by_function_per_face", r=r, g=g, b=b, a=a, onselected=False)


def write_vertex_texcoords(ms, uv: np.ndarray) -> None:
    """Set the current layer's per-vertex texture coordinates to ``uv`` (n, 2), in place."""
    u, v = _add_vertex_columns(ms, uv)
    ms.native("compute_texcoord_by_function_per_vertex", u=u, v=v, onselected=False)


def write_wedge_texcoords(ms, uv: np.ndarray) -> None:
    """Set the current layer's per-wedge texture coordinates to ``uv`` (m, 3, 2), in place."""
    names = _add_face_columns(ms, np.asarray(uv, dtype=np.float64).reshape(-1, 6))
    ms.native("compute_texcoord_by_function_per_wedge", u0=names[0], v0=names[1], u1=names[2], v1=names[3],
              u2=names[4], v2=names[5], onselected=False)


def write_vertex_selection(ms, selected: np.ndarray) -> None:
    """Set the current layer's vertex selection to the boolean array ``selected`` (n,)."""
    write_selection(ms, vertex=selected)


def write_face_selection(ms, selected: np.ndarray) -> None:
    """Set the current layer's face selection to the boolean array ``selected`` (m,)."""
    write_selection(ms, face=selected)


def write_selection(ms, vertex: np.ndarray | None = None, face: np.ndarray | None = None) -> None:
    """Set the current layer's vertex and / or face selection to the boolean arrays given."""
    if vertex is not None:
        (name,) = _add_vertex_columns(ms, np.asarray(vertex, dtype=np.float64))
        ms.native("compute_selection_by_condition_per_vertex", condselect=f"{name} > 0.5")
    if face is not None:
        (name,) = _add_face_columns(ms, np.asarray(face, dtype=np.float64))
        ms.native("compute_selection_by_condition_per_face", condselect=f"{name} > 0.5")


# -- reading ---------------------------------------------------------------------------------
def read_geometry(ms) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n, 3) float64 and faces (m, 3) int64 of the current layer, C-ordered, with the
    faces checked to name existing vertices (``MeshInputError`` otherwise)."""
    mesh = ms.current_mesh()
    if not mesh.is_compact():
        mesh.compact()
    V = np.ascontiguousarray(mesh.vertex_matrix(), dtype=np.float64)
    F = np.ascontiguousarray(mesh.face_matrix(), dtype=np.int64)
    if F.size and (F.min() < 0 or F.max() >= V.shape[0]):
        from_pymeshlab(mesh, name=mesh.label() or "current mesh", attributes=False)  # raises, naming the faces
    return V, F



def carried_custom_attributes(mesh: pymeshlab.Mesh, names: set[tuple[str, str]], counts: tuple[int, int],
                              vertex_origin: np.ndarray, face_origin: np.ndarray) -> dict:
    """The named custom attributes of ``mesh`` (``counts`` = its vertex and face counts) moved to a
    new mesh whose vertex / face ``k`` comes from input element ``origin[k]`` (-1: new, gets 0)."""
    out = {}
    for (kind, name), a in read_custom_attributes(mesh, names).items():
        origin, count = (vertex_origin, counts[0]) if kind.startswith("vertex") else (face_origin, counts[1])
        if a.shape[0] != count or (origin.size and origin.max() >= count):
            continue
        keep = (origin >= 0).reshape((-1,) + (1,) * (a.ndim - 1))
        out[(kind, name)] = np.where(keep, a[np.maximum(origin, 0)], 0.0)
    return out


# -- a new layer for a change of connectivity ----------------------------------------------------
def build_layer(surface, *, textures: dict | None = None) -> pymeshlab.MeshSet:
    """A private MeshSet whose only layer is ``surface`` (SurfaceMesh) with its standard attributes
    and selections and ``textures`` (name -> ``pymeshlab.Image``; face texture index 0). Made by
    loading a PLY written with exactly these components (:mod:`meshlab_smooth.io.ply`), so nothing
    else appears on the layer. No custom attributes: they go onto the layer once it is in its
    session (:func:`meshlab_smooth.io.attributes.add_custom_attributes`; see
    :func:`replace_current_layer` for why)."""
    scratch = pymeshlab.MeshSet()
    with tempfile.TemporaryDirectory() as tmp:
        names = []
        for name, image in (textures or {}).items():
            rel = name if (name and not os.path.isabs(name) and ".." not in name.split("/")) else (
                os.path.basename(name) or "texture.png")
            os.makedirs(os.path.dirname(os.path.join(tmp, rel)), exist_ok=True)
            image.save(os.path.join(tmp, rel))
            names.append(rel)
        path = os.path.join(tmp, "layer.ply")
        write_layer_ply(path, surface, names)
        with MESHLAB_LOCK:  # MeshLab's importers change the working directory
            scratch.load_new_mesh(path)
    return scratch


def replace_current_layer(ms, scratch: pymeshlab.MeshSet, others_in_place: bool = False) -> int:
    """Make the layer of ``scratch`` (see :func:`build_layer`) the current layer of ``ms`` in
    its place: same id, label, visibility and transform, every other layer copied and added
    back with its id (module docstring). Returns the layer's id, which is new only when the
    other layers cannot be copied whole, the session holds rasters, another layer holds custom
    attributes (:func:`holds_custom_attributes`: it is left in place rather than copied), or
    ``others_in_place``."""
    cur = ms.current_mesh_id()
    props = LayerProperties.of(ms.current_mesh())
    new_mesh = scratch.current_mesh()
    props.textures = dict(new_mesh.textures()) if new_mesh.texture_number() else {}
    others = [i for i in layer_ids(ms) if i != cur]
    _layers_with_temporaries(ms).discard(cur)  # the new layer has none
    others_in_place = others_in_place or any(holds_custom_attributes(ms, i) for i in others)
    if others_in_place or ms.raster_number() or not all(copyable(ms.mesh(i)) for i in others):
        ms.delete_current_mesh()
        ms.add_mesh(new_mesh, props.label)
        new_id = ms.current_mesh_id()
        with tempfile.TemporaryDirectory() as tmp:
            _set_properties(ms, new_id, props, tmp)
        return new_id
    copies = LayerCopies(ms, others)
    rebuild(ms, copies.layers() + [(cur, new_mesh, props)], cur)
    return cur

"""Binary PLY in the layout MeshLab's reader (VCG) understands, with every per-element component.

pymeshlab's ``Mesh`` constructor always adds per-vertex colour (white) and
quality (0), and cannot take selections or texture indices. A layer loaded from
this file has exactly the components written: positions (double), vertex
colour / quality / texture coordinates / selection, face colour / quality /
selection, per-wedge texture coordinates with their texture index, and the
texture file names (``comment TextureFile``; MeshLab reads the images from the
file's folder). Selection travels in VCG's ``flags`` property (bit 0x20).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from meshlab_smooth.surface.convert import rgba_255

#: VCG's "selected" flag bit, for vertices and faces
SELECTED_FLAG = 0x20


#: attributes vertices and faces have alike: (name, PLY field, numpy dtype (and shape), PLY
#: properties, conversion of the attribute's values)
_COMMON = (
    ("color", "rgba", ("u1", (4,)), ["uchar red", "uchar green", "uchar blue", "uchar alpha"],
     lambda c: rgba_255(c).astype(np.uint8)),
    ("scalar", "quality", ("<f8",), ["double quality"], lambda q: q),
    ("selection", "flags", ("<i4",), ["int flags"], lambda sel: np.where(sel, SELECTED_FLAG, 0)),
)


def write_layer_ply(path: str | os.PathLike, surface, texture_names: list[str] | None = None,
                    texture_index: np.ndarray | None = None, comments: list[str] | None = None) -> None:
    """Write ``surface`` (SurfaceMesh) and its standard attributes (see
    :mod:`meshlab_smooth.surface.convert`) as binary little-endian PLY.

    Parameters
    ----------
    path : str or PathLike
        Output file.
    surface : SurfaceMesh
        Mesh with attributes 'color', 'scalar', 'texcoord', 'selection' (vertex) and
        'color', 'scalar', 'wedge_texcoord', 'selection' (face), each optional.
    texture_names : list of str or None, default None
        Texture file names, in texture-index order (written as ``comment TextureFile``).
    texture_index : (m,) int array or None, default None
        Texture of every face (default 0) when there are wedge texture coordinates.
    comments : list of str or None, default None
        Lines written as ``comment`` in the header (say what the colours mean).
    """
    va, fa = surface.vertex_attributes, surface.face_attributes
    n, m = surface.n_vertices, surface.n_faces
    vfields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    vprops = ["double x", "double y", "double z"]
    vvalues = {"x": surface.vertices[:, 0], "y": surface.vertices[:, 1], "z": surface.vertices[:, 2]}
    if "texcoord" in va:
        vfields.append(("uv", "<f4", (2,)))
        vprops += ["float texture_u", "float texture_v"]
        vvalues["uv"] = va["texcoord"]
    ffields = [("nv", "u1"), ("v", "<i4", (3,))]
    fprops = ["list uchar int vertex_indices"]
    fvalues = {"nv": 3, "v": surface.faces}
    if "wedge_texcoord" in fa:
        ffields += [("nt", "u1"), ("uv", "<f4", (6,)), ("texnumber", "<i4")]
        fprops += ["list uchar float texcoord", "int texnumber"]
        fvalues.update(nt=6, uv=np.asarray(fa["wedge_texcoord"]).reshape(m, 6),
                       texnumber=0 if texture_index is None else texture_index)
    for attrs, fields, props, values in ((va, vfields, vprops, vvalues), (fa, ffields, fprops, fvalues)):
        for name, field, dtype, ply_props, convert in _COMMON:
            if name in attrs:
                fields.append((field, *dtype))
                props += ply_props
                values[field] = convert(attrs[name])
    vert = np.zeros(n, dtype=vfields)
    for field, value in vvalues.items():
        vert[field] = value
    face = np.zeros(m, dtype=ffields)
    for field, value in fvalues.items():
        face[field] = value
    header = ["ply", "format binary_little_endian 1.0", "comment written by meshlab_smooth"]
    header += [f"comment {line}" for line in comments or []]
    header += [f"comment TextureFile {name}" for name in texture_names or []]
    header += [f"element vertex {n}"] + [f"property {p}" for p in vprops]
    header += [f"element face {m}"] + [f"property {p}" for p in fprops] + ["end_header"]
    with open(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(vert.tobytes())
        fh.write(face.tobytes())


# ---------------------------------------------------------------- properties MeshLab does not read
#: per-element PLY properties MeshLab's reader (VCG) or common readers give a meaning: positions,
#: normals, colours, quality, flags, radius, texture coordinates (the index and texture-coordinate
#: lists of a face are lists, never carried)
KNOWN_PROPERTIES = {
    "vertex": frozenset({
        "x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "alpha", "r", "g", "b", "a", "diffuse_red",
        "diffuse_green", "diffuse_blue", "diffuse_alpha", "quality", "flags", "radius", "texture_u", "texture_v",
        "texture_s", "texture_t", "u", "v", "s", "t", "texnumber"}),
    "face": frozenset({
        "red", "green", "blue", "alpha", "r", "g", "b", "a", "quality", "flags", "texnumber", "nx", "ny", "nz"}),
}
#: what a carried property becomes on the layer: PLY element -> custom attribute kind
EXTRA_KINDS = {"vertex": "vertex_scalar", "face": "face_scalar"}


def _extra_names(element, properties) -> list[str]:
    """The scalar properties among ``properties`` (PLY header names with their list flag:
    ``(name, is_list)``) of ``element`` that MeshLab does not read."""
    known = KNOWN_PROPERTIES.get(element)
    return [] if known is None else [name for name, is_list in properties if not is_list and name not in known]


def read_extra_properties(path: str | os.PathLike, n_vertices: int, n_faces: int) -> dict[tuple[str, str], np.ndarray]:
    """The scalar per-vertex and per-face properties of PLY file ``path`` that MeshLab does not read
    (a scan's ``confidence`` or ``intensity``, a simulation's ``temperature``): ``(kind, name) ->
    values`` with kind ``vertex_scalar`` or ``face_scalar``, values as doubles.

    pymeshlab drops them; a layer carries them as custom attributes. They are returned only where
    the element count is the layer's (``n_vertices``, ``n_faces``): the face fields of a file of
    polygons, which MeshLab splits into triangles, are named in a warning instead."""
    if not any(_extra_names(element, props) for element, props in _header_properties(path)):
        return {}  # the common case: no second read of the file
    from plyfile import PlyData

    data = PlyData.read(str(path))
    counts = {"vertex": n_vertices, "face": n_faces}
    out = {}
    for element, kind in EXTRA_KINDS.items():
        if element not in data:
            continue
        el = data[element]
        names = _extra_names(element, [(p.name, hasattr(p, "len_dtype")) for p in el.properties])
        if el.count != counts[element]:
            if names and element == "face":
                warnings.warn(f"{path}: face fields {', '.join(names)} are not read: the file's {el.count} "
                              f"faces are {n_faces} triangles on the layer", stacklevel=4)
            continue
        for name in names:
            out[(kind, name)] = np.asarray(el[name], dtype=np.float64)
    return out


def ply_header(path: str | os.PathLike) -> tuple[str, int | None]:
    """The format of PLY file ``path`` (``ascii``, ``binary_little_endian``, ``binary_big_endian``) and the
    vertex count its header declares (None if it declares none)."""
    fmt, declared = "", None
    for words in _header_words(path):
        if words[0] == "format" and len(words) > 1:
            fmt = words[1]
        if words[:2] == ["element", "vertex"] and len(words) > 2 and words[2].isdigit():
            declared = int(words[2])
    return fmt, declared


def _header_words(path: str | os.PathLike):
    """The words of every non-empty line of the PLY header of ``path``, up to ``end_header``."""
    with open(path, "rb") as fh:
        for _ in range(10000):
            line = fh.readline()
            if not line:
                return
            words = line.decode("ascii", "replace").split()
            if not words:
                continue
            if words[0] == "end_header":
                return
            yield words


def ply_positions(path: str | os.PathLike) -> np.ndarray:
    """(n, 3) vertex coordinates of PLY file ``path`` as the file holds them (plyfile), as doubles."""
    from plyfile import PlyData

    vertex = PlyData.read(str(path), mmap="r")["vertex"]
    return np.column_stack([np.asarray(vertex[c], dtype=np.float64) for c in "xyz"])


def _header_properties(path: str | os.PathLike) -> list[tuple[str, list[tuple[str, bool]]]]:
    """The elements of the PLY header of ``path`` with their properties ``(name, is_list)``."""
    elements: list[tuple[str, list[tuple[str, bool]]]] = []
    for words in _header_words(path):
        if words[0] == "element" and len(words) > 1:
            elements.append((words[1], []))
        elif words[0] == "property" and len(words) >= 3 and elements:
            elements[-1][1].append((words[-1], words[1] == "list"))
    return elements


def append_properties(path: str | os.PathLike, properties: dict[tuple[str, str], np.ndarray]) -> None:
    """Add ``(kind, name) -> values`` (as :func:`read_extra_properties` returns them) to the vertex
    and face elements of PLY file ``path`` as double properties, in place; the file keeps its format,
    comments and every other property. A name the element already has is left as it is."""
    from numpy.lib import recfunctions
    from plyfile import PlyData, PlyElement

    data = PlyData.read(str(path))
    elements = []
    for el in data.elements:
        kind = EXTRA_KINDS.get(el.name)
        extra = [(name, np.asarray(v, np.float64)) for (k, name), v in properties.items()
                 if k == kind and name not in el.data.dtype.names and len(v) == el.count]
        if extra:
            table = recfunctions.append_fields(el.data, [name for name, _ in extra], [v for _, v in extra],
                                               dtypes=["<f8"] * len(extra), usemask=False)
            el = PlyElement.describe(table, el.name, comments=el.comments)
        elements.append(el)
    PlyData(elements, text=data.text, byte_order=data.byte_order, comments=data.comments,
            obj_info=data.obj_info).write(str(path))

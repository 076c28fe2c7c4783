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

"""MeshLab projects (``.mlp``): every layer of a session, in and out.

A project is an XML file listing the layers (label, mesh file relative to the
project, visibility, transform matrix) and the rasters::

    <!DOCTYPE MeshLabDocument>
    <MeshLabProject>
     <MeshGroup>
      <MLMesh label="bone.ply" filename="bone.ply" visible="1">
       <MLMatrix44>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 </MLMatrix44>
      </MLMesh>
     </MeshGroup>
     <RasterGroup/>
    </MeshLabProject>

Reading goes through pymeshlab's ``load_project`` after every mesh file it names
was checked like any input (exists, known format, no NaN, well-formed STL).
pymeshlab's ``save_project`` writes only the XML, pointing at the files the
layers were loaded from (so a changed layer is lost) and leaving hidden layers
out; :func:`save_project` writes every layer's mesh beside the project
(``<project>_<n>_<label>``, with textures and material files) and the XML that
MeshLab and ``pymeshlab.MeshSet.load_project`` open. Rasters cannot be read
out of pymeshlab, so a saved project has none (:func:`save_project` says so).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pymeshlab

from ..errors import MeshInputError
from .surface import (
    MESHLAB_LOCK,
    WRITE_EXTENSIONS,
    attach_extra_properties,
    check_layer,
    check_loaded_layer,
    check_writable_file,
    layer_ids,
    save_mesh,
)

PROJECT_EXTENSION = "mlp"


def is_project(path: str | os.PathLike) -> bool:
    """True if ``path`` names a MeshLab project (by its extension)."""
    return Path(path).suffix.lower() == "." + PROJECT_EXTENSION


def project_layers(path: str | os.PathLike) -> list[dict]:
    """The layers a project names: dicts with label, file (absolute Path), visible, matrix."""
    p = Path(path)
    if not p.is_file():
        raise MeshInputError(f"{p}: file not found" if not p.exists() else f"{p}: is not a file")
    try:
        root = ET.fromstring(p.read_text(encoding="utf-8", errors="replace").replace(
            "<!DOCTYPE MeshLabDocument>", "", 1))
    except ET.ParseError as exc:
        raise MeshInputError(f"{p}: not a valid MeshLab project (XML error at line {exc.position[0]})") from None
    if root.tag != "MeshLabProject":
        raise MeshInputError(f"{p}: not a MeshLab project (root element <{root.tag}>)")
    layers = []
    for k, elem in enumerate(root.iter("MLMesh")):
        name = elem.get("filename")
        if not name:
            raise MeshInputError(f"{p}: layer {k + 1} names no mesh file")
        matrix = np.eye(4)
        m = elem.find("MLMatrix44")
        if m is not None and m.text and m.text.split():
            try:
                matrix = np.array([float(x) for x in m.text.split()], dtype=np.float64).reshape(4, 4)
            except ValueError:
                raise MeshInputError(f"{p}: layer {k + 1} has a bad transform matrix") from None
        layers.append({"label": elem.get("label") or Path(name).name, "file": (p.parent / name),
                       "visible": elem.get("visible", "1") != "0", "matrix": matrix})
    return layers


def load_project(ms: pymeshlab.MeshSet, path: str | os.PathLike, custom: list | None = None) -> list[int]:
    """Load every layer of the project ``path`` into ``ms``; return the new layer ids.

    Each mesh file is checked first (:func:`meshlab_smooth.io.surface.check_layer`), so a
    missing or broken one is a :class:`MeshInputError` naming the project and the file. The scalar
    fields of PLY layer files that MeshLab does not read become custom attributes
    (:func:`meshlab_smooth.io.surface.attach_extra_properties`); their ``(layer id, kind, name)``
    are appended to ``custom`` (if given).
    """
    p = Path(path)
    entries = project_layers(p)
    if not entries:
        raise MeshInputError(f"{p}: the project has no layers")
    for e in entries:
        try:
            check_layer(e["file"])  # (pymeshlab's project reader gives no per-file face count)
        except MeshInputError as exc:
            raise MeshInputError(f"{p}: layer '{e['label']}': {exc}") from None
    before = set(layer_ids(ms))
    try:
        with MESHLAB_LOCK:  # MeshLab's importers change the working directory
            pymeshlab.MeshSet.load_project(ms, str(p))
    except pymeshlab.PyMeshLabException as exc:
        raise MeshInputError(f"{p}: cannot read the project ({' '.join(str(exc).split())})") from None
    ids = [i for i in layer_ids(ms) if i not in before]
    try:
        for lid, e in zip(ids, entries):
            problem = check_loaded_layer(ms.mesh(lid))
            if problem:
                raise MeshInputError(f"{p}: layer '{e['label']}' ({e['file'].name}): {problem}")
    except MeshInputError:
        for lid in ids:
            ms.set_current_mesh(lid)
            pymeshlab.MeshSet.delete_current_mesh(ms)
        raise
    for lid, e in zip(ids, entries):
        names = attach_extra_properties(ms.mesh(lid), e["file"])
        if custom is not None:
            custom.extend((lid, kind, name) for kind, name in names)
    return ids


def write_project_file(path: str | os.PathLike, layers: list[dict]) -> Path:
    """Write the ``.mlp`` XML naming ``layers``: dicts with label, filename (relative to the
    project), and optionally visible (default True) and matrix (4x4, default identity)."""
    p = Path(path)
    root = ET.Element("MeshLabProject")
    group = ET.SubElement(root, "MeshGroup")
    for layer in layers:
        elem = ET.SubElement(group, "MLMesh", {"label": layer["label"], "filename": layer["filename"],
                                               "visible": "1" if layer.get("visible", True) else "0"})
        M = np.asarray(layer.get("matrix", np.eye(4)), dtype=np.float64)
        ET.SubElement(elem, "MLMatrix44").text = "\n" + "\n".join(
            " ".join(repr(float(x)) for x in row) + " " for row in M) + "\n"
    ET.SubElement(root, "RasterGroup")
    ET.indent(root, space=" ")
    text = "<!DOCTYPE MeshLabDocument>\n" + ET.tostring(root, encoding="unicode") + "\n"
    try:
        p.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise MeshInputError(f"{p}: cannot write the project: {exc.strerror or exc}") from None
    return p


def _safe(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", label).strip("._") or "layer"


def layer_file_names(stem: str, labels: list[str]) -> list[str]:
    """File names for the layers of project ``stem``: ``<stem>_<n>_<label>``, keeping the
    label's mesh extension when MeshLab writes it, else ``.ply``."""
    names = []
    for n, label in enumerate(labels):
        base, ext = os.path.splitext(_safe(label))
        if ext.lower().lstrip(".") not in WRITE_EXTENSIONS:
            base, ext = _safe(label), ".ply"
        names.append(f"{stem}_{n}_{base}{ext.lower()}")
    return names


def save_project(ms, path: str | os.PathLike, protect: set[Path] | None = None,
                 custom: dict | None = None) -> list[str]:
    """Write every layer of ``ms`` beside ``path`` and the project ``path`` naming them; return notes
    about what a project cannot hold (rasters).

    Parameters
    ----------
    ms : meshlab_smooth.MeshSet
        The session (its current layer is changed while saving and set back).
    path : str or PathLike
        The ``.mlp`` file to write.
    protect : set of Path or None, default None
        Files that must not be overwritten (the inputs); a layer file that would is an error.
    custom : dict or None, default None
        Layer id -> ``(kind, name)`` of its custom attributes that its PLY file gets
        (:func:`meshlab_smooth.io.surface.save_mesh`).
    """
    p = check_writable_file(path, (PROJECT_EXTENSION,))
    ids = layer_ids(ms)
    if not ids:
        raise MeshInputError(f"{p}: the session has no layer to save")
    labels = [ms.mesh(i).label() for i in ids]
    names = layer_file_names(p.stem, labels)
    protected = {q.resolve() for q in protect or ()}
    for name in names:
        if (p.parent / name).resolve() in protected:
            raise MeshInputError(f"{p}: saving layer file '{name}' would overwrite an input")
    current = ms.current_mesh_id()
    entries = []
    try:
        for lid, label, name in zip(ids, labels, names):
            ms.set_current_mesh(lid)
            save_mesh(ms, p.parent / name, custom=(custom or {}).get(lid, ()))
            mesh = ms.current_mesh()
            entries.append({"label": label, "filename": name, "visible": bool(mesh.is_visible()),
                            "matrix": np.array(mesh.transform_matrix(), dtype=np.float64)})
    finally:
        ms.set_current_mesh(current)
    write_project_file(p, entries)
    notes = []
    if ms.raster_number():
        notes.append(f"{ms.raster_number()} rasters are not saved (pymeshlab cannot read them out)")
    return notes

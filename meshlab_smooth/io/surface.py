"""Reading and writing surface meshes through pymeshlab, with clear errors.

pymeshlab reads every format MeshLab reads, but some failures are silent: a
vertex with a NaN coordinate in an OBJ is dropped together with its faces. We
check what pymeshlab cannot: the file exists and has a known extension, text
files have no NaN/inf coordinates, the mesh is not empty, and the output folder
is writable before any work is done.
"""

from __future__ import annotations

import os
import re
import threading
from pathlib import Path

import numpy as np
import pymeshlab

from ..errors import MeshInputError

#: extensions pymeshlab reads (MeshLab's importers); lower case, no dot
READ_EXTENSIONS = frozenset(
    "obj ply stl off 3ds dae gltf glb x3d x3dv wrl ptx vmi fbx apts asc bre ctm e57 gts json "
    "nvm out pts qobj tri xyz pdb 3mf".split())
#: extensions pymeshlab writes
WRITE_EXTENSIONS = frozenset("obj ply stl off 3ds dae gltf glb x3d wrl vrml ctm dxf e57 u3d idtf json xyz 3mf".split())
TEXT_EXTENSIONS = frozenset({"obj", "off", "ply", "stl", "asc", "xyz", "pts"})

_NONFINITE = re.compile(rb"(?<![A-Za-z_])([+-]?(nan|inf(inity)?))(?![A-Za-z_])", re.IGNORECASE)


def _extension(path: Path) -> str:
    return path.suffix.lower().lstrip(".")


def check_readable(path: str | os.PathLike) -> Path:
    """Return ``path`` as a Path if it is an existing mesh file of a known format."""
    p = Path(path)
    if not p.exists():
        raise MeshInputError(f"{p}: file not found")
    if p.is_dir():
        raise MeshInputError(f"{p}: is a directory, not a mesh file")
    ext = _extension(p)
    if ext in READ_EXTENSIONS and p.stat().st_size == 0:
        raise MeshInputError(f"{p}: empty file")
    if ext not in READ_EXTENSIONS:
        raise MeshInputError(
            f"{p}: unknown mesh file extension '.{ext}' (readable: {', '.join(sorted(READ_EXTENSIONS))})"
            if ext else f"{p}: file has no extension, cannot tell its format")
    return p


def check_writable_file(path: str | os.PathLike, extensions=None) -> Path:
    """Return ``path`` as a Path if a file can be written there: its folder exists and
    is writable, it is not a directory, and (if given) its extension is in ``extensions``
    (lower case, with or without the dot)."""
    p = Path(path)
    if extensions is not None:
        allowed = {e.lower().lstrip(".") for e in extensions}
        ext = _extension(p)
        if ext not in allowed:
            raise MeshInputError(
                f"{p}: cannot write files with extension '.{ext}' here (allowed: {', '.join(sorted(allowed))})")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.exists():
        raise MeshInputError(f"{p}: output folder '{folder}' does not exist")
    if not folder.is_dir():
        raise MeshInputError(f"{p}: '{folder}' is a file, not a folder")
    if p.is_dir():
        raise MeshInputError(f"{p}: output path is a directory")
    if not os.access(folder, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise MeshInputError(f"{p}: output path is not writable")
    return p


def check_writable(path: str | os.PathLike) -> Path:
    """Return ``path`` as a Path if a mesh can be written there (known format, writable folder)."""
    return check_writable_file(path, WRITE_EXTENSIONS)


def scan_nonfinite(p: Path) -> None:
    """Raise if a text mesh file spells a NaN or infinite number (pymeshlab drops such vertices)."""
    if _extension(p) not in TEXT_EXTENSIONS:
        return
    with open(p, "rb") as fh:
        data = fh.read()
    if _extension(p) in ("ply", "stl"):
        # binary PLY/STL: only the ASCII header (PLY) is text; binary data is checked after loading
        if _extension(p) == "ply":
            end = data.find(b"end_header")
            if end < 0 or b"binary" in data[:end]:
                return
        elif not data[:5].lower() == b"solid" or b"\0" in data[:1024]:
            return
    for lineno, line in enumerate(data.splitlines(), start=1):
        stripped = line.lstrip()
        if stripped.startswith(b"#") or stripped.startswith(b"comment"):
            continue
        if _NONFINITE.search(line):
            raise MeshInputError(
                f"{p}: line {lineno} has a non-finite number ({line.strip()[:60].decode(errors='replace')!r});"
                " NaN/inf coordinates are not allowed")


#: MeshLab's importers and exporters change the process's working directory to the file's
#: folder and open the bare file name, so two threads loading from different folders at once
#: (threaded Dask workers) made one fail with "Can't open file": file I/O goes one at a time.
FILE_IO_LOCK = threading.Lock()


def load_mesh(ms: pymeshlab.MeshSet, path: str | os.PathLike, require_faces: bool = True,
              **importer_params) -> int:
    """Load the mesh file ``path`` as a new layer of ``ms``; return the layer id.

    Raises MeshInputError for a missing file, unknown extension, corrupt file,
    NaN/inf coordinates, an empty mesh, or (``require_faces``) a point cloud.
    """
    p = check_readable(path)
    scan_nonfinite(p)
    try:
        with FILE_IO_LOCK:
            pymeshlab.MeshSet.load_new_mesh(ms, str(p), **importer_params)
    except pymeshlab.PyMeshLabException as exc:
        detail = " ".join(str(exc).split())
        raise MeshInputError(f"{p}: cannot read this mesh file ({detail})") from None
    mesh = ms.current_mesh()
    layer = ms.current_mesh_id()
    problem = None
    if mesh.vertex_number() == 0:
        problem = "the mesh has no vertices"
    elif require_faces and mesh.face_number() == 0:
        problem = f"the mesh has {mesh.vertex_number()} vertices and no faces (a point cloud)"
    else:
        bad = ~np.isfinite(mesh.vertex_matrix()).all(axis=1)
        if bad.any():
            ids = np.flatnonzero(bad)[:5].tolist()
            problem = f"{int(bad.sum())} vertices have NaN/inf coordinates (first ids {ids})"
    if problem:
        pymeshlab.MeshSet.delete_current_mesh(ms)
        raise MeshInputError(f"{p}: {problem}")
    return layer


def save_mesh(ms: pymeshlab.MeshSet, path: str | os.PathLike, **exporter_params) -> Path:
    """Save the current layer of ``ms`` to ``path`` (format from the extension)."""
    p = check_writable(path)
    try:
        with FILE_IO_LOCK:
            pymeshlab.MeshSet.save_current_mesh(ms, str(p), **exporter_params)
    except pymeshlab.PyMeshLabException as exc:
        raise MeshInputError(f"{p}: cannot write the mesh ({' '.join(str(exc).split())})") from None
    return p

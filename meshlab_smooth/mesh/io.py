"""Load and save a :class:`SurfaceMesh` from / to mesh files, with clear errors.

Reading goes through pymeshlab (every MeshLab importer) and falls back to
trimesh when pymeshlab cannot read the file. Failures become
:class:`~meshlab_smooth.errors.MeshInputError` naming the file: missing file,
unknown extension, corrupt file, empty mesh, non-finite coordinates (pymeshlab
silently drops OBJ vertices with NaN coordinates, so OBJ vertex lines are
checked in the text).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.surface import MESHLAB_LOCK, check_readable, check_writable, scan_nonfinite
from meshlab_smooth.mesh.cleanup import DEFAULT_MERGE_REL_TOL, merge_close_vertices
from meshlab_smooth.mesh.pymeshlab_convert import from_pymeshlab, from_trimesh, to_pymeshlab
from meshlab_smooth.mesh.surface import SurfaceMesh

#: exporter flags each format accepts (found by trying pymeshlab 2023.12); others get defaults
_SAVE_FLAGS = {
    "ply": {"save_vertex_color", "save_vertex_quality", "save_face_color", "save_face_quality",
            "save_wedge_texcoord", "save_vertex_coord"},
    "obj": {"save_vertex_color", "save_face_color", "save_wedge_texcoord", "save_vertex_coord"},
    "off": {"save_vertex_color", "save_face_color", "save_vertex_coord"},
    "stl": {"save_face_color"},
    "ctm": {"save_vertex_color", "save_vertex_quality"},
}


def _ext(p: Path) -> str:
    return p.suffix.lower().lstrip(".")


def _first_detail(exc: Exception) -> str:
    text = str(exc).strip()
    for line in text.splitlines():
        if line.lower().startswith("error details:"):
            return line.split(":", 1)[1].strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _load_pymeshlab(p: Path) -> SurfaceMesh:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    with MESHLAB_LOCK:  # MeshLab's importers change the working directory
        ms.load_new_mesh(str(p))
    return from_pymeshlab(ms.current_mesh())  # copies: the MeshSet dies here


def _load_trimesh(p: Path) -> SurfaceMesh:
    import trimesh

    tm = trimesh.load(str(p), force="mesh", process=False)
    return from_trimesh(tm)


def load_surface(
    path: str | os.PathLike,
    merge_vertices: bool | None = None,
    merge_rel_tol: float = DEFAULT_MERGE_REL_TOL,
) -> SurfaceMesh:
    """Read a triangle surface mesh file.

    Parameters
    ----------
    path : str or PathLike
        Mesh file in a format pymeshlab (or else trimesh) reads.
    merge_vertices : bool or None, default None
        Merge vertices closer than ``merge_rel_tol * bbox diagonal``
        (:func:`meshlab_smooth.mesh.cleanup.merge_close_vertices`). None merges
        for STL only, whose triangles do not share vertices.
    merge_rel_tol : float, default 1e-8
        Merge distance relative to the bounding box diagonal.

    Raises :class:`MeshInputError` for a missing file, a directory, an unknown
    extension, a file neither reader can parse, non-finite coordinates or a
    mesh without vertices or faces.
    """
    p = check_readable(path)
    ext = _ext(p)
    scan_nonfinite(p)
    try:
        surface = _load_pymeshlab(p)
    except Exception as exc_pml:  # pymeshlab raises its own exception types
        try:
            surface = _load_trimesh(p)
        except Exception:
            surface = None
        if surface is None or surface.n_faces == 0:
            raise MeshInputError(f"{p}: cannot read the mesh (corrupt or unsupported file: {_first_detail(exc_pml)})") from None
    if surface.n_vertices == 0 or surface.n_faces == 0:
        raise MeshInputError(
            f"{p}: empty mesh ({surface.n_vertices} vertices, {surface.n_faces} faces); a surface needs triangles"
        )
    bad = np.flatnonzero(~np.all(np.isfinite(surface.vertices), axis=1))
    if bad.size:
        ids = ", ".join(str(int(i)) for i in bad[:5]) + (", ..." if bad.size > 5 else "")
        raise MeshInputError(f"{p}: {bad.size} vertices have NaN or infinite coordinates (first vertex ids: {ids})")
    if merge_vertices or (merge_vertices is None and ext == "stl"):
        surface = merge_close_vertices(surface, merge_rel_tol)
    return surface


def save_surface(surface: SurfaceMesh, path: str | os.PathLike, overwrite: bool = True) -> Path:
    """Write ``surface`` to ``path`` through pymeshlab (format from the extension).

    Parameters
    ----------
    surface : SurfaceMesh
        Mesh to write; attributes go with it where the format supports them.
    path : str or PathLike
        Output file.
    overwrite : bool, default True
        If False, an existing file raises :class:`MeshInputError`. (Callers
        enforce "never overwrite the input".)

    Returns the path written. Raises :class:`MeshInputError` if the folder does
    not exist or is not writable, the path is a directory, the extension is not
    writable, or pymeshlab fails.
    """
    import pymeshlab

    p = check_writable(path)
    ext = _ext(p)
    if p.exists() and not overwrite:
        raise MeshInputError(f"{p}: file exists and overwrite=False")
    va, fa = surface.vertex_attributes, surface.face_attributes
    wanted = {
        # pymeshlab.Mesh always carries vertex colour and quality: write them only if we have them
        "save_vertex_color": "color" in va,
        "save_vertex_quality": "scalar" in va,
        "save_face_color": "color" in fa,
        "save_face_quality": "scalar" in fa,
        "save_wedge_texcoord": "wedge_texcoord" in fa,
        "save_vertex_coord": "texcoord" in va,
    }
    flags = {k: v for k, v in wanted.items() if k in _SAVE_FLAGS.get(ext, ())}
    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    try:
        with MESHLAB_LOCK:
            ms.save_current_mesh(str(p), **flags)
    except Exception as exc:
        raise MeshInputError(f"{p}: writing failed: {_first_detail(exc)}") from None
    return p

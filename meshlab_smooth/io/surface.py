"""Reading and writing surface meshes through pymeshlab, with clear errors.

pymeshlab reads every format MeshLab reads, but some failures are silent or
worse: a vertex with a NaN coordinate in an OBJ is dropped together with its
faces; a binary STL whose header claims more triangles than the file holds is
read past its end (or, with some versions, never returns); an OFF face may
refer to a vertex that does not exist, which later crashes any code indexing
the vertices. We check what pymeshlab cannot: the file exists and has a known
extension, text and binary files have no NaN/inf coordinates, a binary STL's size
matches its triangle count, the loaded mesh is not empty and its faces refer to
existing vertices, and the output folder is writable before any work is done.
"""

from __future__ import annotations

import os
import re
import threading
import warnings
from pathlib import Path

import numpy as np
import pymeshlab
import trimesh

from ..errors import MeshInputError
from ..surface.convert import from_pymeshlab, from_trimesh, to_pymeshlab
from ..surface.merge import DEFAULT_MERGE_REL_TOL, merge_close_vertices
from ..surface.mesh import SurfaceMesh
from .attributes import add_custom_attributes, read_custom_attributes
from .ply import append_properties, ply_header, ply_positions, read_extra_properties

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


_OBJ_FACE = re.compile(rb"(?m)^[ \t]*f[ \t]+([^\n#]*)")
_OBJ_VERTEX = re.compile(rb"(?m)^[ \t]*v[ \t]")
_OBJ_SLASHES = re.compile(rb"/[^\s]*")


def _check_obj_faces(p: Path, data: bytes) -> int:
    """Raise if an OBJ face names a vertex that does not exist (pymeshlab drops such a face or,
    for a negative index, takes another vertex); return the number of face lines."""
    data = data.replace(b"\\\r\n", b" ").replace(b"\\\n", b" ")  # a "\" at the end continues the line
    faces = _OBJ_FACE.findall(data)
    if not faces:
        return 0
    n = len(_OBJ_VERTEX.findall(data))
    try:
        idx = np.array(_OBJ_SLASHES.sub(b"", b" ".join(faces)).split(), dtype=np.int64)
    except ValueError:
        raise MeshInputError(f"{p}: a face line has an index that is not an integer") from None
    bad = (idx == 0) | (idx > n) | (idx < -n)
    if bad.any():
        raise MeshInputError(f"{p}: a face refers to vertex {int(idx[np.argmax(bad)])}, but the file has {n} "
                             "vertices (OBJ indices run 1..n, or -n..-1 from the end)")
    return len(faces)


def _check_off_faces(p: Path, data: bytes) -> int | None:
    """Raise if an ASCII OFF face names a vertex that does not exist (pymeshlab's reader then
    reads past its vertices and keeps or drops the face at random); return the face count."""
    lines = [ln.split(b"#", 1)[0].split() for ln in data.splitlines()]
    lines = [t for t in lines if t]
    if not lines or not lines[0][0].upper().endswith(b"OFF"):
        return None  # not the ASCII OFF this checks (pymeshlab says what is wrong)
    head = lines[0][1:] if len(lines[0]) > 1 else (lines[1] if len(lines) > 1 else [])
    start = 1 if len(lines[0]) > 1 else 2
    try:
        nv, nf = int(head[0]), int(head[1])
    except (IndexError, ValueError):
        return None
    for k, tokens in enumerate(lines[start + nv:start + nv + nf]):
        try:
            count = int(tokens[0])
            idx = [int(t) for t in tokens[1:1 + count]]
        except ValueError:
            raise MeshInputError(f"{p}: face {k} is not a list of vertex indices") from None
        bad = [i for i in idx if i < 0 or i >= nv]
        if bad or len(idx) < count:
            what = f"vertex {bad[0]}" if bad else f"{count} vertices but lists {len(idx)}"
            raise MeshInputError(f"{p}: face {k} refers to {what}, but the file has {nv} vertices (0..{nv - 1})")
    return nf


def scan_nonfinite(p: Path) -> int | None:
    """Raise if a text mesh file spells a NaN or infinite number (pymeshlab drops such vertices).

    Returns, for an OBJ or OFF, the number of its faces (every one gives at least one
    triangle: fewer faces after loading means pymeshlab dropped some), else None."""
    if _extension(p) not in TEXT_EXTENSIONS:
        return None
    with open(p, "rb") as fh:
        data = fh.read()
    if _extension(p) in ("ply", "stl"):
        # binary PLY/STL: only the ASCII header (PLY) is text; binary data is checked after loading
        if _extension(p) == "ply":
            end = data.find(b"end_header")
            if end < 0 or b"binary" in data[:end]:
                return None
        elif not data[:5].lower() == b"solid" or b"\0" in data[:1024]:
            return None
    if _NONFINITE.search(data):  # one pass in C; find the line only when there is a hit
        for lineno, line in enumerate(data.splitlines(), start=1):
            stripped = line.lstrip()
            if stripped.startswith(b"#") or stripped.startswith(b"comment"):
                continue
            if _NONFINITE.search(line):
                raise MeshInputError(
                    f"{p}: line {lineno} has a non-finite number ({line.strip()[:60].decode(errors='replace')!r});"
                    " NaN/inf coordinates are not allowed")
    if _extension(p) == "obj":
        return _check_obj_faces(p, data)
    if _extension(p) == "off":
        return _check_off_faces(p, data)
    return None


#: MeshLab's code must not run in two threads at once: its importers and exporters change the
#: process's working directory to the file's folder and open the bare file name (two threads
#: loading from different folders made one fail with "Can't open file"), and its filters share
#: plugin state (two threaded Dask workers filtering at once crashed the process). Every load,
#: save and native filter goes through this lock; re-entrant, as our filters call native ones.
MESHLAB_LOCK = threading.RLock()


def check_stl(p: Path) -> None:
    """Raise unless the STL ``p`` is ASCII or a binary STL whose size matches its triangle count."""
    size = p.stat().st_size
    with open(p, "rb") as fh:
        head = fh.read(512)
    if size >= 84:
        count = int.from_bytes(head[80:84], "little")
        if size == 84 + 50 * count:
            return  # a well-formed binary STL (even one whose header says "solid")
    text = head.lstrip()
    if text[:5].lower() == b"solid" and b"\0" not in head and (b"facet" in head.lower() or size < 512):
        return  # ASCII STL
    if size < 84:
        raise MeshInputError(f"{p}: not an STL file (too short for a binary STL and not ASCII STL)")
    raise MeshInputError(
        f"{p}: broken binary STL: the header says {count} triangles, the file holds "
        f"{(size - 84) / 50:g} ({size} bytes, {84 + 50 * count} expected)")


#: one triangle of a binary STL: normal, three corners, attribute bytes
_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def _binary_stl_nonfinite(p: Path, loaded_faces: int) -> str | None:
    """What is wrong with the corners of a binary STL (NaN/inf, which pymeshlab drops with their
    triangles), or None; an ASCII STL is checked as text (:func:`scan_nonfinite`). Read again only when
    pymeshlab's layer has fewer faces than the header's triangle count."""
    with open(p, "rb") as fh:
        head = fh.read(84)
        if len(head) < 84:
            return None
        count = int.from_bytes(head[80:84], "little")
        if p.stat().st_size != 84 + 50 * count or loaded_faces >= count:
            return None  # ASCII (check_stl has refused a broken binary file), or nothing dropped
        records = np.fromfile(fh, dtype=_STL_RECORD, count=count)
    bad = np.flatnonzero(~np.isfinite(records["corners"]).all(axis=(1, 2)))
    if not bad.size:
        return None
    return (f"{bad.size} triangles have NaN/inf corner coordinates (first triangle ids {bad[:5].tolist()}); "
            "NaN/inf coordinates are not allowed")


def _binary_ply_nonfinite(p: Path, header: tuple[str, int | None], loaded_vertices: int) -> str | None:
    """What is wrong with the vertex coordinates of a binary PLY with ``header`` (:func:`ply_header`):
    NaN/inf, which pymeshlab drops with their faces; or None. Read again only when pymeshlab's layer has
    fewer vertices than the header."""
    fmt, declared = header
    if not fmt.startswith("binary") or declared is None or loaded_vertices >= declared:
        return None
    return _nonfinite_positions(ply_positions(p)) or (
        f"pymeshlab read {loaded_vertices} of the {declared} vertices the header declares")


def _nonfinite_positions(X: np.ndarray) -> str | None:
    """What is wrong with vertex coordinates ``X`` (NaN/inf), or None."""
    bad = np.flatnonzero(~np.isfinite(X).all(axis=1))
    if not bad.size:
        return None
    return (f"{bad.size} vertices have NaN/inf coordinates (first ids {bad[:5].tolist()}); NaN/inf coordinates "
            "are not allowed")


def _big_endian_check(p: Path, header: tuple[str, int | None], mesh: pymeshlab.Mesh) -> tuple[str | None, bool]:
    """``(problem, misread)`` for ``mesh``, pymeshlab's reading of PLY file ``p`` with ``header``
    (:func:`ply_header`): NaN/inf coordinates in a big-endian file, and whether the layer's coordinates
    differ from the file's (pymeshlab 2023.12 reads a big-endian PLY's double coordinates as garbage,
    1e+178 and 1e-244 for an icosphere, silently)."""
    if header[0] != "binary_big_endian":
        return None, False
    X = ply_positions(p)
    problem = _nonfinite_positions(X)
    got = mesh.vertex_matrix()
    return problem, problem is None and (got.shape != X.shape or not np.array_equal(got, X))


def check_layer(path: str | os.PathLike) -> tuple[Path, int | None]:
    """Every check of a mesh file before pymeshlab reads it (see module docstring); returns the
    Path and, for an OBJ, its number of face lines (see :func:`scan_nonfinite`)."""
    p = check_readable(path)
    face_lines = scan_nonfinite(p)
    if _extension(p) == "stl":
        check_stl(p)
    return p, face_lines


def check_loaded_layer(mesh: pymeshlab.Mesh, require_faces: bool = False) -> str | None:
    """What is wrong with a layer just loaded, or None: no vertices, (``require_faces``) no
    faces, NaN/inf coordinates, faces naming vertices that do not exist."""
    n = mesh.vertex_number()
    if n == 0:
        return "the mesh has no vertices"
    if require_faces and mesh.face_number() == 0:
        return f"the mesh has {n} vertices and no faces (a point cloud)"
    bad = ~np.isfinite(mesh.vertex_matrix()).all(axis=1)
    if bad.any():
        ids = np.flatnonzero(bad)[:5].tolist()
        return f"{int(bad.sum())} vertices have NaN/inf coordinates (first ids {ids})"
    if mesh.face_number():
        F = mesh.face_matrix()
        out = np.flatnonzero(((F < 0) | (F >= n)).any(axis=1))
        if out.size:
            return (f"{out.size} faces refer to vertices that do not exist (the file has {n} vertices; "
                    f"face {int(out[0])} is {F[out[0]].tolist()})")
    return None


def layer_ids(ms: pymeshlab.MeshSet) -> list[int]:
    """Ids of the layers of ``ms`` in ascending order (ids can have gaps)."""
    ids, i = [], 0
    while len(ids) < ms.mesh_number():
        if ms.mesh_id_exists(i):
            ids.append(i)
        i += 1
    return ids


def _first_detail(exc: Exception) -> str:
    """The "Error details:" line of a pymeshlab exception, else its whole text on one line."""
    for line in str(exc).splitlines():
        if line.lower().startswith("error details:"):
            return line.split(":", 1)[1].strip()
    return " ".join(str(exc).split()) or type(exc).__name__


def load_mesh(ms: pymeshlab.MeshSet, path: str | os.PathLike, require_faces: bool = True,
              custom: list | None = None, **importer_params) -> int:
    """Load the mesh file ``path`` as a new layer of ``ms``; return the layer id.

    pymeshlab reads it (every MeshLab importer); a file it cannot read but trimesh can
    (some glTF and 3MF variants) comes in through trimesh. Raises MeshInputError for a
    missing file, unknown extension, corrupt file, NaN/inf coordinates, an empty mesh,
    faces naming missing vertices, or (``require_faces``) a point cloud.

    The scalar PLY properties MeshLab does not read (:func:`meshlab_smooth.io.ply.read_extra_properties`)
    become custom attributes of the layer, named as in the file; their ``(kind, name)`` are appended
    to ``custom`` (if given).
    """
    p, face_lines = check_layer(path)
    try:
        with MESHLAB_LOCK:
            pymeshlab.MeshSet.load_new_mesh(ms, str(p), **importer_params)
    except pymeshlab.PyMeshLabException as exc:
        fallback = _trimesh_mesh(p)
        if fallback is None:
            raise MeshInputError(f"{p}: cannot read this mesh file ({' '.join(str(exc).split())})") from None
        ms.add_mesh(fallback, p.name)
    header = ply_header(p) if _extension(p) == "ply" else None
    problem, misread = _big_endian_check(p, header, ms.current_mesh()) if header else (None, False)
    if problem:
        pymeshlab.MeshSet.delete_current_mesh(ms)
        raise MeshInputError(f"{p}: {problem}")
    if misread:
        fallback = _trimesh_mesh(p)
        pymeshlab.MeshSet.delete_current_mesh(ms)
        if fallback is None:
            raise MeshInputError(f"{p}: pymeshlab misreads this big-endian PLY's coordinates and trimesh cannot "
                                 "read it either; convert it to little-endian PLY")
        warnings.warn(f"{p}: pymeshlab misreads this big-endian PLY's coordinates; read through trimesh "
                      "instead (positions, faces and colours; other attributes are not read)", stacklevel=3)
        ms.add_mesh(fallback, p.name)
    layer = ms.current_mesh_id()
    problem = check_loaded_layer(ms.current_mesh(), require_faces)
    # pymeshlab drops a binary file's NaN/inf vertices with their faces, leaving holes: look at the file
    if problem is None and _extension(p) == "stl":
        problem = _binary_stl_nonfinite(p, ms.current_mesh().face_number())
    if problem is None and header:
        problem = _binary_ply_nonfinite(p, header, ms.current_mesh().vertex_number())
    if problem is None and face_lines is not None and ms.current_mesh().face_number() < face_lines:
        problem = (f"pymeshlab dropped faces: the file has {face_lines} face lines, {ms.current_mesh().face_number()} "
                   "triangles were read (a face refers to a vertex that does not exist?)")
    if problem:
        pymeshlab.MeshSet.delete_current_mesh(ms)
        raise MeshInputError(f"{p}: {problem}")
    names = attach_extra_properties(ms.current_mesh(), p)
    if custom is not None:
        custom.extend(names)
    return layer


def attach_extra_properties(mesh: pymeshlab.Mesh, path: str | os.PathLike) -> list[tuple[str, str]]:
    """Give ``mesh``, just read from ``path``, the scalar PLY properties MeshLab does not read as
    custom attributes (:func:`meshlab_smooth.io.ply.read_extra_properties`); return their
    ``(kind, name)``. Nothing for other formats."""
    p = Path(path)
    if _extension(p) != "ply":
        return []
    try:
        extra = read_extra_properties(p, mesh.vertex_number(), mesh.face_number())
    except Exception as exc:  # noqa: BLE001 - MeshLab read the file: its extras are a bonus
        warnings.warn(f"{p}: its extra PLY properties are not read ({exc})", stacklevel=3)
        return []
    add_custom_attributes(mesh, extra)
    return list(extra)


def _trimesh_mesh(p: Path) -> pymeshlab.Mesh | None:
    """The file read by trimesh as a pymeshlab Mesh, or None if trimesh cannot read it either."""
    try:
        tm = trimesh.load(str(p), force="mesh", process=False)
        surface = from_trimesh(tm)
    except Exception:  # noqa: BLE001 - any reader failure means "cannot read"
        return None
    return to_pymeshlab(surface) if surface.n_faces else None


def load_surface(path: str | os.PathLike, merge_vertices: bool | None = None,
                 merge_rel_tol: float = DEFAULT_MERGE_REL_TOL) -> SurfaceMesh:
    """Read a triangle surface mesh file into a :class:`SurfaceMesh` (with its attributes).

    Parameters
    ----------
    path : str or PathLike
        Mesh file, read exactly as :func:`load_mesh` reads it (same checks, same errors).
    merge_vertices : bool or None, default None
        Merge vertices closer than ``merge_rel_tol * bbox diagonal``
        (:func:`meshlab_smooth.surface.merge.merge_close_vertices`). None merges
        for STL only, whose triangles do not share vertices.
    merge_rel_tol : float, default 1e-8
        Merge distance relative to the bounding box diagonal.
    """
    ms = pymeshlab.MeshSet()
    load_mesh(ms, path, require_faces=False)
    p = Path(path)
    surface = from_pymeshlab(ms.current_mesh(), name=str(p))  # copies: the MeshSet dies here
    if surface.n_faces == 0:
        raise MeshInputError(
            f"{p}: empty mesh ({surface.n_vertices} vertices, {surface.n_faces} faces); a surface needs triangles")
    if merge_vertices or (merge_vertices is None and _extension(p) == "stl"):
        surface = merge_close_vertices(surface, merge_rel_tol)
    return surface


#: exporter flags each format accepts (found by trying pymeshlab 2023.12); others get defaults
_SAVE_FLAGS = {
    "ply": {"save_vertex_color", "save_vertex_quality", "save_face_color", "save_face_quality",
            "save_wedge_texcoord", "save_vertex_coord"},
    "obj": {"save_vertex_color", "save_face_color", "save_wedge_texcoord", "save_vertex_coord"},
    "off": {"save_vertex_color", "save_face_color", "save_vertex_coord"},
    "stl": {"save_face_color"},
    "ctm": {"save_vertex_color", "save_vertex_quality"},
}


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
    p = check_writable(path)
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
    flags = {k: v for k, v in wanted.items() if k in _SAVE_FLAGS.get(_extension(p), ())}
    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    try:
        with MESHLAB_LOCK:
            ms.save_current_mesh(str(p), **flags)
    except Exception as exc:  # noqa: BLE001 - pymeshlab raises its own exception types
        raise MeshInputError(f"{p}: writing failed: {_first_detail(exc)}") from None
    return p


#: formats whose exporter takes the save_vertex_color flag
_VERTEX_COLOR_FORMATS = frozenset({"ply", "obj", "off", "ctm", "wrl", "x3d"})


def _uniform_vertex_color(mesh: pymeshlab.Mesh) -> bool:
    """True when the layer has face colours and one and the same colour on every vertex (as
    pymeshlab's Mesh constructor gives): MeshLab shows vertex colours first, so such a file
    would open plain white."""
    if not (mesh.has_vertex_color() and mesh.has_face_color() and mesh.vertex_number()):
        return False
    C = mesh.vertex_color_array()
    return bool(np.all(C == C[0]))


def save_mesh(ms: pymeshlab.MeshSet, path: str | os.PathLike, custom=(), **exporter_params) -> Path:
    """Save the current layer of ``ms`` to ``path`` (format from the extension).

    A vertex colour that is the same on every vertex is left out of the file when the layer has
    face colours (unless ``save_vertex_color`` is given), so that MeshLab shows the face colours
    (e.g. the quality colours of ``compute_scalar_by_triangle_quality_per_face``). A PLY file also
    gets the layer's scalar custom attributes named in ``custom`` (``(kind, name)`` pairs, kind
    ``vertex_scalar`` or ``face_scalar``) as properties, which pymeshlab does not write."""
    p = check_writable(path)
    if (_extension(p) in _VERTEX_COLOR_FORMATS and "save_vertex_color" not in exporter_params
            and _uniform_vertex_color(ms.current_mesh())):
        exporter_params["save_vertex_color"] = False
    try:
        with MESHLAB_LOCK:
            pymeshlab.MeshSet.save_current_mesh(ms, str(p), **exporter_params)
    except pymeshlab.PyMeshLabException as exc:
        raise MeshInputError(f"{p}: cannot write the mesh ({' '.join(str(exc).split())})") from None
    extra = read_custom_attributes(ms.current_mesh(), [c for c in custom if c[0].endswith("_scalar")])
    if extra and _extension(p) == "ply":
        append_properties(p, extra)
    elif extra:
        warnings.warn(f"{p}: the layer's fields {', '.join(name for _, name in extra)} are not saved: "
                      f".{_extension(p)} files have no place for them (PLY files do)", stacklevel=3)
    return p

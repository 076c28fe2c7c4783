"""Read and write tetrahedral meshes in any volume format meshio knows.

Medit ``.mesh``, legacy VTK ``.vtk``, ``.vtu``, Gmsh ``.msh`` 2.2 and 4.1
(meshio formats ``"gmsh22"`` and ``"gmsh"``), TetGen ``.node``/``.ele`` (``"tetgen"``),
Abaqus, Nastran, Netgen, SU2, Tecplot, ... all go through meshio (N. Schlömer,
https://github.com/nschloe/meshio); nothing is parsed by hand here. The thesis
("A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and 3D",
sec. 3.2.2) reads its tetrahedral meshes from VTK and Medit files.

Only tetrahedra are kept: other cells of a mixed file are dropped with a
:class:`DroppedCellsWarning` saying how many of which type; quadratic ``tetra10``
cells keep their four corners. A file without tetrahedra, a missing file, an
unknown extension or a corrupt file raise :class:`MeshInputError` naming the file.
Region ids (``medit:ref``, ``tetgen:ref``, ``gmsh:physical``, ...) are read into
``TetMesh.cell_data`` and written back under the target format's own name (for
Gmsh 4.1, whose meshio writer keeps one tag per element block, also as named
element data).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import meshio
import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.mesh import TetMesh, warn_fixed


class DroppedCellsWarning(UserWarning):
    """Cells that are not tetrahedra were dropped while reading, or cell data
    arrays a format cannot store were dropped while writing."""


#: meshio formats that hold no volume cells.
SURFACE_ONLY_FORMATS = frozenset({"obj", "off", "ply", "stl", "wkt", "svg", "neuroglancer"})
#: Formats that store arbitrary named per-cell arrays (the others keep region ids only).
CELL_DATA_FORMATS = frozenset({"vtk", "vtu", "gmsh", "gmsh22", "tecplot", "xdmf"})
#: Region-id array name per format.
_REGION_KEY = {
    "medit": "medit:ref",
    "tetgen": "tetgen:ref",
    "gmsh": "gmsh:physical",
    "gmsh22": "gmsh:physical",
    "netgen": "netgen:index",
    "avsucd": "avsucd:material",
    "flac3d": "flac3d:zone",
}
_REGION_NAMES = tuple(dict.fromkeys(_REGION_KEY.values())) + ("region", "gmsh:geometrical")
# When an extension maps to several formats, the one we mean first.
_PREFERRED = {".msh": ["gmsh", "ansys"]}


def _formats_for(path: Path) -> list[str]:
    suffix = "".join(path.suffixes[-2:]).lower()
    for ext in (suffix, path.suffix.lower()):
        if ext in _PREFERRED:
            return list(_PREFERRED[ext])
        if ext in meshio.extension_to_filetypes:
            return list(meshio.extension_to_filetypes[ext])
    return []


def _volume_extensions() -> str:
    exts = sorted(
        ext
        for ext, fmts in meshio.extension_to_filetypes.items()
        if not set(fmts) <= SURFACE_ONLY_FORMATS
    )
    return ", ".join(exts)


def _reader(fmt: str):
    reader_map = getattr(getattr(meshio, "_helpers", None), "reader_map", None)
    if reader_map is not None and fmt in reader_map:
        return reader_map[fmt]
    # meshio.read itself calls sys.exit on a ReadError; the caller catches SystemExit
    return lambda p: meshio.read(p, file_format=fmt)


def read_tet_mesh(
    path,
    *,
    file_format: str | None = None,
    orient: str = "fix",
    unreferenced: str = "drop",
    allow_degenerate: bool = False,
    manifold_boundary: str = "error",
) -> TetMesh:
    """Read the tetrahedra of a volume mesh file.

    Parameters
    ----------
    path : str or Path
        The file; for TetGen either the ``.node`` or the ``.ele`` file of the pair.
    file_format : str, optional
        meshio format name; default deduced from the extension (``.msh`` tries
        Gmsh, then ANSYS). ``"gmsh22"`` is read as ``"gmsh"`` (one reader).
    orient, unreferenced, allow_degenerate, manifold_boundary
        Passed to :class:`TetMesh` (defaults "fix", "drop", False, "error").
        Points referenced only by dropped cells count as unreferenced.

    Returns
    -------
    TetMesh
        With ``source`` set to ``path`` and region ids / per-tet arrays in ``cell_data``.

    Raises
    ------
    MeshInputError
        Missing file, unknown extension, unreadable or corrupt file, no tetrahedra,
        or any :class:`TetMesh` validation failure (the message names the file).
    """
    path = Path(path)
    if not path.is_file():
        raise MeshInputError(f"{path}: file does not exist")
    if file_format is not None:
        fmts = ["gmsh" if file_format == "gmsh22" else file_format]
    else:
        fmts = _formats_for(path)
        if not fmts:
            raise MeshInputError(
                f"{path}: unknown mesh file extension {path.suffix!r}; "
                f"volume formats: {_volume_extensions()}"
            )
    if fmts[0] == "tetgen":
        other = path.with_suffix(".ele" if path.suffix.lower() == ".node" else ".node")
        if not other.is_file():
            raise MeshInputError(f"{path}: the TetGen pair file {other} does not exist")
    errors = []
    mesh = None
    for fmt in fmts:
        try:
            mesh = _reader(fmt)(str(path))
            break
        except (Exception, SystemExit) as exc:  # meshio raises anything on corrupt input
            errors.append(f"as {fmt}: {type(exc).__name__}: {exc}".rstrip(": "))
    if mesh is None:
        raise MeshInputError(f"{path}: cannot read the file ({'; '.join(errors)})")
    return _to_tet_mesh(
        mesh,
        path,
        orient=orient,
        unreferenced=unreferenced,
        allow_degenerate=allow_degenerate,
        manifold_boundary=manifold_boundary,
    )


def _to_tet_mesh(mesh: meshio.Mesh, path: Path, **kwargs) -> TetMesh:
    blocks, dropped = [], {}
    quadratic = 0
    for i, block in enumerate(mesh.cells):
        if block.type == "tetra":
            blocks.append((i, np.asarray(block.data)[:, :4]))
        elif block.type == "tetra10":
            blocks.append((i, np.asarray(block.data)[:, :4]))  # corners come first
            quadratic += len(block.data)
        else:
            dropped[block.type] = dropped.get(block.type, 0) + len(block.data)
    if not blocks:
        found = ", ".join(f"{n} {t}" for t, n in dropped.items()) or "none"
        raise MeshInputError(f"{path}: the file contains no tetrahedra (cells: {found})")
    tets = np.concatenate([b for _, b in blocks]).astype(np.int64)
    if dropped:
        what = ", ".join(f"{n} {t}" for t, n in dropped.items())
        warnings.warn(
            f"{path}: kept {len(tets)} tetra cells, dropped {sum(dropped.values())} other "
            f"cells ({what}); only tetrahedra are read",
            DroppedCellsWarning,
            stacklevel=3,
        )
    if quadratic:
        warnings.warn(
            f"{path}: {quadratic} quadratic tetra10 cells read as linear tets "
            "(mid-edge nodes dropped)",
            DroppedCellsWarning,
            stacklevel=3,
        )
    cell_data = {}
    for key, arrays in mesh.cell_data.items():
        parts = [np.asarray(arrays[i]) for i, _ in blocks]
        if all(p.ndim >= 1 and len(p) == len(b) for p, (_, b) in zip(parts, blocks)):
            cell_data[key] = np.concatenate(parts)
    tet = TetMesh(mesh.points[:, :3], tets, cell_data=cell_data, name=str(path), source=path, **kwargs)
    warn_fixed(tet, stacklevel=4)  # point at the caller of read_tet_mesh
    return tet


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _output_paths(path: Path, fmt: str) -> list[Path]:
    if fmt == "tetgen":
        return [path.with_suffix(".node"), path.with_suffix(".ele")]
    return [path]


def write_tet_mesh(
    path,
    tet: TetMesh,
    cell_data: dict | None = None,
    file_format: str | None = None,
    *,
    overwrite_input: bool = False,
) -> Path:
    """Write a tet mesh (and per-tet data) with meshio.

    Parameters
    ----------
    path : str or Path
        Output file; for TetGen the ``.node`` (or ``.ele``) name of the pair.
    tet : TetMesh
        The mesh; its own ``cell_data`` is written too.
    cell_data : dict str -> array (m,), optional
        Extra per-tet arrays (override same-named ones of ``tet``). Default none.
        Formats outside :data:`CELL_DATA_FORMATS` keep only a region-id array (an
        integer array named like ``medit:ref``/``region``); the dropped arrays are
        named in a :class:`DroppedCellsWarning`.
    file_format : str, optional
        meshio format name (``"gmsh22"`` for Gmsh 2.2, ``"gmsh"`` for 4.1, ...);
        default from the extension, ``.msh`` meaning Gmsh 4.1.
    overwrite_input : bool, default False
        Allow writing over ``tet.source`` (the file the mesh was read from).

    Returns
    -------
    Path of the written file.

    Raises
    ------
    MeshInputError
        Unknown extension or format, a surface-only format, writing over the input
        file without ``overwrite_input``, wrongly sized cell data, or an I/O failure.
    """
    path = Path(path)
    if not isinstance(tet, TetMesh):
        raise MeshInputError(f"{path}: write_tet_mesh needs a TetMesh, got {type(tet).__name__}")
    if file_format is None:
        fmts = _formats_for(path)
        if not fmts:
            raise MeshInputError(
                f"{path}: unknown mesh file extension {path.suffix!r}; "
                f"volume formats: {_volume_extensions()}"
            )
        fmt = fmts[0]
    else:
        fmt = file_format
    writers = getattr(getattr(meshio, "_helpers", None), "_writer_map", None)
    if writers is not None and fmt not in writers:
        raise MeshInputError(f"{path}: unknown meshio format {fmt!r}; known: {', '.join(sorted(writers))}")
    if fmt in SURFACE_ONLY_FORMATS:
        raise MeshInputError(f"{path}: format {fmt!r} cannot store tetrahedra")
    if tet.source is not None and not overwrite_input:
        src = _output_paths(tet.source, "tetgen" if tet.source.suffix in (".node", ".ele") else "")
        for out in _output_paths(path, fmt):
            if any(_same_file(out, s) for s in src):
                raise MeshInputError(
                    f"{out}: refusing to overwrite the input file of this mesh; "
                    "pass overwrite_input=True to allow it"
                )
    data = dict(tet.cell_data)
    for key, val in (cell_data or {}).items():
        data[str(key)] = val
    m = tet.n_tets
    arrays = {}
    for key, val in data.items():
        arr = np.asarray(val)
        if arr.ndim < 1 or len(arr) != m:
            raise MeshInputError(f"{path}: cell data {key!r} has {arr.shape} values for {m} tets")
        arrays[key] = arr
    arrays = _cell_data_for(fmt, arrays, m, path)
    mesh = meshio.Mesh(
        tet.points,
        [("tetra", np.asarray(tet.tets, dtype=np.int64))],
        cell_data={k: [v] for k, v in arrays.items()},
    )
    if not path.parent.is_dir():
        raise MeshInputError(f"{path}: the folder {path.parent} does not exist")
    try:
        meshio.write(str(path), mesh, file_format=fmt)
    except Exception as exc:
        raise MeshInputError(f"{path}: cannot write as {fmt}: {type(exc).__name__}: {exc}") from exc
    return path


def _region_array(arrays: dict) -> np.ndarray | None:
    for key in _REGION_NAMES + tuple(k for k in arrays if k.endswith(":ref")):
        if key in arrays and np.issubdtype(arrays[key].dtype, np.integer) and arrays[key].ndim == 1:
            return arrays[key]
    return None


def _cell_data_for(fmt: str, arrays: dict, m: int, path: Path) -> dict:
    """Adapt per-tet arrays to what ``fmt`` can store (region ids under its own name)."""
    region = _region_array(arrays)
    if fmt in ("gmsh", "gmsh22"):
        tag = np.ones(m, dtype=np.int64) if region is None else region.astype(np.int64)
        # Gmsh 2.2 has a tag per element; meshio's Gmsh 4.1 writer keeps one per
        # block, so there the region ids also go out as named element data
        out = {
            k: v
            for k, v in arrays.items()
            if not k.startswith("gmsh:") and (fmt == "gmsh" or v is not region)
        }
        # both tags given, so meshio does not append zeros with a console warning
        out["gmsh:physical"] = tag
        out["gmsh:geometrical"] = tag
        return out
    if fmt in CELL_DATA_FORMATS:
        return arrays
    keep = {}
    if region is not None and fmt in _REGION_KEY:
        keep[_REGION_KEY[fmt]] = region.astype(np.int64)
    lost = [k for k, v in arrays.items() if not (v is region and fmt in _REGION_KEY)]
    if lost:
        warnings.warn(
            f"{path}: format {fmt!r} stores no named cell data; dropped {', '.join(lost)}",
            DroppedCellsWarning,
            stacklevel=3,
        )
    return keep

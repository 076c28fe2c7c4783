"""The meshes a study runs on: files, in-memory meshes, and the default set.

Kinds (the thesis "A Comparative Study of Mesh Smoothing Methods with Flipping in
2D and 3D", ch. 4, studies the first and the last):

* ``"planar"``: a triangle mesh lying in one plane (its 2D case, sec. 4.1);
* ``"surface"``: a curved triangle surface (smoothed in its tangent planes and
  projected back, :func:`meshlab_smooth.smoothing.framework.smooth_surface`);
* ``"tet"``: a tetrahedral mesh, read from a volume file or made by TetGen from a
  closed surface "without any optimization switches" (sec. 4.3; ``mode="thesis"``
  of :func:`meshlab_smooth.tet.generate.generate_tet_mesh`).

The default set (:func:`default_inputs`) is the bundled ``sample_meshes/`` (the
~300-point planar Delaunay square of sec. 4.1, an open jittered patch and a
marching-cubes bumpy torus) plus the TetGen mesh of a coarse bumpy torus.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.surface import load_surface
from meshlab_smooth.io.volume import SURFACE_ONLY_FORMATS, read_tet_mesh
from meshlab_smooth.samples import SAMPLES, bumpy_torus_isosurface
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.tet.generate import check_closed_surface, default_max_volume, generate_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh

KINDS = ("planar", "surface", "tet")

#: bundled sample files of the default run, in report order
DEFAULT_SAMPLES = ("square_delaunay.ply", "jittered_patch.ply", "bumpy_torus.ply")
#: marching-cubes grid step of the default tet input's bumpy torus surface (about 1.7k vertices)
DEFAULT_TET_VOXEL = 0.12
#: TetGen volume bound of the default tet input, times the regular tet of the mean surface edge
DEFAULT_TET_VOLUME_FACTOR = 4.0


@dataclass
class StudyInput:
    """One mesh of a study.

    Attributes
    ----------
    name : str
        Short name used in tables, figure file names and results.json (made unique by the study).
    kind : {"planar", "surface", "tet"}
    mesh : SurfaceMesh or TetMesh
    source : str
        Where it came from (a file path, or how it was generated).
    """

    name: str
    kind: str
    mesh: SurfaceMesh | TetMesh
    source: str = ""
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise MeshInputError(f"study input {self.name!r}: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        want = TetMesh if self.kind == "tet" else SurfaceMesh
        if not isinstance(self.mesh, want):
            raise MeshInputError(
                f"study input {self.name!r}: kind {self.kind!r} needs a {want.__name__}, got {type(self.mesh).__name__}")

    @property
    def n_vertices(self) -> int:
        return int(self.mesh.n_points if self.kind == "tet" else self.mesh.n_vertices)

    @property
    def n_elements(self) -> int:
        return int(self.mesh.n_tets if self.kind == "tet" else self.mesh.n_faces)

    @property
    def points(self) -> np.ndarray:
        return self.mesh.points if self.kind == "tet" else self.mesh.vertices

    @property
    def elements(self) -> np.ndarray:
        return self.mesh.tets if self.kind == "tet" else self.mesh.faces


def is_volume_file(path: Path) -> bool:
    """True if the file extension is a volume mesh format meshio reads (not ply / obj / stl / off)."""
    import meshio

    for ext in ("".join(path.suffixes[-2:]).lower(), path.suffix.lower()):
        fmts = meshio.extension_to_filetypes.get(ext)
        if fmts:
            return not set(fmts) <= SURFACE_ONLY_FORMATS
    return path.suffix.lower() in (".node", ".ele")


def tetrahedralize(surface: SurfaceMesh, name: str, max_volume: float | None = None,
                   volume_factor: float = 1.0) -> TetMesh:
    """TetGen mesh of a closed surface without quality switches (``mode="thesis"``, thesis sec. 4.3).

    Parameters
    ----------
    surface : SurfaceMesh
        Closed, manifold, non-self-intersecting surface.
    name : str
        Named in error messages (e.g. the file path).
    max_volume : float or None, default None
        TetGen volume bound; None: ``volume_factor`` times the regular tet of the mean
        surface edge length (:func:`meshlab_smooth.tet.generate.default_max_volume`).
    volume_factor : float, default 1.0
        See ``max_volume``.
    """
    if not (volume_factor > 0 and np.isfinite(volume_factor)):
        raise MeshInputError(f"{name}: the TetGen volume factor must be a positive number, got {volume_factor}")
    if max_volume is None:
        v, f = check_closed_surface(surface.vertices, surface.faces, name=f"{name} (to tetrahedralize)")
        max_volume = volume_factor * default_max_volume(v, f)
    return generate_tet_mesh(surface.vertices, surface.faces, mode="thesis", max_volume=max_volume,
                             name=f"{name} (to tetrahedralize)")


def load_input(item, *, tets: bool = False, max_volume: float | None = None, volume_factor: float = 1.0,
               index: int = 0) -> StudyInput:
    """Make a :class:`StudyInput` of a path, a mesh object or a StudyInput.

    Parameters
    ----------
    item : str, Path, SurfaceMesh, TetMesh or StudyInput
        A surface file (ply, obj, stl, off ...), a volume file (.mesh, .vtu, .vtk, .msh,
        .node/.ele ...) or an in-memory mesh.
    tets : bool, default False
        Study surfaces as the TetGen tet mesh of their inside (they must be closed).
    max_volume : float or None, default None
        TetGen volume bound with ``tets`` (None: ``volume_factor`` times the regular tet of
        the mean surface edge).
    volume_factor : float, default 1.0
        See ``max_volume``; larger gives fewer, bigger tets.
    index : int, default 0
        Position in the input list, for the name of unnamed meshes.

    Raises
    ------
    MeshInputError
        Missing or unreadable file, or (with ``tets``) a surface that is not closed.
    """
    if isinstance(item, StudyInput):
        return item
    if isinstance(item, TetMesh):
        return StudyInput(f"tet{index}", "tet", item, source="TetMesh object")
    if isinstance(item, SurfaceMesh):
        name = f"mesh{index}"
        if tets:
            return StudyInput(name, "tet", tetrahedralize(item, name, max_volume, volume_factor), source="SurfaceMesh object -> TetGen")
        return StudyInput(name, "planar" if item.is_planar else "surface", item, source="SurfaceMesh object")
    if not isinstance(item, (str, Path)):
        raise MeshInputError(f"study input {index}: expected a file path or a mesh, got {type(item).__name__}")
    path = Path(item)
    if not path.exists():
        raise MeshInputError(f"{path}: file does not exist")
    if path.is_dir():
        raise MeshInputError(f"{path}: is a folder, not a mesh file")
    name = path.stem
    if is_volume_file(path):
        return StudyInput(name, "tet", read_tet_mesh(path), source=str(path))

    surface = load_surface(path)
    if tets:
        mesh = tetrahedralize(surface, str(path), max_volume, volume_factor)
        return StudyInput(name, "tet", mesh, source=f"{path} -> TetGen (thesis mode)")
    return StudyInput(name, "planar" if surface.is_planar else "surface", surface, source=str(path))


def sample_folder() -> Path | None:
    """The repository's ``sample_meshes/`` folder, if this is a source checkout."""
    folder = Path(__file__).resolve().parents[2] / "sample_meshes"
    return folder if folder.is_dir() else None


def default_inputs() -> list[StudyInput]:
    """The default study: the bundled sample meshes and a small TetGen tet mesh (see module docstring).

    The sample files are read from ``sample_meshes/`` when present, else made by
    their generators (:data:`meshlab_smooth.samples.SAMPLES`), which wrote them.
    """
    folder = sample_folder()
    out = []
    for i, fname in enumerate(DEFAULT_SAMPLES):
        if folder is not None and (folder / fname).is_file():
            out.append(load_input(folder / fname, index=i))
            out[-1].source = f"sample_meshes/{fname}"
        else:
            surface = SAMPLES[fname]()
            kind = "planar" if surface.is_planar else "surface"
            out.append(StudyInput(Path(fname).stem, kind, surface, source=f"generated like sample_meshes/{fname}"))
    torus = bumpy_torus_isosurface(voxel_size=DEFAULT_TET_VOXEL)
    tet = tetrahedralize(torus, "coarse bumpy torus", volume_factor=DEFAULT_TET_VOLUME_FACTOR)
    out.append(StudyInput(
        "bumpy_torus_tets", "tet", tet,
        source=(f"bumpy_torus_isosurface(voxel_size={DEFAULT_TET_VOXEL}) -> TetGen thesis mode "
                f"(pYa<V>O0, V = {DEFAULT_TET_VOLUME_FACTOR:g} x regular tet of the mean surface edge)")))
    return out

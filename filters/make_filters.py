"""Write the shipped MeshLab filter scripts of this folder.

Every script is recorded by ``meshlab_smooth.MeshSet.save_filter_script`` from a
real run on a small marching-cubes torus, so it is valid by construction (a
native filter's parameters are written by pymeshlab itself). Run from the
repository root::

    .venv/bin/python filters/make_filters.py

Scripts:

* ``surface_cleanup.mlx``: MeshLab's own cleaning (merge duplicate vertices,
  remove duplicate and zero-area faces, repair non-manifold edges by removing
  faces and non-manifold vertices by splitting them, twice, remove unreferenced
  vertices, orient faces coherently), then our best smoother (ODT with Delaunay
  flips), then the per-face min-angle quality (shown as MeshLab's face
  quality). This is the documented repair of meshes the smoothers refuse
  (zero-area faces). Every parameter is scale-free: MeshLab's Merge Close
  Vertices is left out because a script stores its threshold as an absolute
  length (exact duplicates are merged; the smoothers hold what is left);
* ``<method>_smoothing.mlx``: one smoother with its default parameters, for
  odt, cvt, average_circumcenter, aspect_ratio, angle_based, smart_laplacian and
  tangential_laplacian;
* ``delaunay_flips.mlx``: the standalone surface Delaunay flip filter;
* ``cad_cleanup.mlx``: the same repair, then quality remeshing
  (``meshing_quality_remeshing`` at its defaults: sizes from the curvature, features and
  boundaries exact, every length a fraction of the diagonal) where smoothing cannot reach (CAD
  exports: slivers between feature curves), then the per-face min-angle quality;
* ``tet_improvement.mlx``: the surface cleanup above, then TetGen (thesis mode: no
  quality switches) on the cleaned surface, our combined tet improvement and the
  tet quality summary (the boundary surface is the new current layer, the tet mesh
  is attached to it). Cleaning first matters: on the raw marching-cubes torus
  (0.05 deg triangles) the frozen boundary caps the tets, and the improvement
  spends minutes inserting nodes it cannot use.

Run one like meshlabserver: ``meshlab-smooth -i in.ply -o out.ply -s filters/surface_cleanup.mlx``.
"""

from __future__ import annotations

from pathlib import Path


import meshlab_smooth as mls
from meshlab_smooth.samples.generators import bumpy_torus_isosurface

HERE = Path(__file__).resolve().parent

#: script name -> smoothing filter recorded with its defaults
SMOOTHERS = {
    "odt_smoothing.mlx": "apply_coord_odt_smoothing",
    "cvt_smoothing.mlx": "apply_coord_cvt_smoothing",
    "average_circumcenter_smoothing.mlx": "apply_coord_average_circumcenter_smoothing",
    "aspect_ratio_smoothing.mlx": "apply_coord_aspect_ratio_smoothing",
    "angle_based_smoothing.mlx": "apply_coord_angle_based_smoothing",
    "smart_laplacian_smoothing.mlx": "apply_coord_smart_laplacian_smoothing",
    "tangential_laplacian_smoothing.mlx": "apply_coord_tangential_laplacian_smoothing",
}


def _fresh() -> mls.MeshSet:
    ms = mls.MeshSet()
    ms.add_surface(bumpy_torus_isosurface(voxel_size=0.15), "torus")
    ms.clear_filter_script()
    return ms


def _repair(ms: mls.MeshSet) -> None:
    # no Merge Close Vertices: a script stores its threshold as an absolute length, which is
    # wrong for a mesh of another size (the smoothers hold near-duplicates instead)
    ms.apply_filter("meshing_remove_duplicate_vertices")
    ms.apply_filter("meshing_remove_duplicate_faces")
    ms.apply_filter("meshing_remove_null_faces")
    ms.apply_filter("meshing_repair_non_manifold_edges", method="Remove Faces")
    ms.apply_filter("meshing_repair_non_manifold_vertices")
    ms.apply_filter("meshing_remove_unreferenced_vertices")
    # removing faces can leave new non-manifold vertices: split those too
    ms.apply_filter("meshing_repair_non_manifold_vertices")
    ms.apply_filter("meshing_re_orient_faces_coherently")


def _cleanup(ms: mls.MeshSet) -> None:
    _repair(ms)
    ms.apply_filter("apply_coord_odt_smoothing")


def write_cad_cleanup(path: Path) -> None:
    # every length of the remeshing is "auto" (0 = a fraction of the diagonal): scale-free
    ms = _fresh()
    _repair(ms)
    ms.apply_filter("meshing_quality_remeshing")
    ms.apply_filter("compute_scalar_by_triangle_quality_per_face", metric="min_angle")
    ms.save_filter_script(str(path))


def write_cleanup(path: Path) -> None:
    ms = _fresh()
    _cleanup(ms)
    ms.apply_filter("compute_scalar_by_triangle_quality_per_face", metric="min_angle")
    ms.save_filter_script(str(path))


def write_tet_improvement(path: Path) -> None:
    # TetGen needs a closed surface: the bundled torus (the small recording torus is cut open)
    ms = mls.MeshSet()
    ms.load_new_mesh(str(HERE.parent / "sample_meshes" / "bumpy_torus.ply"))
    ms.clear_filter_script()
    _cleanup(ms)
    ms.apply_filter("generate_tetrahedral_mesh")
    ms.apply_filter("apply_tet_mesh_improvement")
    ms.apply_filter("compute_tet_quality")
    ms.save_filter_script(str(path))


def write_all(folder: Path = HERE) -> list[Path]:
    """Write every script into ``folder``; return their paths."""
    out = []
    path = folder / "surface_cleanup.mlx"
    write_cleanup(path)
    out.append(path)
    for name, filter_name in SMOOTHERS.items():
        ms = _fresh()
        ms.apply_filter(filter_name)
        path = folder / name
        ms.save_filter_script(str(path))
        out.append(path)
    ms = _fresh()
    ms.apply_filter("meshing_edge_flip_by_delaunay")
    path = folder / "delaunay_flips.mlx"
    ms.save_filter_script(str(path))
    out.append(path)
    path = folder / "cad_cleanup.mlx"
    write_cad_cleanup(path)
    out.append(path)
    path = folder / "tet_improvement.mlx"
    write_tet_improvement(path)
    out.append(path)
    return out


if __name__ == "__main__":
    for p in write_all():
        print(p.relative_to(HERE.parent))

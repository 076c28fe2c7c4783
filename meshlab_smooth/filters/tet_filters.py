"""Tetrahedral-mesh filters: generate (TetGen), load, save, quality and MeshLab views.

A tet mesh lives beside a surface layer of the MeshSet (``ms.tet_meshes``). The
generator and the loader add the tet mesh's boundary surface as a new layer and
attach the :class:`~meshlab_smooth.tet.mesh.TetMesh` to it (the generator also to
the source surface layer), so every later tet filter finds it on the current layer.
Generation follows the thesis ("A Comparative Study of Mesh Smoothing Methods with
Flipping in 2D and 3D", sec. 4.3: TetGen without quality switches); the quality
measures include the solid angle of "On Measuring the Quality of 3-D Triangulation".
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from meshlab_smooth.io.inspection import (
    write_boundary_quality_ply,
    write_quality_volume,
    write_worst_tets_ply,
)

from ..errors import FilterError
from ..io.project import PROJECT_EXTENSION, write_project_file
from ..io.surface import check_writable_file
from ..io.volume import read_tet_mesh, write_tet_mesh
from ..quality.colors import describe
from ..tet.generate import check_closed_surface, default_max_volume, generate_tet_mesh, tetgen_switches
from ..tet.quality import METRICS as TET_METRICS
from ..tet.quality import quality_summary, tet_quality
from . import layers
from .params import Param
from .registry import register_filter

# radius ratio first: the sliver measure is the default, and enum indices in saved
# .mlx scripts follow this order
_METRICS = ("radius_ratio",) + tuple(m for m in TET_METRICS if m != "radius_ratio")
_METRIC_HELP = (
    "radius ratio R/(3r) (ideal 1, > 10 counts as a sliver), min/max dihedral angle in degrees "
    "(ideal 70.53), Verdict aspect ratio and aspect gamma (ideal 1), scaled Jacobian (ideal 1), "
    "signed volume, smallest vertex solid angle in steradians or normalized by the regular "
    "tet's 0.5513 sr (ideal 1)."
)


def _boundary_mesh(tet, face_quality=None):
    import pymeshlab

    v, f, _ = tet.boundary_surface()
    kwargs = {"vertex_matrix": v, "face_matrix": f.astype(np.int32)}
    if face_quality is not None:
        kwargs["f_scalar_array"] = np.asarray(face_quality, dtype=np.float64)
    return pymeshlab.Mesh(**kwargs)


def _is_boundary_layer(ms, tet) -> bool:
    """True when the current layer is this tet mesh's boundary surface as we add it."""
    mesh = ms.current_mesh()
    faces = np.asarray(mesh.face_matrix())
    _, f, _ = tet.boundary_surface()
    return faces.shape == f.shape and np.array_equal(faces, f)


@register_filter(
    name="generate_tetrahedral_mesh",
    display_name="Tetrahedral Mesh: Generate with TetGen",
    description="Fill the current closed, manifold, non-self-intersecting surface with tetrahedra "
    "using TetGen, keeping the surface as the boundary (switch Y). Mode 'thesis' uses the "
    "reference thesis's switches pYa<V>O0 (volume bound only, no quality refinement, so slivers "
    "remain); mode 'quality' uses pYq<ratio>a<V>. The tet mesh is attached to the surface layer "
    "and to a new layer holding its boundary, which becomes current. Returns the counts and the "
    "switches used.",
    category="tet",
    params=[
        Param.enum("mode", ["thesis", "quality"], "thesis", "Switch preset",
                   "thesis: pYa<V>O0 (no quality switches); quality: pYq<ratio>a<V>."),
        Param.float("max_volume", 0.0, "Max tet volume",
                    "Volume bound V of TetGen's a switch, in mesh units cubed. 0: the volume of a "
                    "regular tet whose edge is the mean surface edge length; negative: no bound."),
        Param.float("quality_ratio", 1.414, "Radius-edge bound",
                    "Radius-edge ratio bound of the quality mode (q switch).", minimum=1.0),
        Param.string("switches", "", "TetGen switches",
                     "When not empty, used verbatim instead of the preset (e.g. pq1.2a0.1Q)."),
    ],
)
def generate_tetrahedral_mesh(ms, *, mode, max_volume, quality_ratio, switches):
    source = ms.current_mesh_id()
    label = ms.current_mesh().label() or f"layer {source}"
    surface = ms.current_surface()
    v, f = surface.vertices, surface.faces
    if len(f) == 0:
        raise FilterError("generate_tetrahedral_mesh: the current layer has no faces")
    if mode == "quality" and not quality_ratio > 1.0:
        raise FilterError("generate_tetrahedral_mesh: quality_ratio must be > 1")
    if switches.strip():
        used = switches.strip()
    else:
        if max_volume == 0:
            check_closed_surface(v, f, label)
            bound = default_max_volume(v, f)
        else:
            bound = max_volume if max_volume > 0 else None
        used = tetgen_switches(mode, bound, quality_ratio)
    tet = generate_tet_mesh(v, f, switches=used, name=label)
    new_id = ms.add_surface(_boundary_mesh(tet), f"{label} tets")
    ms.set_tet_mesh(tet, source)
    ms.set_tet_mesh(tet, new_id)
    return {
        "n_points": tet.n_points,
        "n_tets": tet.n_tets,
        "n_boundary_faces": int(len(tet.boundary_faces)),
        "n_interior_points": int(len(tet.interior_vertices)),
        "switches": used,
        "layer_id": int(new_id),
    }


@register_filter(
    name="compute_tet_quality",
    display_name="Tetrahedral Mesh: Compute Quality",
    description="Compute a per-tet quality metric of the current layer's tet mesh and keep it as "
    "tet cell data (saved by save_tetrahedral_mesh). When the current layer is the tet mesh's "
    "boundary surface, each face also gets the metric of its tet as face quality. Returns the "
    "summary of every metric (min, max, mean, p1, p5, p50; tets with min dihedral under 10 and 20 "
    "degrees; slivers with radius ratio over 10; share of tets whose smallest solid angle is under "
    "the conjectured bound 0.175 pi/3 sr; inverted and degenerate counts).",
    category="tet",
    params=[Param.enum("metric", list(_METRICS), "radius_ratio", "Metric", _METRIC_HELP)],
)
def compute_tet_quality(ms, *, metric):
    tet = ms.current_tet_mesh()
    q = tet_quality(tet)
    summary = quality_summary(q)
    new = tet.copy()
    new.cell_data[metric] = q[metric]
    on_boundary_layer = _is_boundary_layer(ms, tet)
    # every layer that shares this tet mesh gets the updated one
    for lid, attached in list(ms.tet_meshes.items()):
        if attached is tet:
            ms.set_tet_mesh(new, lid)
    if on_boundary_layer:
        layers.write_face_quality(ms, q[metric][tet.boundary_face_tets])
    return summary


@register_filter(
    name="save_tetrahedral_mesh",
    display_name="Tetrahedral Mesh: Save",
    description="Save the current layer's tet mesh with meshio in any volume format (.vtu, .vtk, "
    ".mesh, .msh, .node/.ele, ...), with every quality metric as cell data where the format "
    "stores named cell data (VTK, VTU, Gmsh, Tecplot; others keep region ids only). Refuses to "
    "overwrite the file the tet mesh was loaded from unless allowed. Does not change the MeshSet.",
    category="tet",
    params=[
        Param.save_file("file_name", None, "File name", "Output file; the extension picks the format."),
        Param.string("file_format", "", "meshio format",
                     "meshio format name (gmsh22 for Gmsh 2.2, gmsh for 4.1, ...); empty: from the extension."),
        Param.bool("save_quality", True, "Save quality metrics", "Write every tet metric as cell data."),
        Param.bool("overwrite_input", False, "Overwrite the input file",
                   "Allow writing over the file the tet mesh was read from."),
    ],
)
def save_tetrahedral_mesh(ms, *, file_name, file_format, save_quality, overwrite_input):

    tet = ms.current_tet_mesh()
    fmt = file_format.strip() or None
    if save_quality:
        path = write_quality_volume(file_name, tet, file_format=fmt, overwrite_input=overwrite_input)
    else:
        path = write_tet_mesh(file_name, tet, file_format=fmt, overwrite_input=overwrite_input)
    return {"file_name": str(path), "n_points": tet.n_points, "n_tets": tet.n_tets}


@register_filter(
    name="load_tetrahedral_mesh",
    display_name="Tetrahedral Mesh: Load",
    description="Read the tetrahedra of a volume mesh file with meshio (.mesh, .vtk, .vtu, .msh, "
    ".node/.ele, ...; other cell types are dropped with a warning), add its boundary surface as a "
    "new current layer and attach the tet mesh to it. With orient=fix, tets listed in the other vertex order "
    "than their neighbours are reordered, and tets inverted by their positions in a consistently listed "
    "mesh (a tangled mesh) are kept and counted (the improvement filter untangles them first); "
    "orient=reject refuses any negative tet. Points used by no tet are dropped.",
    category="tet",
    requires_mesh=False,
    params=[
        Param.open_file("file_name", None, "File name", "Volume mesh file."),
        Param.enum("orient", ["fix", "reject"], "fix", "Inverted tets",
                   "fix: reorder the tets listed the other way, keep the tangled ones (untangled by the "
                   "improvement filter); reject: fail naming them."),
    ],
)
def load_tetrahedral_mesh(ms, *, file_name, orient):
    tet = read_tet_mesh(file_name, orient=orient)
    new_id = ms.add_surface(_boundary_mesh(tet), Path(file_name).name)
    ms.set_tet_mesh(tet, new_id)
    return {
        "n_points": tet.n_points,
        "n_tets": tet.n_tets,
        "n_boundary_faces": int(len(tet.boundary_faces)),
        "reoriented_tets": int(tet.flipped_tets.size),
        "inverted_tets": int(tet.inverted_tets.size),
        "dropped_points": int((tet.point_map < 0).sum()),
        "layer_id": int(new_id),
    }


@register_filter(
    name="save_tet_quality_ply",
    display_name="Tetrahedral Mesh: Save Quality PLYs for MeshLab",
    description="Write two PLY files for MeshLab: the boundary surface with each face's quality "
    "set to its tet's metric, and the worst tets as separate triangles shrunk toward their "
    "centroids (so interior slivers can be seen) with the same face quality. Faces are also "
    "coloured over the metric's fixed span with MeshLab's quality ramp (red = bad, blue = good: radius "
    "ratio 10..1, min dihedral 0..70.5 deg), with no vertex colour, so MeshLab shows the quality when it opens them; with a "
    "project file name, also a MeshLab project with both as layers. Does not change the MeshSet.",
    category="tet",
    params=[
        Param.save_file("file_name", None, "Boundary PLY", "PLY of the boundary surface."),
        Param.save_file("worst_file_name", "", "Worst tets PLY",
                        "PLY of the worst tets; empty: <file_name stem>_worst.ply."),
        Param.enum("metric", list(_METRICS), "radius_ratio", "Metric", _METRIC_HELP),
        Param.int("worst_count", 100, "Worst tets", "How many of the worst tets to write.", minimum=1),
        Param.float("shrink", 0.7, "Shrink factor",
                    "Scale of each worst tet about its centroid, in (0, 1].", minimum=0.01, maximum=1.0),
        Param.save_file("project_file_name", "", "MeshLab project",
                        "Also a MeshLab project (.mlp) with the two PLYs as layers; empty: none."),
    ],
)
def save_tet_quality_ply(ms, *, file_name, worst_file_name, metric, worst_count, shrink, project_file_name):

    tet = ms.current_tet_mesh()
    path = Path(file_name)
    worst = Path(worst_file_name) if worst_file_name.strip() else path.with_name(path.stem + "_worst.ply")
    if worst == path:
        raise FilterError("save_tet_quality_ply: worst_file_name must differ from file_name")
    project = Path(project_file_name) if project_file_name.strip() else None
    if project is not None:
        check_writable_file(project, (PROJECT_EXTENSION,))
    q = tet_quality(tet, metrics=[metric])
    write_boundary_quality_ply(path, tet, metric, q)
    n = write_worst_tets_ply(worst, tet, metric, q, count=worst_count, shrink=shrink)
    out = {"file_name": str(path), "worst_file_name": str(worst), "worst_tets": n,
           "colors": describe(metric, q[metric])}
    if project is not None:
        layers_ = [{"label": "boundary", "filename": os.path.relpath(path.resolve(), project.resolve().parent)}]
        if n:
            layers_.append({"label": f"worst {n} tets",
                            "filename": os.path.relpath(worst.resolve(), project.resolve().parent)})
        write_project_file(project, layers_)
        out["project_file_name"] = str(project)
    return out

"""Delaunay filters: planar re-triangulation and Delaunay tetrahedralization of
the current layer's vertices.

Both use the exact-predicate constructions of :mod:`meshlab_smooth.delaunay`
(Bowyer-Watson or flips, the thesis Ch. 2.1 and 3) and skip duplicate vertices
closer than ``tolerance`` times the bounding-box diagonal (the thesis uses
1e-8). The tetrahedralization is attached to the MeshSet like the other tet
generators (:mod:`meshlab_smooth.filters.tet_filters`): the
:class:`~meshlab_smooth.tet.mesh.TetMesh` goes to the source layer and to a new
layer holding its boundary (the convex hull), which becomes current.
"""

from __future__ import annotations

import numpy as np

from ..delaunay import delaunay_2d, delaunay_3d
from ..errors import FilterError, GeometryError
from ..tet.mesh import TetMesh
from .params import Param
from .registry import register_filter

_AXES = {"xy": (0, 1, 2), "yz": (1, 2, 0), "xz": (0, 2, 1)}


def _plane_coordinates(v, plane, planarity_tolerance):
    """2D coordinates of the vertices ``v`` in their plane.

    Returns (uv, normal, deviation): the planar coordinates, the unit normal
    whose direction makes (u, v, normal) right-handed, and the largest distance
    of a vertex from the plane. Axis planes (given, or detected as the fitted
    plane with an axis normal) use two raw coordinates, so no rounding is added.
    Raises FilterError when the vertices are not planar within
    ``planarity_tolerance`` times the bounding-box diagonal.
    """
    diag = float(np.linalg.norm(v.max(0) - v.min(0)))
    if plane == "auto":
        c = v.mean(axis=0)
        _, _, vt = np.linalg.svd(v - c, full_matrices=False)
        normal = vt[2]
        axis = int(np.argmax(np.abs(normal)))
        if np.ptp(v[:, axis]) == 0:  # exactly in a coordinate plane: keep raw coordinates
            plane = {2: "xy", 0: "yz", 1: "xz"}[axis]
        else:
            dev = float(np.abs((v - c) @ normal).max())
            if dev > planarity_tolerance * diag:
                raise FilterError(
                    f"generate_delaunay_triangulation_2d: the vertices are not planar: the farthest is "
                    f"{dev:.3g} from the best-fit plane (normal {np.round(normal, 6).tolist()}), more "
                    f"than planarity_tolerance * diagonal = {planarity_tolerance * diag:.3g}"
                )
            u = vt[0]
            w = np.cross(normal, u)
            return np.stack([(v - c) @ u, (v - c) @ w], axis=1), normal, dev
    i, j, k = _AXES[plane]
    dev = 0.5 * float(np.ptp(v[:, k]))
    if dev > planarity_tolerance * diag:
        raise FilterError(
            f"generate_delaunay_triangulation_2d: the vertices are not planar in the {plane} plane: "
            f"their {'xyz'[k]} coordinates span {2 * dev:.3g}, more than 2 * planarity_tolerance * "
            f"diagonal = {2 * planarity_tolerance * diag:.3g}"
        )
    normal = np.zeros(3)
    normal[k] = 1.0 if plane != "xz" else -1.0  # (x, z, -y) is right-handed
    return np.ascontiguousarray(v[:, [i, j]]), normal, dev


def _boundary_edges(faces):
    """Edges used by exactly one face (as sorted vertex pairs)."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    return uniq[count == 1]


@register_filter(
    name="generate_delaunay_triangulation_2d",
    display_name="Delaunay Triangulation: Planar Re-triangulation",
    description="Replace the faces of the current planar mesh by the Delaunay triangulation of its "
    "vertices (exact predicates; cocircular ties broken by symbolic perturbation). The plane is "
    "fitted to the vertices (auto) or given; the filter fails if a vertex is farther from it than "
    "planarity_tolerance times the bounding-box diagonal. Vertices are kept unchanged (duplicates "
    "within the tolerance become unreferenced); the new faces are oriented like the old ones. With "
    "constrain_boundary the boundary edges of the current faces are kept as edges (constrained "
    "Delaunay, recovered by flips as in the thesis). Returns the counts, the plane normal and the "
    "largest distance to the plane.",
    category="delaunay",
    params=[
        Param.enum("plane", ["auto", "xy", "yz", "xz"], "auto", "Plane",
                   "auto: best-fit plane of the vertices; otherwise the coordinate plane."),
        Param.enum("method", ["bowyer_watson", "lawson"], "bowyer_watson", "Method",
                   "Bowyer-Watson cavities or Lawson 1-3 split and edge flips."),
        Param.float("tolerance", 1e-8, "Duplicate tolerance",
                    "Vertices closer than this times the bounding-box diagonal to an earlier one are "
                    "skipped.", minimum=0.0),
        Param.float("planarity_tolerance", 1e-6, "Planarity tolerance",
                    "Largest allowed distance from the plane, relative to the bounding-box diagonal.",
                    minimum=0.0),
        Param.bool("constrain_boundary", False, "Keep boundary edges",
                   "Recover the boundary edges of the current faces as constrained segments."),
    ],
)
def generate_delaunay_triangulation_2d(ms, *, plane, method, tolerance, planarity_tolerance, constrain_boundary):
    import pymeshlab

    mesh = ms.current_mesh()
    v = np.array(mesh.vertex_matrix(), dtype=np.float64)
    old_faces = np.array(mesh.face_matrix(), dtype=np.int64)
    if len(v) < 3:
        raise FilterError(f"generate_delaunay_triangulation_2d: need at least 3 vertices, the layer has {len(v)}")
    uv, normal, dev = _plane_coordinates(v, plane, planarity_tolerance)
    segments = None
    if constrain_boundary:
        if len(old_faces) == 0:
            raise FilterError("generate_delaunay_triangulation_2d: constrain_boundary needs faces on the current layer")
        segments = _boundary_edges(old_faces)
    try:
        res = delaunay_2d(uv, segments=segments, method=method, tolerance=tolerance)
    except GeometryError as exc:
        raise FilterError(f"generate_delaunay_triangulation_2d: {exc}") from None
    faces = res.triangles
    # Keep the orientation of the input faces: counterclockwise in (u, v) means
    # the face normal is `normal`; flip everything if the old faces mostly face away.
    if len(old_faces):
        a, b, c = (v[old_faces[:, k]] for k in range(3))
        if float(np.cross(b - a, c - a).sum(axis=0) @ normal) < 0:
            faces = faces[:, [0, 2, 1]]
            normal = -normal
    kwargs = {"vertex_matrix": v, "face_matrix": faces.astype(np.int32)}
    if mesh.has_vertex_color():
        kwargs["v_color_matrix"] = np.array(mesh.vertex_color_matrix(), dtype=np.float64)
    if mesh.has_vertex_scalar():
        kwargs["v_scalar_array"] = np.array(mesh.vertex_scalar_array(), dtype=np.float64)
    ms.replace_current_mesh(pymeshlab.Mesh(**kwargs))
    return {
        "n_triangles": int(len(faces)),
        "n_vertices": int(len(v)),
        "n_skipped": int(len(res.skipped)),
        "n_constrained_edges": int(len(res.segments)),
        "normal": [float(x) for x in normal],
        "max_plane_distance": float(dev),
    }


@register_filter(
    name="generate_delaunay_tetrahedralization",
    display_name="Delaunay Tetrahedralization: Convex Hull of Vertices",
    description="Build the Delaunay tetrahedralization of the current layer's vertices (exact "
    "predicates; cospherical ties broken by symbolic perturbation, so grids and points on spheres "
    "work). Faces are ignored: the result fills the convex hull. The tet mesh is attached to the "
    "current layer and to a new layer holding its boundary, which becomes current, like "
    "generate_tetrahedral_mesh. Duplicate vertices within the tolerance are left out. Returns the "
    "counts.",
    category="delaunay",
    params=[
        Param.enum("method", ["bowyer_watson", "flips"], "bowyer_watson", "Method",
                   "Bowyer-Watson cavities or 1-4 split with 2-3/3-2/4-4 flips."),
        Param.float("tolerance", 1e-8, "Duplicate tolerance",
                    "Vertices closer than this times the bounding-box diagonal to an earlier one are "
                    "skipped.", minimum=0.0),
    ],
)
def generate_delaunay_tetrahedralization(ms, *, method, tolerance):
    import pymeshlab


    source = ms.current_mesh_id()
    mesh = ms.current_mesh()
    label = mesh.label() or f"layer {source}"
    v = np.array(mesh.vertex_matrix(), dtype=np.float64)
    try:
        res = delaunay_3d(v, method=method, tolerance=tolerance)
    except GeometryError as exc:
        raise FilterError(f"generate_delaunay_tetrahedralization: {exc}") from None
    # TetMesh drops the skipped (unreferenced) vertices and checks the result.
    tet = TetMesh(v, res.tets, orient="reject", name=f"{label} Delaunay")
    bv, bf, _ = tet.boundary_surface()
    new_id = ms.add_surface(pymeshlab.Mesh(vertex_matrix=bv, face_matrix=bf.astype(np.int32)), f"{label} delaunay tets")
    ms.set_tet_mesh(tet, source)
    ms.set_tet_mesh(tet, new_id)
    return {
        "n_points": int(tet.n_points),
        "n_tets": int(tet.n_tets),
        "n_skipped": int(len(res.skipped)),
        "n_boundary_faces": int(len(tet.boundary_faces)),
        "layer_id": int(new_id),
    }

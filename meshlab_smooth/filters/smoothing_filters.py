"""Surface smoothing filters (one per method) and the standalone Delaunay flip filter.

Each ``apply_coord_<method>_smoothing`` filter runs
:func:`meshlab_smooth.smoothing.smooth_surface` on the current layer: the
reference thesis's smoothing framework with immediate Delaunay flipping
(T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D
and 3D", Algorithms 1 and 2), on curved surfaces by moving in the tangent
plane and projecting back onto the input surface. pymeshlab's own
``apply_coord_laplacian_smoothing`` is untouched; our tangential Laplacian is
``apply_coord_tangential_laplacian_smoothing``.

The filters keep the vertex count and order and everything on the layer:
per-vertex and per-face colour, quality and selection, custom attributes,
textures (texture seams stay where they are and the texture coordinates of moved
vertices are re-sampled, so the texture stays on the surface), transform and
visibility; a flip reuses its two face slots, so per-face data follows them.
Everything is computed first and the layer changes once, in place when no edge
flipped (:mod:`meshlab_smooth.filters.layers`). Non-manifold spots and
orientation flips are held (their vertices stay, no flip touches their faces)
and counted in the result's ``held_vertices``. Zero-area faces and NaN
coordinates are refused with a :class:`~meshlab_smooth.errors.MeshInputError`
that says what and where (run ``filters/surface_cleanup.mlx`` first).
"""

from __future__ import annotations

import numpy as np
import pymeshlab

from meshlab_smooth.surface.manifold import held_vertices

from ..errors import FilterError
from ..flips.surface_flip import flip_to_delaunay
from ..quality.summary import triangle_quality_summary
from ..smoothing import DEFAULT_MAX_DISTANCE, smooth_surface
from ..smoothing.framework import check_input
from .params import Param
from .registry import register_filter

_COMMON_TEXT = (
    " Vertices move in their tangent plane and are projected back onto the input surface (planar "
    "meshes stay exactly planar); with Delaunay flips the star is made Delaunay after the moves "
    "(exact in-circle test on planar meshes), without flips a vertex moves only if the smallest angle of "
    "its star does not drop. Boundary vertices are fixed or slide along the boundary; vertices on feature "
    "edges (dihedral angle over the feature angle) slide along the feature, corners stay; texture seams "
    "and non-manifold spots stay as they are. Triangles folded over (normal against the surface around "
    "them) are untangled first. Keeps the vertex count, order and every attribute, selection "
    "and texture of the layer. Returns the quality summary before and after, iterations, flip counts and "
    "the number of held vertices."
)


def _params(iterations: int = 50):
    return [
        Param.int("iterations", iterations, "Iterations", "Largest number of smoothing sweeps.", minimum=0),
        Param.float("tolerance", 1e-3, "Tolerance",
                    "Stop when the largest move of a sweep is below this fraction of the mean edge length (sweeps "
                    "also stop once the 1st percentile of the smallest angle rose by less than 0.1 deg over 5 "
                    "sweeps).",
                    minimum=0.0),
        Param.bool("delaunay_flips", True, "Delaunay flips",
                   "Flip edges to restore the Delaunay property after the moves (the thesis's flipflag)."),
        Param.enum("boundary", ["fixed", "slide"], "fixed", "Boundary vertices",
                   "fixed: boundary vertices stay; slide: they slide along their boundary curve (corners stay)."),
        Param.float("feature_angle", 60.0, "Feature angle (deg)",
                    "Edges whose faces' normals differ by more than this are features: never flipped, their "
                    "vertices slide along them. 180 disables features.", minimum=0.0, maximum=180.0),
        Param.abs_perc("max_distance", pymeshlab.PercentageValue(0.0), "Max distance from the input",
                       "Largest distance between the result and the input surface, both ways (moves and flips "
                       f"that would exceed it are refused). 0: {100 * DEFAULT_MAX_DISTANCE:g}% of the diagonal; "
                       "the diagonal (the maximum): no limit (vertices still stay on the input surface)."),
        Param.bool("selected", False, "Affect only selected vertices",
                   "Move only the selected vertices (and flip only edges touching them)."),
        Param.enum("schedule", ["vectorized", "sequential"], "vectorized", "Schedule",
                   "vectorized: all vertices at once with per-vertex rejection (fast); sequential: the thesis's "
                   "Algorithm 1 exactly, one vertex at a time, each move followed by flips."),
        Param.bool("polish", True, "Polish the worst triangles",
                   "Finish with a local max-min-angle optimisation of the vertices of triangles under 40 deg."),
        Param.bool("untangle", True, "Untangle folded triangles",
                   "First move the vertices of triangles folded over (normal against the surface around them) "
                   "until they unfold; off keeps folds as they are. The result counts the folds before and "
                   "after and lists the faces still folded."),
    ]


def _selection(ms, selected: bool):
    if not selected:
        return None
    mesh = ms.current_mesh()
    sel = np.asarray(mesh.vertex_selection_array(), dtype=bool)
    if not sel.any():
        raise FilterError("selected=True but no vertex of the current mesh is selected")
    return sel


def quality_summary_fields(surface) -> dict:
    """The few quality figures a filter result reports before and after (smallest angle, p1, ...)."""
    q = triangle_quality_summary(surface)
    m = q["metrics"]
    return {
        "min_angle": m["min_angle"]["min"],
        "min_angle_p1": m["min_angle"]["p1"],
        "max_angle": m["max_angle"]["max"],
        "radius_ratio_max": m["radius_ratio"]["max"],
        "min_angle_lt_30": q["min_angle_lt_30"],
        "folded_faces": q["folded_faces"],
    }


def _flips_held_back(ms) -> str | None:
    """Why flips cannot be done on the current layer, or None."""
    n = ms.current_mesh().texture_number()
    if n > 1:
        return (f"the layer has {n} textures and pymeshlab cannot read the per-face texture index, so a "
                "change of connectivity would lose which face uses which texture")
    return None


def _smooth(ms, method, *, iterations, tolerance, delaunay_flips, boundary, feature_angle, max_distance,
            selected, schedule, polish, untangle=True):
    surface = ms.current_surface()
    name = ms.current_mesh().label() or "current mesh"
    held_back = _flips_held_back(ms) if delaunay_flips else None
    out, stats = smooth_surface(
        surface, method=method, iterations=iterations, tolerance=tolerance,
        delaunay_flips=delaunay_flips and held_back is None,
        boundary=boundary, feature_angle=None if feature_angle >= 180.0 else feature_angle,
        max_distance=max_distance if max_distance > 0 else None, selected=_selection(ms, selected),
        schedule=schedule, polish=polish, untangle=untangle, progress=getattr(ms, "verbose", False), name=name)
    result = {
        "method": method,
        "iterations": stats["iterations"],
        "converged": stats["converged"],
        "flips": stats["total_flips"],
        "held_vertices": stats["held_vertices"],
        "folded_remaining": stats["folded_remaining"],
        # None, "no-worse rerun" or "input kept" (smooth_surface: the smallest angle never ends lower)
        "min_angle_guard": stats.get("min_angle_guard"),
        "seconds": stats["seconds"],
    }
    if held_back:
        result["flips_held_back"] = held_back
    result.update({f"before_{k}": v for k, v in quality_summary_fields(surface).items()})
    result.update({f"after_{k}": v for k, v in quality_summary_fields(out).items()})
    result["layer_id"] = ms.commit_surface(out, surface)
    return result


def _smoothing_filter(method: str, name: str, title: str, text: str, former: dict | None = None):
    @register_filter(
        name=name,
        display_name=f"Surface Smoothing: {title}",
        description=text + _COMMON_TEXT,
        category="smoothing",
        params=_params(),
        former_display_names=former,
    )
    def apply_smoothing(ms, **kwargs):
        return _smooth(ms, method, **kwargs)

    apply_smoothing.__name__ = name
    apply_smoothing.__qualname__ = name
    return apply_smoothing


apply_coord_odt_smoothing = _smoothing_filter(
    "odt", "apply_coord_odt_smoothing", "ODT with Delaunay Flips",
    "Optimal Delaunay Triangulation smoothing (Chen and Xu; thesis eq. 2.5): each vertex goes to the point "
    "minimising the interpolation error of |x|^2 over its star. The package's best method.")
apply_coord_cvt_smoothing = _smoothing_filter(
    "cvt", "apply_coord_cvt_smoothing", "CVT (Voronoi Cell Centroids) with Delaunay Flips",
    "Centroidal Voronoi smoothing (Du, Faber and Gunzburger): one Lloyd step per iteration, each vertex "
    "goes to the centroid of its circumcentric dual cell, as the tetrahedral cvt smoother does in 3D. "
    "(The thesis's eq. 2.4, the area-weighted mean of the circumcenters, is the ODT point.)",
    former={"Surface Smoothing: CVT (Weighted Circumcenters) with Delaunay Flips":
            "cvt now moves each vertex to the centroid of its circumcentric dual cell; the former "
            "target (area-weighted circumcenters, eq. 2.4) is the ODT point: use "
            "'Surface Smoothing: ODT with Delaunay Flips' for the former results"})
apply_coord_average_circumcenter_smoothing = _smoothing_filter(
    "average_circumcenter", "apply_coord_average_circumcenter_smoothing", "Average Circumcenter with Delaunay Flips",
    "Each vertex goes to the plain mean of its star's circumcenters (the thesis's 'average circumcenter').")
apply_coord_aspect_ratio_smoothing = _smoothing_filter(
    "aspect_ratio", "apply_coord_aspect_ratio_smoothing", "Aspect Ratio with Delaunay Flips",
    "Aspect-ratio smoothing (thesis sec. 2.2.6): for each incident triangle the point of its circumcircle "
    "farthest from the opposite edge, averaged; only vertices whose longest/shortest edge exceeds 1.5.")
apply_coord_angle_based_smoothing = _smoothing_filter(
    "angle_based", "apply_coord_angle_based_smoothing", "Angle-Based with Delaunay Flips",
    "Angle-based smoothing (Zhou and Shimada 2000): each vertex is rotated about every neighbour onto the "
    "bisector of that neighbour's ring angle, and the rotated points are averaged.")
apply_coord_smart_laplacian_smoothing = _smoothing_filter(
    "smart_laplacian", "apply_coord_smart_laplacian_smoothing", "Smart Laplacian with Delaunay Flips",
    "Smart Laplacian smoothing (thesis sec. 2.2.2): the neighbour centroid, taken only if the smallest angle "
    "of the star does not drop (also with flips).")
apply_coord_tangential_laplacian_smoothing = _smoothing_filter(
    "tangential_laplacian", "apply_coord_tangential_laplacian_smoothing", "Tangential Laplacian with Delaunay Flips",
    "Laplacian smoothing (thesis eq. 2.1) in the tangent plane with projection onto the input surface and "
    "Delaunay flips; unlike pymeshlab's apply_coord_laplacian_smoothing it does not shrink the surface.")


@register_filter(
    name="meshing_edge_flip_by_delaunay",
    display_name="Surface Delaunay Edge Flips",
    description="Lawson's algorithm: flip edges until every edge is Delaunay or cannot be flipped safely. "
    "Planar meshes: exact in-circle test, the result is the Delaunay triangulation of the vertices (boundary "
    "edges kept). Curved surfaces: an edge flips when its opposite angles sum to more than 180 degrees, the "
    "quad is nearly planar (dihedral angle threshold), the edge is not a boundary or feature edge, the new "
    "edge does not exist yet and neither new triangle is degenerate or folded. Vertices never move. Returns "
    "the flip count and the quality summary before and after.",
    category="flip",
    params=[
        Param.float("dihedral_angle", 20.0, "Max dihedral angle (deg)",
                    "Only quads whose two triangles are this close to coplanar are flipped (curved surfaces).",
                    minimum=0.0, maximum=179.0),
        Param.float("feature_angle", 60.0, "Feature angle (deg)",
                    "Edges sharper than this are never flipped. 180 disables.", minimum=0.0, maximum=180.0),
        Param.abs_perc("max_distance", pymeshlab.PercentageValue(0.0), "Max distance from the input",
                       "New triangles must stay this close to the input surface (sampled). 0: no limit."),
        Param.bool("selected", False, "Affect only selected vertices",
                   "Flip only edges with a selected endpoint."),
    ],
)
def meshing_edge_flip_by_delaunay(ms, *, dihedral_angle, feature_angle, max_distance, selected):

    surface = ms.current_surface()
    name = ms.current_mesh().label() or "current mesh"
    held_back = _flips_held_back(ms)
    if held_back:
        raise FilterError(f"{name}: cannot flip edges: {held_back}")
    check_input(surface, name=name)
    out, n = flip_to_delaunay(
        surface, dihedral_angle=dihedral_angle, feature_angle=None if feature_angle >= 180.0 else feature_angle,
        max_distance=max_distance if max_distance > 0 else None, selected=_selection(ms, selected), name=name)
    result = {"flips": n, "held_vertices": int(held_vertices(surface).sum())}
    result.update({f"before_{k}": v for k, v in quality_summary_fields(surface).items()})
    result.update({f"after_{k}": v for k, v in quality_summary_fields(out).items()})
    result["layer_id"] = ms.commit_surface(out, surface)
    return result

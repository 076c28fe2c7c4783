"""Surface remeshing filter: :func:`meshlab_smooth.remeshing.remesh_surface` on the current layer.

Unlike the smoothing filters it changes the vertex set, so the layer is rebuilt: vertices that
survive keep their attributes, a new vertex takes those of the nearest corner of the input face
under it, every face those of the input face it descends from (selections and named custom
attributes the same way); textures stay on the layer but per-wedge texture coordinates cannot
follow new faces and are dropped (the result says so). Other layers are not touched, and a
failure leaves the layer as it was.
"""

from __future__ import annotations

import warnings

import pymeshlab

from ..errors import FilterError
from ..remeshing import remesh_surface
from ..remeshing.quality_remeshing import APPROX_ERROR, MAX_DISTANCE, MAX_LENGTH, MIN_LENGTH, SETTLED_SHARE
from .params import Param
from .registry import register_filter
from .smoothing_filters import quality_summary_fields


def _auto(value: float) -> float | None:
    """A length parameter of 0 means the default fraction of the diagonal (None)."""
    return value if value > 0 else None


@register_filter(
    name="meshing_quality_remeshing",
    display_name="Remeshing: Quality Remeshing (Split, Collapse, ODT with Flips)",
    description="Change the vertex set where smoothing cannot reach (CAD exports, scans): split edges longer "
    "than 4/3 of their target length, collapse edges shorter than 4/5 of it, restore the Delaunay property by "
    "flips and move the vertices towards their ODT points where no triangle around them gets worse, projected "
    "onto the input surface; "
    "the worst triangles are polished at the end. Target lengths follow the curvature (approximation error, "
    "bounded below and above) or are one given length. Edges sharper than the feature angle and boundary "
    "edges stay exactly on the input's curves, corners never move; every collapse, flip and move keeps the "
    "faces within the max distance of the input, the topology (genus, boundary loops) and the orientation. "
    "Returns the quality summary before and after, face counts, per-iteration counts and seconds.",
    category="remeshing",
    params=[
        Param.abs_perc("target_length", pymeshlab.PercentageValue(0.0), "Target edge length",
                       "One target edge length everywhere. 0: adaptive, from the curvature."),
        Param.abs_perc("approx_error", pymeshlab.PercentageValue(0.0), "Approximation error",
                       "Adaptive sizing: wanted distance between an edge and the curved surface under it. "
                       f"0: {100 * APPROX_ERROR:g}% of the bounding-box diagonal (a script then suits a mesh of any size)."),
        Param.abs_perc("min_length", pymeshlab.PercentageValue(0.0), "Min edge length",
                       f"Adaptive sizing: smallest target edge length. 0: {100 * MIN_LENGTH:g}% of the diagonal."),
        Param.abs_perc("max_length", pymeshlab.PercentageValue(0.0), "Max edge length",
                       f"Adaptive sizing: largest target edge length. 0: {100 * MAX_LENGTH:g}% of the diagonal."),
        Param.float("input_resolution", 0.5, "Input resolution floor",
                    "Keep target lengths above this times the spacing at which the input's curvature was "
                    "measured (its facet width: coarse scans are not refined into their own facets). 0: no "
                    "floor.", minimum=0.0),
        Param.int("iterations", 8, "Iterations", "Most split, collapse, flip and smooth rounds (the one after a round "
                  f"that changed under {100 * SETTLED_SHARE:g}% of the vertices is the last).", minimum=0),
        Param.float("feature_angle", 60.0, "Feature angle (deg)",
                    "Edges whose faces' normals differ by more than this are feature curves and stay exact. "
                    "180 disables features.", minimum=0.0, maximum=180.0),
        Param.float("corner_angle", 30.0, "Corner angle (deg)",
                    "A curve vertex where the curve turns by more than this is a corner and never moves.",
                    minimum=0.0, maximum=180.0),
        Param.abs_perc("max_distance", pymeshlab.PercentageValue(0.0), "Max distance from the input",
                       "Largest sampled distance of any changed face from the input surface. "
                       f"0: {100 * MAX_DISTANCE:g}% of the diagonal."),
        Param.bool("polish", True, "Polish the worst triangles",
                   "Finish with a local max-min-angle optimisation of the vertices of the triangles within "
                   "15 deg of the smallest angle or in the lowest 3% (and under 40 deg)."),
    ],
)
def meshing_quality_remeshing(ms, *, target_length, approx_error, min_length, max_length, input_resolution,
                              iterations, feature_angle, corner_angle, max_distance, polish):
    surface = ms.current_surface()
    name = ms.current_mesh().label() or "current mesh"
    out, stats = remesh_surface(
        surface, target_length=_auto(target_length), approx_error=_auto(approx_error),
        min_length=_auto(min_length), max_length=_auto(max_length), input_resolution=input_resolution,
        iterations=iterations, feature_angle=None if feature_angle >= 180.0 else feature_angle,
        corner_angle=corner_angle, max_distance=_auto(max_distance), polish=polish,
        progress=getattr(ms, "verbose", False), name=name)
    result = {"input_faces": stats["input_faces"], "faces": stats["faces"], "vertices": stats["vertices"],
              "iterations": len(stats["iterations"]), "seconds": stats["seconds"]}
    if stats["dropped"]:
        result["dropped"] = ", ".join(stats["dropped"])
        # said where the user sees it: a texture that silently went would be data loss
        warnings.warn(f"{name}: remeshing makes new faces, which per-wedge data cannot follow: "
                      f"{result['dropped']} dropped (apply_coord_odt_smoothing keeps them)", stacklevel=2)
    result.update({f"before_{k}": v for k, v in quality_summary_fields(surface).items()})
    result.update({f"after_{k}": v for k, v in quality_summary_fields(out).items()})
    if result["after_min_angle"] < result["before_min_angle"]:
        # all or nothing: a result with a worse worst triangle is not written
        raise FilterError(
            f"{name}: remeshing did not raise the smallest angle ({result['before_min_angle']:.2f} -> "
            f"{result['after_min_angle']:.2f} deg); the layer is left as it was. Try "
            "apply_coord_odt_smoothing, or other sizes (target_length, input_resolution)")
    result["layer_id"] = ms.commit_surface(out, surface, vertex_origin=stats["vertex_origin"],
                                           face_origin=stats["face_origin"])
    return result

"""Tetrahedral improvement filters: 3D smoothing, flips, edge removal and the
combined pipeline, over the tet mesh attached to the current layer.

Methods from the thesis ("A Comparative Study of Mesh Smoothing Methods with
Flipping in 2D and 3D", sec. 2.1, 2.2, 3.1) and from "On Measuring the
Quality of 3-D Triangulation" (the solid-angle paper: solid angle, ES, NI/NF/NE); see
:mod:`meshlab_smooth.tet.improve`. Each filter computes the new tet mesh first
and attaches it to every layer that shared the old one only at the end, so a
failure leaves the MeshSet as it was.
"""

from __future__ import annotations

import pymeshlab

from ..errors import FilterError, MeshLabSmoothError  # noqa: F401
from ..smoothing import DEFAULT_MAX_DISTANCE
from ..tet import improve as tet_improve  # its kernels compile on first use of a function
from ..tet.improve.budget import BUDGET_BASE, BUDGET_PER_SLIVER, BUDGET_PER_TET, DEFAULT_THRESHOLD
from ..tet.quality import quality_summary
from .params import Param
from .registry import register_filter

_QUALITY = Param.enum(
    "quality", ["combined", "min_dihedral", "solid_angle"], "combined", "Quality measure",
    "Measure whose worst value the operations raise: min dihedral angle, min vertex solid angle "
    "(as in 'On Measuring the Quality of 3-D Triangulation'), or both at once (combined: 30 deg of "
    "dihedral weighs like 0.25 of normalized solid angle; "
    "tets with a radius ratio above 10, the thesis's slivers, also score low).")
_FROZEN_OR_SLIDE = ("frozen: boundary vertices and triangles unchanged; slide: boundary vertices slide on planar "
                    "parts of the boundary and along straight feature curves (corners fixed), 2-2 flips allowed")
_BOUNDARY = Param.enum("boundary", ["frozen", "slide"], "frozen", "Boundary", _FROZEN_OR_SLIDE + ".")
_IMPROVE_BOUNDARY = Param.enum(
    "boundary", ["frozen", "slide", "surface", "remesh"], "frozen", "Boundary",
    _FROZEN_OR_SLIDE + "; surface: boundary vertices move on the input boundary surface and along its feature "
    "curves, boundary edges flip, split and merge, all within Max boundary distance of the input (corners fixed); "
    "remesh: the boundary is remeshed for triangle quality (feature curves kept) and the inside tetrahedralized "
    "again by TetGen, then improved as with surface, all within Max boundary distance (for boundaries of long "
    "thin triangles that no local change repairs; every tet is new).")
_FLIP_MODE = Param.enum(
    "flip_mode", ["guarded", "naive"], "guarded", "Flip mode",
    "naive: the thesis's immediate Delaunay flipping (may multiply slivers, thesis Table 4.4); "
    "guarded: moves and flips that would add slivers (radius ratio > 10) are refused.")


def _summary(tet) -> dict:
    q = quality_summary(tet)
    keys = ("n_tets", "min_dihedral_min", "max_dihedral_max", "min_dihedral_p1", "min_dihedral_below_10",
            "min_dihedral_below_20", "radius_ratio_max", "slivers", "min_solid_angle_normalized_min",
            "share_below_solid_angle_bound")
    return {k: q[k] for k in keys}


def _run(ms, name, function):
    """Compute function(tet) -> (new_tet, stats) and attach the result."""
    tet = ms.current_tet_mesh()
    try:
        new, stats = function(tet)
    except MeshLabSmoothError as exc:
        raise FilterError(f"{name}: {exc}") from exc
    before, after = _summary(tet), _summary(new)
    # every layer sharing the old tet mesh gets the new one
    for lid, attached in list(ms.tet_meshes.items()):
        if attached is tet:
            ms.set_tet_mesh(new, lid)
    out = dict(stats)
    out.update({f"before_{k}": v for k, v in before.items()})
    out.update({f"after_{k}": v for k, v in after.items()})
    return out


def _smoothing_filter(method: str, title: str, text: str):
    name = f"apply_tet_{method}_smoothing"

    @register_filter(
        name=name,
        display_name=f"Tetrahedral Mesh: {title} Smoothing",
        description=f"{text} Interior vertices move (boundary ones too with boundary=slide). "
        "Without flipping a move must not lower the worst quality of the vertex's star (thesis "
        "Algorithm 1); with flipping the star is made Delaunay after each move. No tet is ever "
        "inverted (exact orient3d). Returns the operation counts and the quality summary before/after.",
        category="tet",
        params=[
            Param.int("iterations", 5, "Iterations", "Sweeps over the movable vertices.", minimum=0),
            Param.bool("flip", False, "Flip after moving", "Restore the Delaunay property of the star after "
                       "each move (thesis Algorithm 1, flipflag)."),
            _FLIP_MODE,
            _BOUNDARY,
            _QUALITY,
        ],
    )
    def apply_smoothing(ms, *, iterations, flip, flip_mode, boundary, quality):
        return _run(ms, name, lambda tet: tet_improve.smooth_tet_mesh(
            tet, method, iterations, flip=flip, flip_mode=flip_mode, boundary=boundary, quality=quality))

    apply_smoothing.__name__ = name
    return apply_smoothing


apply_tet_laplacian_smoothing = _smoothing_filter(
    "laplacian", "Laplacian", "Move each vertex to the centroid of its neighbours (thesis eq. 2.1).")
apply_tet_smart_laplacian_smoothing = _smoothing_filter(
    "smart_laplacian", "Smart Laplacian",
    "Laplacian target, moved only if the worst quality of the star does not drop (thesis sec. 2.2.2).")
apply_tet_odt_smoothing = _smoothing_filter(
    "odt", "ODT", "Optimal Delaunay triangulation: the volume-weighted average of the star's circumcenters "
    "(Chen & Xu; Alliez et al.; thesis eq. 2.5).")
apply_tet_cvt_smoothing = _smoothing_filter(
    "cvt", "CVT", "Lloyd step to the centroid of the vertex's circumcentric dual (Voronoi) cell, a weighted "
    "average of tet and face circumcenters and edge midpoints (thesis sec. 2.2.4).")
apply_tet_aspect_ratio_smoothing = _smoothing_filter(
    "aspect_ratio", "Aspect Ratio",
    "For each incident tet, the point of its circumsphere farthest from the opposite face, averaged "
    "(thesis sec. 2.2.6 in 3D; only vertices whose longest/shortest edge ratio exceeds 1.5).")
apply_tet_optimize_smoothing = _smoothing_filter(
    "optimize", "Optimization-based",
    "Optimization-based smoothing: steepest ascent of the worst quality of the star (Freitag & "
    "Ollivier-Gooch 1997).")


@register_filter(
    name="meshing_tet_flip_by_delaunay",
    display_name="Tetrahedral Mesh: Delaunay Flips",
    description="Lawson flipping (2-3, 3-2, 4-4; 2-2 on coplanar boundary faces with boundary=slide) "
    "until every face is locally Delaunay by the exact insphere predicate or cannot be flipped "
    "(thesis sec. 2.1, Algorithm 2). Guarded mode refuses flips that leave more slivers. Returns the "
    "flip count and the quality summary before/after.",
    category="tet",
    params=[_FLIP_MODE, _BOUNDARY],
)
def meshing_tet_flip_by_delaunay(ms, *, flip_mode, boundary):
    return _run(ms, "meshing_tet_flip_by_delaunay",
                lambda tet: tet_improve.flip_tet_mesh(tet, "delaunay", mode=flip_mode, boundary=boundary))


@register_filter(
    name="meshing_tet_flip_by_quality",
    display_name="Tetrahedral Mesh: Quality Flips",
    description="2-3, 3-2 and 4-4 flips (2-2 on coplanar boundary faces with boundary=slide) made only "
    "when the worst quality of the new tets beats that of the old ones. Returns the flip count and the "
    "quality summary before/after.",
    category="tet",
    params=[_QUALITY, _BOUNDARY,
            Param.int("max_passes", 10, "Passes", "Sweeps over the mesh.", minimum=1)],
)
def meshing_tet_flip_by_quality(ms, *, quality, boundary, max_passes):
    return _run(ms, "meshing_tet_flip_by_quality",
                lambda tet: tet_improve.flip_tet_mesh(tet, "quality", quality=quality, boundary=boundary,
                                          max_passes=max_passes))


@register_filter(
    name="meshing_tet_edge_removal",
    display_name="Tetrahedral Mesh: Edge Removal",
    description="Seed 0's edge swap ES as general edge removal: an interior edge with a ring of n tets "
    "becomes 2n - 4 tets by the ring triangulation maximising the worst quality (dynamic programming), "
    "made only when the worst quality rises. Returns the removal count and the quality summary before/after.",
    category="tet",
    params=[_QUALITY,
            Param.int("max_ring", 20, "Largest ring", "Largest number of tets around a removed edge.",
                      minimum=3, maximum=32),
            Param.int("max_passes", 5, "Passes", "Sweeps over the mesh.", minimum=1)],
)
def meshing_tet_edge_removal(ms, *, quality, max_ring, max_passes):
    return _run(ms, "meshing_tet_edge_removal",
                lambda tet: tet_improve.remove_edges(tet, quality=quality, max_ring=max_ring, max_passes=max_passes))


@register_filter(
    name="apply_tet_mesh_improvement",
    display_name="Tetrahedral Mesh: Improve (Smoothing, Flips, Edge Removal, Node Operators)",
    description="The combined improvement pipeline: rounds over the queue of bad tets trying quality "
    "flips, edge removal, multi-face removal, optimization-based smoothing and (insert_nodes) the NE/NF/NI node operators "
    "of 'On Measuring the Quality of 3-D Triangulation' and edge contraction, each kept only if it raises the worst quality of the tets it "
    "touches. The worst quality never drops, no tet is inverted, and with boundary=frozen the boundary "
    "triangles are unchanged; with boundary=surface or remesh they move within Max boundary distance of the input. "
    "Returns the operation counts and the quality summary before/after.",
    category="tet",
    params=[
        _QUALITY,
        Param.bool("insert_nodes", True, "Insert nodes", "Use the node operators NE/NF/NI and edge "
                   "contraction (the vertex set changes); off: smoothing and flips only."),
        _IMPROVE_BOUNDARY,
        Param.abs_perc("max_distance", pymeshlab.PercentageValue(0.0), "Max boundary distance",
                       "boundary=surface or remesh: largest distance between the result's boundary and the "
                       f"input's, both ways. 0: {100 * DEFAULT_MAX_DISTANCE:g}% of the diagonal."),
        Param.float("feature_angle", 30.0, "Feature angle (deg)", "boundary=slide, surface or remesh: boundary "
                    "edges whose faces' normals differ by more than this are feature curves (their vertices stay on "
                    "them).",
                    minimum=0.0, maximum=180.0),
        Param.int("max_iterations", 30, "Max rounds", "Rounds over the queue of bad tets.", minimum=1),
        Param.float("quality_target", DEFAULT_THRESHOLD, "Quality target", "Tets below this quality (1 is the "
                    "regular tet; 0.5 of the combined measure is about 35 deg of dihedral) are worked on, and the run "
                    "ends when none is left. 0.6 (about 42 deg) takes longer: raise the time limit with it.",
                    minimum=0.05, maximum=0.95),
        Param.float("max_time", 0.0, "Time limit (s)", "No new round starts after this many seconds; "
                    f"0: the default budget, which grows with the mesh ({BUDGET_BASE:g} s + {BUDGET_PER_TET * 1e3:g} ms "
                    f"per tet + {BUDGET_PER_SLIVER * 1e3:g} ms per sliver).", minimum=0.0),
        Param.bool("verbose", False, "Verbose", "Print one progress line per round."),
    ],
)
def apply_tet_mesh_improvement(ms, *, quality, insert_nodes, boundary, max_distance, feature_angle, max_iterations,
                               quality_target, max_time, verbose):
    show = bool(verbose and getattr(ms, "verbose", True))
    return _run(ms, "apply_tet_mesh_improvement", lambda tet: tet_improve.improve_tet_mesh(
        tet, quality=quality, insert_nodes=insert_nodes, boundary=boundary, max_rounds=max_iterations,
        threshold=quality_target,
        time_limit=max_time if max_time > 0 else None, max_distance=max_distance if max_distance > 0 else None,
        feature_angle=feature_angle, verbose=show))



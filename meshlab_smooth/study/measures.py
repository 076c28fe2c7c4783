"""Quality of a study mesh as a flat dict of numbers, plus the per-element arrays the figures draw.

Triangles: Verdict metrics of :mod:`meshlab_smooth.quality.triangle` through
:func:`meshlab_smooth.quality.summary.triangle_quality_summary`; tetrahedra:
:func:`meshlab_smooth.tet.quality.tet_quality` / ``quality_summary``, including
the solid-angle paper's solid-angle view ("On Measuring the Quality of 3-D Triangulation": the
smallest vertex solid angle, normalized by the regular tet's, and the share of
tets below the conjectured 0.175 pi / 3 sr bound) and the thesis's sliver count
(radius ratio R / 3r > 10, "A Comparative Study of Mesh Smoothing Methods with
Flipping in 2D and 3D", sec. 4.3).

``quality_score`` is the number the Quality label is derived from: the mean of the
per-element smallest angle (triangles, degrees) or smallest dihedral angle (tets,
degrees).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.quality.summary import triangle_quality_summary
from meshlab_smooth.quality.triangle import min_angle, radius_ratio
from meshlab_smooth.tet.quality import quality_summary, tet_quality

#: radius ratio (R / 2r) at or above which the thesis calls a triangle bad (ch. 4)
BAD_TRIANGLE_RADIUS_RATIO = 5.0


def element_values(kind: str, mesh) -> dict[str, np.ndarray]:
    """Per-element ``angle`` (min angle or min dihedral, degrees) and ``radius_ratio`` arrays."""
    if kind == "tet":
        q = tet_quality(mesh, metrics=["min_dihedral", "radius_ratio"])
        return {"angle": q["min_dihedral"], "radius_ratio": q["radius_ratio"]}

    return {"angle": min_angle(mesh.vertices, mesh.faces), "radius_ratio": radius_ratio(mesh.vertices, mesh.faces)}


def quality_numbers(kind: str, mesh) -> dict:
    """Flat dict of the quality numbers the report shows (module docstring).

    Keys for triangles: ``elements``, ``angle_min``, ``angle_p5``, ``angle_mean``,
    ``angle_lt_30``, ``radius_ratio_p50``, ``radius_ratio_max``, ``radius_ratio_gt_2``,
    ``bad_elements`` (radius ratio >= 5), ``quality_score``. For tets also
    ``slivers``, ``slivers_interior`` (slivers with a vertex off the boundary),
    ``min_solid_angle_normalized``, ``share_below_solid_angle_bound``,
    ``inverted``; ``angle_*`` are min dihedral angles and ``angle_lt_30`` is
    ``angle_lt_10`` (dihedral below 10 degrees) instead.
    """
    if kind == "tet":
        q = tet_quality(mesh)
        s = quality_summary(q)
        rr = q["radius_ratio"]
        # slivers smoothing can reach: not all four vertices on the (fixed) boundary
        movable = (mesh.vertex_class[mesh.tets] == 0).any(axis=1)
        return {
            "elements": int(s["n_tets"]),
            "angle_min": s["min_dihedral_min"],
            "angle_p5": s["min_dihedral_p5"],
            "angle_mean": s["min_dihedral_mean"],
            "angle_lt_10": int(s["min_dihedral_below_10"]),
            "radius_ratio_p50": s["radius_ratio_p50"],
            "radius_ratio_max": s["radius_ratio_max"],
            "slivers": int(s["slivers"]),
            "slivers_interior": int(np.count_nonzero((rr > s["sliver_radius_ratio"]) & movable)),
            "bad_elements": int(np.count_nonzero(rr >= BAD_TRIANGLE_RADIUS_RATIO)),
            "min_solid_angle_normalized": s["min_solid_angle_normalized_min"],
            "share_below_solid_angle_bound": s["share_below_solid_angle_bound"],
            "inverted": int(s["inverted"]),
            "quality_score": s["min_dihedral_mean"],
        }

    s = triangle_quality_summary(mesh)
    ma = s["metrics"]["min_angle"]
    rr = s["metrics"]["radius_ratio"]
    return {
        "elements": int(s["faces"]),
        "angle_min": ma["min"],
        "angle_p5": ma["p5"],
        "angle_mean": ma["mean"],
        "angle_lt_30": int(s["min_angle_lt_30"]),
        "radius_ratio_p50": rr["p50"],
        "radius_ratio_max": rr["max"],
        "radius_ratio_gt_2": int(s["radius_ratio_gt_2"]),
        "bad_elements": int(np.count_nonzero(radius_ratio(mesh.vertices, mesh.faces) >= BAD_TRIANGLE_RADIUS_RATIO)),
        "quality_score": ma["mean"],
    }

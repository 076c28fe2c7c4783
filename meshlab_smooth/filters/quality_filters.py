"""Triangle quality filters: per-face and per-vertex quality, and the summary measures.

The metrics are the Verdict definitions (the VTK/ParaView standard) in
:mod:`meshlab_smooth.quality.triangle`. The per-face filter writes MeshLab's
per-face quality, so ``compute_color_from_scalar_per_face`` and PLY export show it.
"""

from __future__ import annotations

import numpy as np

from ..errors import FilterError
from ..quality.colors import describe, span
from ..quality.summary import triangle_quality_summary
from ..quality.triangle import triangle_quality
from . import layers
from .params import Param
from .registry import register_filter

#: metrics where a larger value is a better triangle (the rest: smaller is better)
HIGHER_IS_BETTER = {"min_angle", "scaled_jacobian", "area"}

_METRIC_PARAM = Param.enum(
    "metric",
    ["min_angle", "max_angle", "aspect_ratio", "radius_ratio", "edge_ratio", "scaled_jacobian", "area"],
    "min_angle",
    "Metric",
    "Verdict triangle metric: min/max angle in degrees (ideal 60), aspect ratio L_max/(2 sqrt(3) r), "
    "radius ratio R/(2r), edge ratio L_max/L_min (ideal 1), scaled Jacobian (ideal 1), area.",
)


def _require_faces(ms) -> None:
    """Raise for a layer without faces (a point cloud): there is no triangle to measure."""
    mesh = ms.current_mesh()
    if mesh.face_number() == 0:
        raise FilterError(f"current mesh: no faces ({mesh.vertex_number()} vertices, 0 faces): a point cloud "
                          "has no triangle quality")


def _face_values(ms, metric: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    _require_faces(ms)
    V, F = layers.read_geometry(ms)
    # a face with a NaN or infinite corner has a NaN quality, as in MeshLab: no warning for it
    with np.errstate(invalid="ignore", over="ignore"):
        return V, F, triangle_quality(V, F, metric)


def _stats(values: np.ndarray) -> dict:
    finite = values[np.isfinite(values)]
    return {
        "min": float(values.min()) if values.size else float("nan"),
        "max": float(values.max()) if values.size else float("nan"),
        "mean": float(finite.mean()) if finite.size else float("nan"),
        "infinite": int(values.size - finite.size),
    }


@register_filter(
    name="compute_scalar_by_triangle_quality_per_face",
    display_name="Per Face Quality: Verdict Triangle Metric",
    description="Compute a Verdict triangle quality metric for every face and store it as the "
    "per-face quality (MeshLab's face scalar). Zero-area faces get the worst value (angle 0 or "
    "180, ratios inf). With colorize (default), also colour the faces over the metric's fixed span "
    "with MeshLab's quality ramp (red = bad, green half way, blue = good: min angle 0..60 deg, radius ratio "
    "10..1, ...), as MeshLab's own quality filters followed by Colorize by face quality do, so a saved "
    "file shows the quality when opened. "
    "Returns min, max, mean and the colour span.",
    category="quality",
    params=[_METRIC_PARAM,
            Param.bool("colorize", True, "Colorize faces",
                       "Also set the face colours from the quality (red = bad, blue = good, over the metric's "
                       "fixed span).")],
)
def compute_scalar_by_triangle_quality_per_face(ms, *, metric, colorize):
    _, _, values = _face_values(ms, metric)
    # in place: the layer keeps everything else (inf stays inf: the top of the colour ramp)
    mesh = ms.current_mesh()
    old_quality = np.array(mesh.face_scalar_array()) if colorize and mesh.has_face_scalar() else None
    bad, good = span(metric, values)
    # MeshLab's ramp indexes its colour table by the quality, and a NaN (a face with a non-finite
    # corner) indexes outside it: pymeshlab aborts the process. Such faces are coloured as the bad
    # end, and get their NaN back after the colouring
    nan = np.isnan(values) if colorize else np.zeros(len(values), dtype=bool)
    layers.write_face_quality(ms, np.where(nan, bad, values) if nan.any() else values)
    if colorize:
        # MeshLab's own ramp from the face quality: red at the bad end of the span, blue at the good
        try:
            ms.native("compute_color_from_scalar_per_face", minval=float(bad), maxval=float(good), perc=0.0,
                      zerosym=False)
        except BaseException:
            if old_quality is not None:  # all or nothing, without copying the layer up front
                layers.write_face_quality(ms, old_quality)
            raise
        if nan.any():
            layers.write_face_quality(ms, values)
    out = _stats(values)
    if colorize:
        out["colors"] = describe(metric, values)
    return out


@register_filter(
    name="compute_scalar_by_triangle_quality_per_vertex",
    display_name="Per Vertex Quality: Worst Incident Verdict Triangle Metric",
    description="Store, per vertex, the worst value of a Verdict triangle metric over the faces "
    "of its star (minimum for min angle, scaled Jacobian and area; maximum otherwise). "
    "Unreferenced vertices get the best finite value of the mesh. Returns min, max and mean over referenced vertices.",
    category="quality",
    params=[_METRIC_PARAM],
)
def compute_scalar_by_triangle_quality_per_vertex(ms, *, metric):
    vertices, faces, values = _face_values(ms, metric)
    n = len(vertices)
    with np.errstate(invalid="ignore"):  # NaN faces (non-finite corners) make NaN vertices
        if metric in HIGHER_IS_BETTER:
            per_vertex = np.full(n, np.inf)
            np.minimum.at(per_vertex, faces.ravel(), np.repeat(values, 3))
        else:
            per_vertex = np.full(n, -np.inf)
            np.maximum.at(per_vertex, faces.ravel(), np.repeat(values, 3))
    unreferenced = np.ones(n, dtype=bool)
    unreferenced[faces.ravel()] = False
    if unreferenced.any():
        fill = values[np.isfinite(values)]
        best = (fill.max() if metric in HIGHER_IS_BETTER else fill.min()) if fill.size else 0.0
        per_vertex[unreferenced] = best
    layers.write_vertex_quality(ms, per_vertex)
    return _stats(per_vertex[~unreferenced])


@register_filter(
    name="get_triangle_quality_measures",
    display_name="Compute Triangle Quality Measures",
    description="Return the triangle quality summary of the current mesh (min, max, mean, p1, p5, "
    "p50 of every Verdict metric; counts of faces with min angle under 10/20/30 degrees and radius "
    "ratio over 2/5/10; degenerate and non-manifold counts). Does not change the mesh.",
    category="quality",
)
def get_triangle_quality_measures(ms):
    _require_faces(ms)
    with np.errstate(invalid="ignore", over="ignore"):  # NaN faces: see _face_values
        return triangle_quality_summary(ms.current_surface(attributes=False))

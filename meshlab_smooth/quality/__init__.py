"""Element quality: Verdict triangle metrics, summaries and histograms."""

from meshlab_smooth.quality.histogram import save_histograms_from_values, save_quality_histograms
from meshlab_smooth.quality.summary import (
    compare_summaries,
    format_summary,
    to_json_safe,
    triangle_quality_summary,
)
from meshlab_smooth.quality.triangle import (
    METRICS,
    all_triangle_metrics,
    aspect_ratio,
    edge_ratio,
    max_angle,
    min_angle,
    radius_ratio,
    scaled_jacobian,
    triangle_quality,
)

__all__ = [
    "save_quality_histograms",
    "save_histograms_from_values",
    "METRICS",
    "all_triangle_metrics",
    "aspect_ratio",
    "edge_ratio",
    "max_angle",
    "min_angle",
    "radius_ratio",
    "scaled_jacobian",
    "triangle_quality",
    "triangle_quality_summary",
    "format_summary",
    "compare_summaries",
    "to_json_safe",
]

"""Quality as colour, so that a file opened in MeshLab shows the bad elements at once.

Every metric has a fixed, meaningful span (not the mesh's own min..max, which
would paint a good mesh as if it were bad): for the smallest angle of a
triangle 0..60 degrees, for a radius ratio 1..10 (10 is the thesis's sliver
bound), for a tet's smallest dihedral angle 0..70.5 degrees. Values are
clamped to the span and mapped with MeshLab's own quality ramp (VCG's
``Color4::ColorRamp``, what "Colorize by face quality" paints): red at the bad
end, then yellow, green half way, cyan, blue at the good end. The filters use
MeshLab's ``compute_color_from_scalar_per_face`` itself; :func:`quality_colors`
is the same ramp for the files written here. :func:`describe` says it in words,
for the file comment and the command line.
"""

from __future__ import annotations

import numpy as np

#: the colour ramp: red (bad), yellow, green, cyan, blue (good) at equal steps
RAMP = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])

#: metric -> (bad end, good end) of its colour span; triangle metrics (quality.triangle) and
#: tet metrics (tet.quality); area and volume have no meaningful span (the mesh's own 1..99%)
SPANS = {
    "min_angle": (0.0, 60.0),
    "max_angle": (180.0, 60.0),
    "aspect_ratio": (5.0, 1.0),
    "radius_ratio": (10.0, 1.0),
    "edge_ratio": (10.0, 1.0),
    "scaled_jacobian": (0.0, 1.0),
    "min_dihedral": (0.0, 70.5),
    "max_dihedral": (180.0, 70.5),
    "aspect_gamma": (10.0, 1.0),
    "min_solid_angle": (0.0, 0.551),
    "min_solid_angle_normalized": (0.0, 1.0),
}
#: units of the metrics that have one (for the description)
UNITS = {"min_angle": " deg", "max_angle": " deg", "min_dihedral": " deg", "max_dihedral": " deg",
         "min_solid_angle": " sr"}


def span(metric: str, values: np.ndarray | None = None) -> tuple[float, float]:
    """(bad end, good end) of ``metric``'s colours; for a metric without a fixed span, the 1st
    and 99th percentiles of the finite ``values`` (larger is better, as for area and volume)."""
    if metric in SPANS:
        return SPANS[metric]
    v = np.asarray(values if values is not None else [], dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(v, [1, 99])
    return float(lo), float(hi if hi > lo else lo + 1.0)


def quality_colors(values: np.ndarray, metric: str) -> np.ndarray:
    """RGBA colours (k, 4) floats in [0, 1] for ``values`` of ``metric`` (module docstring)."""
    bad, good = span(metric, values)
    v = np.asarray(values, dtype=np.float64)
    t = np.clip((np.nan_to_num(v, nan=bad) - bad) / (good - bad), 0.0, 1.0) * (len(RAMP) - 1)
    i = np.minimum(t.astype(np.int64), len(RAMP) - 2)
    f = (t - i)[:, None]
    rgb = RAMP[i] * (1.0 - f) + RAMP[i + 1] * f
    return np.hstack([rgb, np.ones((rgb.shape[0], 1))])


def describe(metric: str, values: np.ndarray | None = None) -> str:
    """One line saying the colours and their span, e.g. ``colours: red = radius_ratio 10 or
    worse, green = 5.5, blue = 1 (MeshLab's quality ramp)``."""
    bad, good = span(metric, values)
    unit = UNITS.get(metric, "")
    return (f"colours: red = {metric} {bad:g}{unit} or worse, green = {(bad + good) / 2:g}{unit}, "
            f"blue = {good:g}{unit} (MeshLab's quality ramp)")

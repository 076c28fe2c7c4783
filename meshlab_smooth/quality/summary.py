"""Triangle quality summary of a surface mesh: statistics, threshold counts, tables.

The statistics and thresholds are those the reference thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 2.3 and ch. 4) reads off its
min angle and radius ratio distributions: few triangles under 10/20/30
degrees, few with radius ratio over 2/5/10 ("radius ratio >= 5" = bad).
Metrics are the Verdict ones of :mod:`meshlab_smooth.quality.triangle`.
"""

from __future__ import annotations

import json
import math

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.quality.triangle import METRICS, metrics_and_degenerate
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.surface.orientation import folded_faces

#: thresholds of the count entries
MIN_ANGLE_THRESHOLDS = (10, 20, 30)
RADIUS_RATIO_THRESHOLDS = (2, 5, 10)
#: statistics computed for every metric
STATS = ("min", "p1", "p5", "p50", "p95", "p99", "mean", "max")


def _as_surface(mesh) -> SurfaceMesh:
    if isinstance(mesh, SurfaceMesh):
        return mesh
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return SurfaceMesh(mesh[0], mesh[1])
    raise MeshInputError(
        f"triangle quality summary: expected a SurfaceMesh or a (vertices, faces) pair, got {type(mesh).__name__}"
    )


def _stats(values: np.ndarray) -> dict:
    if values.size == 0:
        return {k: None for k in STATS}
    # percentiles by the 'lower' rule pick real element values, so inf never
    # turns into NaN by interpolation
    pct = np.percentile(values, [1, 5, 50, 95, 99], method="lower")
    with np.errstate(invalid="ignore", over="ignore"):
        mean = float(np.mean(values))
    return {
        "min": float(values.min()),
        "p1": float(pct[0]),
        "p5": float(pct[1]),
        "p50": float(pct[2]),
        "p95": float(pct[3]),
        "p99": float(pct[4]),
        "mean": mean,
        "max": float(values.max()),
    }


def triangle_quality_summary(surface_or_V_F) -> dict:
    """Quality summary dict of a triangle mesh.

    Parameters
    ----------
    surface_or_V_F : SurfaceMesh or (vertices, faces)
        The mesh. It must have valid face indices.

    Returns a dict with keys ``vertices``, ``faces``, ``degenerate_faces``,
    ``nonmanifold_edges``, ``nonmanifold_vertices``, ``folded_faces`` (faces whose normal points
    against the surface around them, :func:`meshlab_smooth.surface.orientation.folded_faces`), ``metrics`` (name ->
    {min, p1, p5, p50, p95, p99, mean, max}, None values for a mesh without
    faces), ``min_angle_lt_10/20/30`` and ``radius_ratio_gt_2/5/10`` (face
    counts). Values are Python ints / floats (inf for zero-area faces; use
    :func:`to_json_safe` before strict JSON).
    """
    s = _as_surface(surface_or_V_F)
    if s.n_faces and (s.faces.min() < 0 or s.faces.max() >= s.n_vertices):
        raise MeshInputError("triangle quality summary: face indices out of range")
    values, degenerate = metrics_and_degenerate(s.vertices, s.faces)
    deg = int(np.count_nonzero(degenerate))
    out = {
        "vertices": s.n_vertices,
        "faces": s.n_faces,
        "degenerate_faces": deg,
        "nonmanifold_edges": s.n_nonmanifold_edges,
        "nonmanifold_vertices": int(s.nonmanifold_vertices.size),
        "folded_faces": int(folded_faces(s.vertices, s.faces).sum()),
        "metrics": {name: _stats(values[name]) for name in METRICS},
    }
    for t in MIN_ANGLE_THRESHOLDS:
        out[f"min_angle_lt_{t}"] = int(np.count_nonzero(values["min_angle"] < t))
    for t in RADIUS_RATIO_THRESHOLDS:
        out[f"radius_ratio_gt_{t}"] = int(np.count_nonzero(values["radius_ratio"] > t))
    return out


def to_json_safe(obj):
    """Copy of ``obj`` that strict JSON accepts: inf / -inf / NaN floats become
    the strings "inf" / "-inf" / "nan", numpy scalars and arrays become Python
    numbers and lists, tuples become lists.

    Parameters
    ----------
    obj : any nesting of dict / list / tuple / numbers / numpy values
    """
    if isinstance(obj, dict):
        return {str(k): to_json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_json_safe(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    return obj


def dumps(summary: dict, **kwargs) -> str:
    """Strict JSON text of a summary (through :func:`to_json_safe`); kwargs go to json.dumps."""
    return json.dumps(to_json_safe(summary), allow_nan=False, **kwargs)


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    x = float(x)
    if math.isinf(x) or math.isnan(x):
        return str(x)
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f"{x:.3e}"
    return f"{x:.4g}"


_TABLE_STATS = ("min", "p1", "p5", "p50", "mean", "max")


def format_summary(summary: dict) -> str:
    """Compact human-readable table of a :func:`triangle_quality_summary` dict.

    Parameters
    ----------
    summary : dict
        As returned by :func:`triangle_quality_summary` (or its JSON-safe copy).
    """
    lines = [
        f"vertices {summary['vertices']}  faces {summary['faces']}  degenerate {summary['degenerate_faces']}  "
        f"non-manifold edges {summary['nonmanifold_edges']}  vertices {summary['nonmanifold_vertices']}"
    ]
    w = 10
    lines.append(f"{'metric':<16}" + "".join(f"{s:>{w}}" for s in _TABLE_STATS))
    for name, st in summary["metrics"].items():
        lines.append(f"{name:<16}" + "".join(f"{_fmt(st.get(s)):>{w}}" for s in _TABLE_STATS))
    lines.append(
        "min angle < "
        + "/".join(str(t) for t in MIN_ANGLE_THRESHOLDS)
        + " deg: "
        + " / ".join(str(summary[f"min_angle_lt_{t}"]) for t in MIN_ANGLE_THRESHOLDS)
        + "   radius ratio > "
        + "/".join(str(t) for t in RADIUS_RATIO_THRESHOLDS)
        + ": "
        + " / ".join(str(summary[f"radius_ratio_gt_{t}"]) for t in RADIUS_RATIO_THRESHOLDS)
    )
    return "\n".join(lines)


def _num(x):
    if x is None:
        return None
    if isinstance(x, str):
        return float(x)  # "inf" / "nan" from to_json_safe
    return float(x)


def _change(b, a) -> str:
    b, a = _num(b), _num(a)
    if b is None or a is None or not (math.isfinite(b) and math.isfinite(a)):
        return "-"
    d = a - b
    return ("+" if d > 0 else "") + _fmt(d)


def compare_summaries(before: dict, after: dict, labels: tuple[str, str] = ("before", "after"),
                      metrics=None) -> str:
    """Before / after table of two :func:`triangle_quality_summary` dicts.

    Parameters
    ----------
    before, after : dict
        Summaries of the same mesh before and after an operation.
    labels : (str, str), default ("before", "after")
        Column titles.
    metrics : iterable of str, optional
        Metrics to show; default all of them.
    """
    w = 12
    rows = [f"{'':<24}{labels[0]:>{w}}{labels[1]:>{w}}{'change':>{w}}"]

    def row(title, b, a):
        rows.append(f"{title:<24}{_fmt(b):>{w}}{_fmt(a):>{w}}{_change(b, a):>{w}}")

    for key in ("vertices", "faces", "degenerate_faces", "nonmanifold_edges", "nonmanifold_vertices",
                "folded_faces"):
        row(key, before.get(key), after.get(key))
    for name in before["metrics"]:
        if name not in after["metrics"] or (metrics is not None and name not in metrics):
            continue
        for s in _TABLE_STATS:
            row(f"{name} {s}", before["metrics"][name].get(s), after["metrics"][name].get(s))
    for t in MIN_ANGLE_THRESHOLDS:
        row(f"min angle < {t} deg", before[f"min_angle_lt_{t}"], after[f"min_angle_lt_{t}"])
    for t in RADIUS_RATIO_THRESHOLDS:
        row(f"radius ratio > {t}", before[f"radius_ratio_gt_{t}"], after[f"radius_ratio_gt_{t}"])
    return "\n".join(rows)

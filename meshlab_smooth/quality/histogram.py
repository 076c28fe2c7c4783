"""Quality histograms (min angle and radius ratio) as PNG, like the thesis figures.

The reference thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", ch. 4,
figures 4.1 - 4.4) shows, per mesh, the distribution of minimum angles and of
radius ratios. :func:`save_quality_histograms` draws the same for one triangle
mesh or a before / after pair (one row per mesh, shared axes so rows compare);
:func:`save_histograms_from_values` draws any precomputed per-element values,
so tetrahedral meshes (min dihedral angle, radius ratio R / 3r) reuse it.

Radius ratios are shown on a clipped range (default 1 .. 10) with an overflow
bar for larger values, including the inf of zero-area elements.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.quality.triangle import min_angle, radius_ratio
from meshlab_smooth.surface.mesh import SurfaceMesh

#: default display ranges (lo, hi); values above hi go to the overflow bar
DEFAULT_RANGES = {"min angle": (0.0, 60.0), "radius ratio": (1.0, 10.0)}


def _vf(mesh):
    if isinstance(mesh, SurfaceMesh):
        return mesh.vertices, mesh.faces
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return mesh
    raise MeshInputError(f"quality histogram: expected a SurfaceMesh or (vertices, faces), got {type(mesh).__name__}")


def _range_for(metric: str, arrays: list[np.ndarray], ranges: dict) -> tuple[float, float]:
    if metric in ranges:
        lo, hi = ranges[metric]
    else:
        lo, hi = None, None
    finite = np.concatenate([a[np.isfinite(a)] for a in arrays]) if arrays else np.zeros(0)
    if lo is None or hi is None:
        if finite.size:
            lo = float(finite.min()) if lo is None else lo
            hi = float(np.percentile(finite, 99)) if hi is None else hi
        else:
            lo, hi = 0.0, 1.0
    if metric == "min angle" and finite.size and finite.max() > hi:
        # tetrahedra: min dihedral angles reach 70.5 deg; widen to the next multiple of 10
        hi = float(np.ceil(finite.max() / 10.0) * 10.0)
    if hi <= lo:
        hi = lo + 1.0
    return float(lo), float(hi)


def save_histograms_from_values(
    path_png: str | os.PathLike,
    values: dict[str, dict[str, np.ndarray]],
    ranges: dict[str, tuple[float, float]] | None = None,
    bins: int = 30,
    title: str | None = None,
) -> Path:
    """Draw histograms of precomputed per-element values and save a PNG.

    Parameters
    ----------
    path_png : str or PathLike
        Output image (its folder must exist and be writable).
    values : dict label -> dict metric -> array
        One row per label (e.g. "before", "after"), one column per metric
        (e.g. "min angle", "radius ratio"); all labels should have the same
        metrics. Non-finite values are counted in the overflow bar.
    ranges : dict metric -> (lo, hi) or None, default None
        Display ranges; defaults to :data:`DEFAULT_RANGES` for known metrics
        and min .. 99th percentile otherwise. Values above ``hi`` (or inf) are
        counted in a separate overflow bar right of the range, values below
        ``lo`` in the first bin.
    bins : int, default 30
        Number of bins inside the range.
    title : str or None, default None
        Figure title.

    Returns the written path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    p = Path(path_png)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise MeshInputError(f"{p}: output folder {folder} does not exist or is not writable")
    if not values:
        raise MeshInputError("quality histogram: no values given")
    labels = list(values)
    metrics: list[str] = []
    for lab in labels:
        for name in values[lab]:
            if name not in metrics:
                metrics.append(name)
    rng = dict(DEFAULT_RANGES)
    rng.update(ranges or {})
    fig, axes = plt.subplots(
        len(labels), len(metrics), figsize=(4.2 * len(metrics), 3.0 * len(labels)), squeeze=False
    )
    for j, name in enumerate(metrics):
        arrays = [np.asarray(values[lab][name], dtype=np.float64).ravel() for lab in labels if name in values[lab]]
        lo, hi = _range_for(name, arrays, rng)
        edges = np.linspace(lo, hi, bins + 1)
        width = edges[1] - edges[0]
        counts = []
        for lab in labels:
            a = np.asarray(values[lab].get(name, np.zeros(0)), dtype=np.float64).ravel()
            a = a[~np.isnan(a)]
            over = int(np.count_nonzero(a > hi))
            inside = np.clip(a[a <= hi], lo, hi)
            h, _ = np.histogram(inside, bins=edges)
            counts.append((h, over, a.size))
        # same y axis when rows hold the same number of elements (before / after)
        same_size = len({total for _, _, total in counts}) == 1
        ymax_all = max(max(h.max(initial=0), over) for h, over, _ in counts) or 1
        has_overflow = any(over for _, over, _ in counts) or name == "radius ratio"
        for i, lab in enumerate(labels):
            ax = axes[i, j]
            h, over, total = counts[i]
            ax.bar(edges[:-1], h, width=width, align="edge", color="tab:blue", edgecolor="white", linewidth=0.3)
            if has_overflow:
                ax.bar([hi + 0.5 * width], [over], width=width, align="edge", color="tab:red")
                ax.set_xlim(lo, hi + 1.5 * width)
                ticks = [t for t in MaxNLocator(6).tick_values(lo, hi) if lo <= t <= hi - width]
                ax.set_xticks(ticks + [hi + width])
                ax.set_xticklabels([f"{t:g}" for t in ticks] + [f">{hi:g}"])
            else:
                ax.set_xlim(lo, hi)
            ymax = ymax_all if same_size else (max(h.max(initial=0), over) or 1)
            ax.set_ylim(0, ymax * 1.05)
            ax.set_title(f"{lab}: {name} ({total} elements)", fontsize=9)
            ax.set_xlabel(name, fontsize=8)
            ax.set_ylabel("count", fontsize=8)
            ax.tick_params(labelsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    try:
        fig.savefig(p, dpi=110)
    except OSError as exc:
        raise MeshInputError(f"{p}: cannot write the image: {exc}") from None
    finally:
        plt.close(fig)
    return p


def save_quality_histograms(
    path_png: str | os.PathLike,
    mesh,
    other=None,
    labels: tuple[str, str] = ("before", "after"),
    bins: int = 30,
    ranges: dict[str, tuple[float, float]] | None = None,
) -> Path:
    """Min angle and radius ratio histograms of a triangle mesh (or a before / after pair).

    Parameters
    ----------
    path_png : str or PathLike
        Output PNG path.
    mesh : SurfaceMesh or (vertices, faces)
        First (or only) mesh.
    other : SurfaceMesh or (vertices, faces) or None, default None
        Second mesh, drawn in a second row with the same axes.
    labels : (str, str), default ("before", "after")
        Row labels; only the first is used without ``other``.
    bins : int, default 30
        Bins inside the display range.
    ranges : dict or None, default None
        Display ranges, default min angle 0 .. 60 and radius ratio 1 .. 10
        (larger values and zero-area faces in the overflow bar).

    Returns the written path.
    """
    meshes = [mesh] if other is None else [mesh, other]
    values = {}
    for lab, m in zip(labels, meshes):
        V, F = _vf(m)
        values[lab] = {"min angle": min_angle(V, F), "radius ratio": radius_ratio(V, F)}
    if len(values) < len(meshes):
        raise MeshInputError("quality histogram: the two labels must differ")
    return save_histograms_from_values(path_png, values, ranges=ranges, bins=bins)

"""Histograms of tet quality as PNG (matplotlib, Agg backend, no display needed).

The thesis ("A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and
3D", Figures 4.3-4.4) shows, per mesh, the distribution of minimum dihedral angles
and of radius ratios; :func:`plot_quality_histograms` draws the same two panels,
one column per mesh, so a before/after pair is side by side on shared bins.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.quality import SLIVER_RADIUS_RATIO, tet_quality


def plot_quality_histograms(
    meshes,
    path,
    *,
    labels=None,
    dihedral_bins: int = 36,
    radius_ratio_max: float = 20.0,
    radius_ratio_bins: int = 38,
    dpi: int = 100,
) -> Path:
    """Save min-dihedral and radius-ratio histograms of one or more tet meshes.

    Parameters
    ----------
    meshes : TetMesh, dict of metrics, or a sequence of them
        One column per mesh (two for before/after). A dict is the output of
        :func:`~meshlab_smooth.tet.quality.tet_quality`.
    path : str or Path
        PNG file to write.
    labels : sequence of str, optional
        Column titles; default "mesh 1", ... or "before"/"after" for two.
    dihedral_bins : int, default 36
        Bins over 0-90 degrees (angles above 90 go in the last bin).
    radius_ratio_max : float, default 20.0
        Cap of the radius-ratio axis (which ends at the largest value, at least 2);
        larger values (and inf) go in the last bin.
    radius_ratio_bins : int, default 38
        Bins over [1, radius_ratio_max].
    dpi : int, default 100

    Returns
    -------
    Path of the PNG.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if isinstance(meshes, (TetMesh, dict)):
        meshes = [meshes]
    meshes = list(meshes)
    if not meshes:
        raise MeshInputError("plot_quality_histograms needs at least one mesh")
    if labels is None:
        labels = ["before", "after"] if len(meshes) == 2 else [f"mesh {i + 1}" for i in range(len(meshes))]
    if len(labels) != len(meshes):
        raise MeshInputError(f"{len(labels)} labels for {len(meshes)} meshes")
    qs = [m if isinstance(m, dict) else tet_quality(m, metrics=["min_dihedral", "radius_ratio"]) for m in meshes]
    path = Path(path)
    if not path.parent.is_dir():
        raise MeshInputError(f"{path}: the folder {path.parent} does not exist")

    dbins = np.linspace(0.0, 90.0, dihedral_bins + 1)
    # shared radius-ratio axis: up to the largest finite value, capped
    finite_max = max(
        (float(np.max(r[np.isfinite(r)], initial=1.0)) for r in (np.asarray(q["radius_ratio"]) for q in qs)),
        default=1.0,
    )
    if any(not np.all(np.isfinite(q["radius_ratio"])) for q in qs):
        finite_max = radius_ratio_max
    capped = finite_max > radius_ratio_max
    radius_ratio_max = float(np.clip(finite_max, 2.0, radius_ratio_max))
    rbins = np.linspace(1.0, radius_ratio_max, radius_ratio_bins + 1)
    fig = Figure(figsize=(4.2 * len(meshes), 6.4), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, len(meshes), squeeze=False)
    for col, (q, label) in enumerate(zip(qs, labels)):
        md = np.clip(np.asarray(q["min_dihedral"]), 0.0, 90.0)
        rr = np.asarray(q["radius_ratio"], dtype=np.float64)
        rr = np.clip(np.where(np.isfinite(rr), rr, radius_ratio_max), 1.0, radius_ratio_max)
        ax = axes[0, col]
        ax.hist(md, bins=dbins, color="tab:blue")
        ax.set_title(f"{label} ({len(md)} tets)")
        ax.set_xlabel("min dihedral angle (deg)")
        ax.text(
            0.98, 0.95, f"< 10 deg: {np.count_nonzero(md < 10)}", ha="right", va="top",
            transform=ax.transAxes,
        )
        ax = axes[1, col]
        ax.hist(rr, bins=rbins, color="tab:orange")
        ax.set_xlabel("radius ratio R/3r" + (f" (last bin: >= {radius_ratio_max:g})" if capped else ""))
        n_sl = np.count_nonzero(np.asarray(q["radius_ratio"]) > SLIVER_RADIUS_RATIO)
        ax.text(
            0.98, 0.95, f"slivers (> {SLIVER_RADIUS_RATIO:g}): {n_sl}", ha="right", va="top",
            transform=ax.transAxes,
        )
    axes[0, 0].set_ylabel("tets")
    axes[1, 0].set_ylabel("tets")
    fig.tight_layout()
    fig.savefig(path, format="png")
    return path

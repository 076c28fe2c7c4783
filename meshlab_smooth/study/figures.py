"""PNG figures shaped like the thesis's Figures 4.1-4.4: per method a mesh snapshot coloured by quality,
the distribution of smallest (dihedral) angles and the distribution of radius ratios.

"A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and 3D", ch. 4:
"first on the left are mesh output, in the middle are distribution of min angles,
on the right are distribution of radius ratios". Drawn with matplotlib's Agg
canvas (no display needed):

* planar meshes: ``tripcolor`` in the mesh's plane, one colour per triangle;
* curved surfaces: a ``Poly3DCollection`` view;
* tet meshes: a cut view -- the tets whose centroid lies on the lower side of the
  mid plane across the mesh's thinnest axis, drawn by their exposed faces, each
  face coloured by its tet (like the thesis's cross-section of a cylinder).

Colours are the smallest angle (triangles, 0-60 degrees) or smallest dihedral
angle (tets, 0-70.5 degrees), viridis, the same scale in every row.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError

#: colour and histogram ranges per kind: (angle max for colours, angle bins, radius-ratio range, rr bins)
_RANGES = {
    "triangle": (60.0, np.linspace(0.0, 60.0, 31), (1.0, 5.0), 32),
    "tet": (70.5288, np.linspace(0.0, 90.0, 37), (1.0, 10.0), 36),
}
#: radius-ratio ticks per kind (the red overflow bar right of them: > 5 triangles, > 10 = slivers for tets)
_RR_TICKS = {"triangle": [1, 2, 3, 4], "tet": [1, 3, 5, 7, 9]}
#: face count above which snapshots draw a deterministic subset (keeps figures fast)
MAX_DRAWN_FACES = 30000


def _planar_2d(mesh):
    frame = mesh.planar_frame()
    origin, _, u, v = frame
    d = mesh.vertices - origin
    return np.c_[d @ u, d @ v]


def _tet_cut(tet, angle):
    """Exposed faces (k, 3, 3) of the tets below the mid plane across the thinnest axis, and their tets' values."""
    P, T = tet.points, tet.tets
    ext = P.max(axis=0) - P.min(axis=0)
    axis = int(np.argmin(ext))
    mid = 0.5 * (P[:, axis].max() + P[:, axis].min())
    keep = np.flatnonzero(P[T].mean(axis=1)[:, axis] <= mid)
    if keep.size == 0:
        keep = np.arange(len(T))
    local = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
    faces = T[keep][:, local].reshape(-1, 3)
    owner = np.repeat(keep, 4)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = cnt[inv.ravel()] == 1
    return P[faces[once]], angle[owner[once]], axis


def _snapshot(ax, kind, mesh, angle, vmax, cmap):
    if kind == "planar":
        xy = _planar_2d(mesh)
        ax.tripcolor(xy[:, 0], xy[:, 1], mesh.faces, facecolors=angle, cmap=cmap, vmin=0.0, vmax=vmax,
                     edgecolors="k", linewidth=0.15)
        ax.set_aspect("equal")
        ax.set_axis_off()
        return
    if kind == "tet":
        polys, vals, axis = _tet_cut(mesh, angle)
        pts = mesh.points
    else:
        polys, vals, axis = mesh.vertices[mesh.faces], angle, None
        pts = mesh.vertices
    if len(polys) > MAX_DRAWN_FACES:  # every k-th face: deterministic and even
        step = int(np.ceil(len(polys) / MAX_DRAWN_FACES))
        polys, vals = polys[::step], vals[::step]
    from matplotlib import colormaps
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    colors = colormaps[cmap](np.clip(vals / vmax, 0.0, 1.0))
    coll = Poly3DCollection(polys, facecolors=colors, edgecolors=(0, 0, 0, 0.25), linewidths=0.1)
    ax.add_collection3d(coll)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-3 * max(float((hi - lo).max()), 1e-300)), zoom=1.15)
    if axis is not None:  # the kept tets lie below the cut: look at the cut from the + side of its axis
        elev, azim = {0: (15, 0), 1: (15, 90), 2: (65, -60)}[axis]
        ax.view_init(elev=elev, azim=azim)
    else:
        ax.view_init(elev=35, azim=-60)
    ax.set_axis_off()


def save_comparison_figure(path, kind: str, rows, title: str = "") -> Path:
    """Save one figure: a row per mesh (original, then each method) with snapshot and two histograms.

    Parameters
    ----------
    path : str or Path
        PNG to write (folder must exist).
    kind : {"planar", "surface", "tet"}
        Input kind (selects the snapshot and the metric ranges).
    rows : sequence of (label, mesh, values)
        ``values`` from :func:`meshlab_smooth.study.measures.element_values`.
    title : str, default ""
        Figure title.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    path = Path(path)
    if not path.parent.is_dir():
        raise MeshInputError(f"{path}: the folder {path.parent} does not exist")
    rows = list(rows)
    if not rows:
        raise MeshInputError("comparison figure: no rows")
    vmax, abins, (rlo, rhi), rbins = _RANGES["tet" if kind == "tet" else "triangle"]
    redges = np.linspace(rlo, rhi, rbins + 1)
    angle_name = "min dihedral angle (deg)" if kind == "tet" else "min angle (deg)"
    cmap = "viridis"
    fig = Figure(figsize=(11.0, 2.9 * len(rows) + 0.6), dpi=90)
    FigureCanvasAgg(fig)
    counts_a = [np.histogram(np.clip(v["angle"], 0, abins[-1]), bins=abins)[0] for _, _, v in rows]
    ymax_a = max(int(c.max(initial=0)) for c in counts_a) or 1
    rr_all = []
    for _, _, v in rows:
        rr = np.asarray(v["radius_ratio"], dtype=np.float64)
        over = int(np.count_nonzero(~(rr <= rhi)))
        h = np.histogram(np.clip(rr[rr <= rhi], rlo, rhi), bins=redges)[0]
        rr_all.append((h, over))
    ymax_r = max(max(int(h.max(initial=0)), o) for h, o in rr_all) or 1
    width = redges[1] - redges[0]
    grid = fig.add_gridspec(len(rows), 3, width_ratios=(1.25, 1.0, 1.0), left=0.01, right=0.87,
                            bottom=0.45 / fig.get_figheight(), top=1.0 - 0.6 / fig.get_figheight(),
                            wspace=0.22, hspace=0.4)
    for i, (label, mesh, v) in enumerate(rows):
        ax = fig.add_subplot(grid[i, 0], projection=None if kind == "planar" else "3d")
        _snapshot(ax, kind, mesh, np.asarray(v["angle"]), vmax, cmap)
        ax.set_title(label, fontsize=9)
        ax = fig.add_subplot(grid[i, 1])
        ax.bar(abins[:-1], counts_a[i], width=abins[1] - abins[0], align="edge", color="tab:blue")
        ax.set_xlim(abins[0], abins[-1])
        ax.set_ylim(0, ymax_a * 1.05)
        low = 10 if kind == "tet" else 30
        ax.text(0.02, 0.95, f"< {low} deg: {int(np.count_nonzero(np.asarray(v['angle']) < low))}",
                transform=ax.transAxes, ha="left", va="top", fontsize=8)
        ax.set_xlabel(angle_name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax = fig.add_subplot(grid[i, 2])
        h, over = rr_all[i]
        ax.bar(redges[:-1], h, width=width, align="edge", color="tab:orange")
        ax.bar([rhi + 0.5 * width], [over], width=width, align="edge", color="tab:red")
        ax.set_xlim(rlo, rhi + 1.5 * width)
        ticks = _RR_TICKS["tet" if kind == "tet" else "triangle"]
        ax.set_xticks(ticks + [rhi + width])
        ax.set_xticklabels([f"{t:g}" for t in ticks] + [f">{rhi:g}"])
        ax.get_xticklabels()[-1].set_color("tab:red")
        ax.set_ylim(0, ymax_r * 1.05)
        rr = np.asarray(v["radius_ratio"])
        note = (f"slivers (> 10): {int(np.count_nonzero(rr > 10))}" if kind == "tet"
                else f">= 5: {int(np.count_nonzero(rr >= 5))}")
        ax.text(0.98, 0.95, note, transform=ax.transAxes, ha="right",
                va="top", fontsize=8)
        ax.set_xlabel("radius ratio " + ("R/3r" if kind == "tet" else "R/2r"), fontsize=8)
        ax.tick_params(labelsize=7)
    if title:  # fixed margins (the grid above): tight_layout would cost a full extra draw
        fig.suptitle(title, fontsize=11, y=1.0 - 0.15 / fig.get_figheight())
    cax = fig.add_axes((0.895, 0.3, 0.012, 0.4))
    fig.colorbar(ScalarMappable(Normalize(0.0, vmax), cmap=cmap), cax=cax, label=angle_name)
    try:
        fig.savefig(path, format="png")
    except OSError as exc:
        raise MeshInputError(f"{path}: cannot write the image: {exc}") from None
    return path

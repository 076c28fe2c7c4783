"""Per-tet data (region ids, fields) through the operations that change the tets.

A tet mesh read from a file often carries per-tet data (``TetMesh.cell_data``): the region or
material id of every tet (Medit's ``ref``, Gmsh's physical group), or a field. The operations
of this package replace tets, so they would leave that data behind; :func:`keeps_cell_data`
wraps each public operation so that it does not:

* **regions** are the classes of tets with equal values in every integer cell-data field
  (:func:`region_labels`). With one region, the operation runs on the whole mesh. With more,
  it runs on each region alone, whose boundary is then its outer boundary and its interfaces
  with the other regions, kept frozen (vertices and triangles unchanged, so that the regions
  still meet face to face), and the regions are joined again (:func:`join_regions`). A moving
  boundary (``"slide"``, ``"surface"``) would move an interface on one side only, so it is
  refused for a mesh of several regions.
* **values**: every new tet takes the values of the input tet nearest its centroid within its
  own region (the region ids are then exact; a real-valued field is carried, not
  interpolated). Where the tets are the input's (smoothing without flips) they are copied.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.spatial import cKDTree

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.mesh import TetMesh

#: statistics of the per-region runs that are worst-case figures (the smallest over the regions)
_MIN_KEYS = ("initial_min_quality", "final_min_quality", "fixed_phase_min_quality")


def region_labels(tet: TetMesh) -> np.ndarray | None:
    """Region index (m,) of every tet: tets with equal values in every integer (or boolean)
    cell-data field share one. None where there is one region or none."""
    fields = [v for v in tet.cell_data.values() if v.ndim == 1 and v.dtype.kind in "iub"]
    if not fields:
        return None
    _, labels = np.unique(np.stack(fields, axis=1), axis=0, return_inverse=True)
    labels = labels.reshape(-1)
    return labels if labels.max() > 0 else None


def _centroids(tet: TetMesh) -> np.ndarray:
    return tet.points[tet.tets].mean(axis=1)


def carry_cell_data(source: TetMesh, out: TetMesh) -> TetMesh:
    """Give ``out`` (a mesh made from ``source``) the cell data of ``source``: copied where the
    tets are the same, else each tet the values of the source tet nearest its centroid."""
    if not source.cell_data:
        return out
    if out.tets.shape == source.tets.shape and np.array_equal(out.tets, source.tets):
        out.cell_data = {k: v.copy() for k, v in source.cell_data.items()}
        return out
    _, nearest = cKDTree(_centroids(source)).query(_centroids(out))
    out.cell_data = {k: v[nearest] for k, v in source.cell_data.items()}
    return out


def _region(tet: TetMesh, mask: np.ndarray, index: int) -> tuple[TetMesh, np.ndarray]:
    """The tets of ``mask`` as a mesh of their own, and the input id of each of its points."""
    ids = np.unique(tet.tets[mask])
    # the tets over their points, numbered 0.. in ``ids`` (sorted input ids)
    sub = TetMesh(tet.points[ids], np.searchsorted(ids, tet.tets[mask]), orient="reject",
                  manifold_boundary="allow",
                  cell_data={k: v[mask] for k, v in tet.cell_data.items()},
                  name=f"{tet.name} (region {index})")
    return sub, ids


def _as_keys(points: np.ndarray) -> np.ndarray:
    """Each row of ``points`` as one sortable 24-byte key."""
    return np.ascontiguousarray(points, dtype=np.float64).view(np.dtype((np.void, 24))).reshape(-1)


def join_regions(tet: TetMesh, parts: list[tuple[TetMesh, np.ndarray, np.ndarray, bool]]) -> TetMesh:
    """One mesh of the regions ``parts`` (each an operation's result, the input ids of its
    input's points, the mask of its input's tets, and whether its tets are its input's). Where no
    region's tets changed (smoothing),
    every point and tet keeps its input id. Else a point of a result where an input point of its
    region was is that point (frozen boundaries and interfaces do not move, so the regions meet
    on the same points), the others are new, and the tets come region after region; points no
    tet uses any more are dropped."""
    if all(same for *_, same in parts):
        points, tets = tet.points.copy(), tet.tets.copy()
        data = {k: np.empty_like(v) for k, v in tet.cell_data.items()}
        for out, ids, mask, _ in parts:
            points[ids] = out.points
            for k in data:
                data[k][mask] = out.cell_data[k]
        return TetMesh(points, tets, orient="reject", manifold_boundary="allow", cell_data=data, name=tet.name)
    points = [tet.points]
    tets, data = [], {k: [] for k in tet.cell_data}
    n = tet.n_points
    for out, ids, *_ in parts:
        # a point is the input's where its coordinates are bit for bit those of a region's point
        known, mine = _as_keys(tet.points[ids]), _as_keys(out.points)
        order = np.argsort(known)
        pos = np.minimum(np.searchsorted(known[order], mine), len(known) - 1)
        hit = known[order][pos] == mine
        gid = np.empty(out.n_points, dtype=np.int64)
        gid[hit] = ids[order[pos[hit]]]
        gid[~hit] = n + np.arange(np.count_nonzero(~hit))
        n += int(np.count_nonzero(~hit))
        points.append(out.points[~hit])
        tets.append(gid[out.tets])
        for k in data:
            data[k].append(out.cell_data[k])
    return TetMesh(np.concatenate(points), np.concatenate(tets), orient="reject", unreferenced="drop",
                   manifold_boundary="allow", cell_data={k: np.concatenate(v) for k, v in data.items()},
                   name=tet.name)


def _joined_stats(runs: list[dict]) -> dict:
    """One statistics dict of per-region runs: counts and seconds summed, worst qualities the
    smallest, flags true if true for one region; ``["regions"]`` has every run's own."""
    out: dict = {}
    for st in runs:
        for k, v in st.items():
            if k not in out:
                out[k] = v
            elif k in _MIN_KEYS:
                out[k] = min(out[k], v)
            elif isinstance(v, bool):
                out[k] = out[k] or v
            elif isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(out[k], bool):
                out[k] = out[k] + v
    out["regions"] = runs
    return out


def keeps_cell_data(operation):
    """Wrap ``operation(tet, ...) -> (TetMesh, stats)`` so that the result keeps the input's cell
    data, region by region (module docstring). A ``time_limit`` is shared among the regions by
    their numbers of tets."""

    @functools.wraps(operation)
    def run(tet: TetMesh, *args, **kwargs):
        labels = region_labels(tet)
        if labels is None:
            out, stats = operation(tet, *args, **kwargs)
            return carry_cell_data(tet, out), stats
        boundary = kwargs.get("boundary", "frozen")
        n_regions = int(labels.max()) + 1
        if boundary != "frozen":
            fields = sorted(k for k, v in tet.cell_data.items() if v.dtype.kind in "iub")
            raise MeshInputError(
                f"{tet.name}: {n_regions} regions (cell data {', '.join(map(repr, fields))}): "
                f"boundary={boundary!r} would move the interfaces between them on one side only; "
                "use boundary='frozen', which keeps the interfaces, or drop the region ids")
        time_limit = kwargs.get("time_limit")
        parts, runs = [], []
        for r in range(n_regions):
            mask = labels == r
            sub, ids = _region(tet, mask, r)
            if time_limit is not None and np.isfinite(time_limit):
                kwargs["time_limit"] = time_limit * mask.sum() / len(labels)
            out, stats = operation(sub, *args, **kwargs)
            same = out.tets.shape == sub.tets.shape and np.array_equal(out.tets, sub.tets)
            parts.append((carry_cell_data(sub, out), ids, mask, same))
            runs.append(stats)
        return join_regions(tet, parts), _joined_stats(runs)

    return run

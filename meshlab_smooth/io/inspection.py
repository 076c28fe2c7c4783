"""Files for looking at tet quality in ParaView and MeshLab.

* :func:`write_quality_volume`: the tet mesh as ``.vtu`` / legacy ``.vtk`` (or any
  meshio volume format) with every metric of :mod:`meshlab_smooth.tet.quality` as
  cell data; ParaView colours by them directly. The thesis ("A Comparative Study
  of Mesh Smoothing Methods with Flipping in 2D and 3D", sec. 3.2) inspected its
  meshes in ParaView.
* :func:`write_boundary_quality_ply`: the boundary surface as PLY, each face
  carrying the quality of the tet it bounds as MeshLab *face quality* and as a
  face colour (:mod:`meshlab_smooth.quality.colors`: red = bad, blue = good, over
  the metric's fixed span), with no vertex colour, so that MeshLab shows the
  quality as soon as it opens the file.
* :func:`write_worst_tets_ply`: the worst tets as separate triangles, each tet
  shrunk toward its centroid so interior slivers are visible one by one in MeshLab.

Infinite metric values (flat tets) are written as ``inf_value`` (default 1e6) so
that colour ranges and PLY readers stay sane.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.ply import write_layer_ply
from meshlab_smooth.io.volume import write_tet_mesh
from meshlab_smooth.quality.colors import describe, quality_colors
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.tet.mesh import LOCAL_FACES, TetMesh
from meshlab_smooth.tet.quality import METRICS, tet_quality

#: Metrics for which a larger value is worse (the rest: smaller is worse).
HIGHER_IS_WORSE = frozenset({"radius_ratio", "aspect_ratio", "aspect_gamma", "max_dihedral"})
#: Default cap written in place of inf.
INF_VALUE = 1.0e6


def _finite(values: np.ndarray, inf_value: float) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    return np.where(np.isposinf(v), inf_value, np.where(np.isneginf(v), -inf_value, v))


def _quality(mesh: TetMesh, quality: dict | None) -> dict:
    if quality is None:
        return tet_quality(mesh)
    for key, val in quality.items():
        if len(val) != mesh.n_tets:
            raise MeshInputError(f"quality {key!r} has {len(val)} values for {mesh.n_tets} tets")
    return quality


def _metric(mesh: TetMesh, metric: str, quality: dict | None) -> np.ndarray:
    if metric not in METRICS:
        raise MeshInputError(f"unknown tet metric {metric!r}; known: {', '.join(METRICS)}")
    if quality is not None and metric in quality:
        return np.asarray(quality[metric], dtype=np.float64)
    return tet_quality(mesh, metrics=[metric])[metric]


def write_quality_volume(
    path,
    mesh: TetMesh,
    quality: dict | None = None,
    *,
    file_format: str | None = None,
    inf_value: float = INF_VALUE,
    overwrite_input: bool = False,
) -> Path:
    """Write the tet mesh with every quality metric as cell data.

    Parameters
    ----------
    path : str or Path
        Output file, normally ``.vtu`` or ``.vtk`` (any meshio volume format works;
        formats without named cell data keep only region ids, with a warning).
    mesh : TetMesh
    quality : dict, optional
        Per-tet metrics from :func:`tet_quality`; default computed here.
    file_format : str, optional
        meshio format; default from the extension.
    inf_value : float, default 1e6
        Written instead of inf.
    overwrite_input : bool, default False
        Allow overwriting ``mesh.source``.
    """
    q = _quality(mesh, quality)
    data = {k: _finite(v, inf_value) for k, v in q.items()}
    return write_tet_mesh(path, mesh, cell_data=data, file_format=file_format, overwrite_input=overwrite_input)


def _save_ply(path: Path, vertices, faces, face_quality, metric: str, colorize: bool) -> str:
    """Write the triangles with ``face_quality`` as MeshLab face quality and, with ``colorize``,
    the quality colours (:mod:`meshlab_smooth.quality.colors`) as face colours and no vertex
    colours, so that MeshLab shows the quality as soon as it opens the file; returns the line
    saying the colours."""
    if path.suffix.lower() != ".ply":
        raise MeshInputError(f"{path}: quality surfaces are written as .ply")
    if not path.parent.is_dir():
        raise MeshInputError(f"{path}: the folder {path.parent} does not exist")
    fa = {"scalar": np.asarray(face_quality, dtype=np.float64)}
    note = f"face quality: tet {metric}"
    if colorize:
        fa["color"] = quality_colors(fa["scalar"], metric)
        note = describe(metric, fa["scalar"])
    try:
        write_layer_ply(path, SurfaceMesh(vertices, faces, face_attributes=fa),
                        comments=[f"face quality = tet {metric}", note])
    except OSError as exc:
        raise MeshInputError(f"{path}: cannot write PLY: {exc.strerror or exc}") from None
    return note


def write_boundary_quality_ply(
    path,
    mesh: TetMesh,
    metric: str = "radius_ratio",
    quality: dict | None = None,
    *,
    inf_value: float = INF_VALUE,
    colorize: bool = True,
) -> Path:
    """Boundary surface as PLY with the adjacent tet's ``metric`` as face quality.

    Parameters
    ----------
    path : str or Path
        ``.ply`` output.
    mesh : TetMesh
    metric : str, default "radius_ratio"
        One of :data:`~meshlab_smooth.tet.quality.METRICS`.
    quality : dict, optional
        Precomputed metrics; default computed here.
    inf_value : float, default 1e6
        Written instead of inf.
    colorize : bool, default True
        Also store face colours (:mod:`meshlab_smooth.quality.colors`).
    """
    path = Path(path)
    values = _finite(_metric(mesh, metric, quality), inf_value)
    verts, faces, _ = mesh.boundary_surface()
    _save_ply(path, verts, faces, values[mesh.boundary_face_tets], metric, colorize)
    return path


def worst_tets(
    mesh: TetMesh,
    metric: str = "radius_ratio",
    quality: dict | None = None,
    *,
    count: int = 100,
    threshold: float | None = None,
) -> np.ndarray:
    """Ids of the worst tets by ``metric``, worst first.

    Parameters
    ----------
    count : int, default 100
        How many (at most) when ``threshold`` is None.
    threshold : float, optional
        Instead take every tet worse than this (e.g. radius ratio > 10).
    """
    values = _metric(mesh, metric, quality)
    key = -values if metric in HIGHER_IS_WORSE else values
    order = np.argsort(key, kind="stable")
    if threshold is not None:
        worse = values > threshold if metric in HIGHER_IS_WORSE else values < threshold
        return order[worse[order]]
    if count < 0:
        raise MeshInputError(f"count must be >= 0, got {count}")
    return order[:count]


def write_worst_tets_ply(
    path,
    mesh: TetMesh,
    metric: str = "radius_ratio",
    quality: dict | None = None,
    *,
    count: int = 100,
    threshold: float | None = None,
    shrink: float = 0.7,
    inf_value: float = INF_VALUE,
    colorize: bool = True,
) -> int:
    """The worst tets as PLY triangles, shrunk toward their centroids, with quality.

    Each selected tet becomes four separate triangles (12 unshared vertices)
    scaled by ``shrink`` about its centroid, so neighbouring slivers do not touch.

    Parameters
    ----------
    path : str or Path
        ``.ply`` output.
    mesh : TetMesh
    metric : str, default "radius_ratio"
    quality : dict, optional
        Precomputed metrics.
    count : int, default 100
        Number of worst tets (when ``threshold`` is None).
    threshold : float, optional
        Every tet worse than this instead.
    shrink : float, default 0.7
        Scale about the centroid, in (0, 1].
    inf_value : float, default 1e6
    colorize : bool, default True

    Returns
    -------
    int: number of tets written (0: nothing matched, no file written, a warning).
    """
    path = Path(path)
    if not 0.0 < shrink <= 1.0:
        raise MeshInputError(f"shrink must be in (0, 1], got {shrink}")
    values = _metric(mesh, metric, quality)
    ids = worst_tets(mesh, metric, {metric: values}, count=count, threshold=threshold)
    if len(ids) == 0:
        warnings.warn(f"{path}: no tet is worse than {metric} {threshold}; nothing written", stacklevel=2)
        return 0
    p = mesh.points[mesh.tets[ids]]  # (k, 4, 3)
    c = p.mean(axis=1, keepdims=True)
    p = c + shrink * (p - c)
    verts = p[:, LOCAL_FACES].reshape(-1, 3)  # (k*12, 3)
    faces = np.arange(len(verts)).reshape(-1, 3)
    fq = np.repeat(_finite(values[ids], inf_value), 4)
    _save_ply(path, verts, faces, fq, metric, colorize)
    return int(len(ids))

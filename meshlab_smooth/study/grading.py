"""Grading: how well smoothing keeps the input's local element size field.

The thesis ("A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and
3D", ch. 4, Tables 4.1 / 4.2) rates each method's *grading* -- whether a mesh that
is fine in some places and coarse in others stays so -- as Good / Medium / Poor
without a formula. This module measures it.

Local size of vertex i: ``h_i``, the mean length of the mesh edges incident to i
(edges of the triangles or tetrahedra, each edge once). Smoothing keeps the
vertex set (ids and count), so the fields before (``h0``) and after (``h1``)
compare vertex by vertex over the vertices that have edges in both meshes:

* ``correlation``: Pearson correlation of ``h0`` and ``h1`` (1: the size pattern
  survives; 0: it is lost). NaN when either field is constant;
* ``cv_before`` / ``cv_after``: coefficient of variation std(h) / mean(h) of each
  field (its spread);
* ``cv_ratio``: ``cv_after / cv_before`` (1: spread kept; < 1: the mesh became more
  uniform, i.e. grading was flattened; > 1: more spread);
* ``score``: ``correlation * min(cv_ratio, 1 / cv_ratio)``, in [-1, 1]; 1 means
  the size field is kept in pattern and in spread. The study labels methods
  Good / Medium / Poor by this score (:mod:`meshlab_smooth.study.labels`).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError


def element_edges(elements: np.ndarray) -> np.ndarray:
    """Unique undirected edges (k, 2), sorted rows, of triangles (m, 3) or tetrahedra (m, 4).

    Parameters
    ----------
    elements : array_like of int, shape (m, 3) or (m, 4)
        Vertex ids of the elements.
    """
    el = np.asarray(elements, dtype=np.int64)
    if el.ndim != 2 or el.shape[1] not in (3, 4):
        raise MeshInputError(f"grading: elements must have shape (m, 3) or (m, 4), got {el.shape}")
    k = el.shape[1]
    pairs = [(a, b) for a in range(k) for b in range(a + 1, k)]
    e = np.concatenate([el[:, [a, b]] for a, b in pairs]) if len(el) else np.zeros((0, 2), np.int64)
    e.sort(axis=1)
    return np.unique(e, axis=0)


def vertex_mean_edge_length(points, elements) -> np.ndarray:
    """Mean length of the edges incident to each vertex, (n,) float64; NaN for vertices without edges.

    Parameters
    ----------
    points : array_like (n, 2) or (n, 3)
        Vertex positions.
    elements : array_like of int (m, 3) or (m, 4)
        Triangles or tetrahedra.
    """
    P = np.asarray(points, dtype=np.float64)
    e = element_edges(elements)
    n = len(P)
    if len(e) and (e.min() < 0 or e.max() >= n):
        raise MeshInputError(f"grading: element vertex ids must lie in [0, {n})")
    length = np.linalg.norm(P[e[:, 1]] - P[e[:, 0]], axis=1)
    total = np.bincount(e.ravel(), weights=np.repeat(length, 2), minlength=n)
    count = np.bincount(e.ravel(), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _cv(h: np.ndarray) -> float:
    m = float(h.mean())
    return float(h.std() / m) if m > 0 else float("nan")


def grading_metrics(points_before, elements_before, points_after, elements_after) -> dict:
    """Compare the local size fields of a mesh before and after smoothing (see module docstring).

    Parameters
    ----------
    points_before, elements_before : arrays
        Input mesh (triangles or tetrahedra).
    points_after, elements_after : arrays
        Smoothed mesh; must have the same number of vertices (same ids).

    Returns
    -------
    dict
        ``correlation``, ``cv_before``, ``cv_after``, ``cv_ratio``, ``score`` (floats, NaN
        where undefined) and ``vertices`` (how many vertices were compared).
    """
    if len(points_before) != len(points_after):
        raise MeshInputError(
            f"grading: the smoothed mesh has {len(points_after)} vertices, the input {len(points_before)}; "
            "the vertex sets must match")
    h0 = vertex_mean_edge_length(points_before, elements_before)
    h1 = vertex_mean_edge_length(points_after, elements_after)
    ok = np.isfinite(h0) & np.isfinite(h1)
    h0, h1 = h0[ok], h1[ok]
    out = {"vertices": int(ok.sum())}
    if h0.size < 2:
        return out | dict.fromkeys(("correlation", "cv_before", "cv_after", "cv_ratio", "score"), float("nan"))
    s0, s1 = h0.std(), h1.std()
    corr = float(np.corrcoef(h0, h1)[0, 1]) if s0 > 0 and s1 > 0 else float("nan")
    cv0, cv1 = _cv(h0), _cv(h1)
    ratio = cv1 / cv0 if cv0 > 0 else float("nan")
    keep = min(ratio, 1.0 / ratio) if ratio > 0 else float("nan")
    out.update(correlation=corr, cv_before=cv0, cv_after=cv1, cv_ratio=float(ratio), score=float(corr * keep))
    return out

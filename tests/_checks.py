"""Checks that several test files share: empty circumballs, VTK's Verdict values, equal layers."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def assert_empty_circumballs(p, simplices, kept, in_ball, what="simplex"):
    """No kept point strictly inside the circumball of any simplex (triangles in 2D, tets in 3D).

    Candidates come from a KD-tree within the float circumradius plus a margin; the verdict is the
    exact predicate ``in_ball(a, b, c[, d], x) > 0`` (incircle or insphere)."""
    t = np.asarray(simplices)
    a = p[t[:, 0]]
    rows = np.stack([p[t[:, k]] - a for k in range(1, t.shape[1])], 1)
    rhs = 0.5 * (rows**2).sum(2)
    cen = a + np.linalg.solve(rows, rhs[..., None])[..., 0]
    rad = np.linalg.norm(a - cen, axis=1)
    cands = cKDTree(p[kept]).query_ball_point(cen, rad * (1 + 1e-6) + 1e-12)
    which = np.repeat(np.arange(len(t)), [len(c_) for c_ in cands])
    pt = kept[np.concatenate([np.asarray(c_, dtype=np.int64) for c_ in cands])]
    s = in_ball(*(p[t[which, k]] for k in range(t.shape[1])), p[pt])
    bad = np.nonzero(s > 0)[0]
    assert bad.size == 0, f"{what} {t[which[bad[0]]]} has point {pt[bad[0]]} inside its circumball"


def verdict_values(cell, points, cells, functions):
    """{name: (m,) array} of VTK ``vtkMeshQuality`` ``functions`` {name: f} on each cell."""
    out = {k: np.empty(len(cells)) for k in functions}
    for j, c in enumerate(cells):
        for i, v in enumerate(c):
            cell.GetPoints().SetPoint(i, *points[v])
            cell.GetPointIds().SetId(i, i)
        for k, f in functions.items():
            out[k][j] = f(cell)
    return out


def layer_arrays(ms):
    """(vertices, faces) of a MeshSet's current layer."""
    m = ms.current_mesh()
    return m.vertex_matrix(), m.face_matrix()


def assert_same_layer(ms_a, ms_b, atol=1e-12):
    """The current layers of two MeshSets have the same faces and (to ``atol``) vertices."""
    (v1, f1), (v2, f2) = layer_arrays(ms_a), layer_arrays(ms_b)
    np.testing.assert_array_equal(f1, f2)
    np.testing.assert_allclose(v1, v2, atol=atol)

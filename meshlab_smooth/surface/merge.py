"""Merging of coincident / nearly coincident vertices of a SurfaceMesh.

STL files store every triangle with its own corners, so a mesh read from STL
is a triangle soup until equal corners are merged; CAD exporters also leave
corners that differ by rounding noise. The reference thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 3.2.3) treats points closer
than 1e-8 as the same point; :data:`DEFAULT_MERGE_REL_TOL` applies that
tolerance relative to the bounding box diagonal.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from meshlab_smooth.surface.mesh import SurfaceMesh

#: default merge distance, as a fraction of the bounding box diagonal
DEFAULT_MERGE_REL_TOL = 1e-8


def merge_close_vertices(surface: SurfaceMesh, rel_tol: float = DEFAULT_MERGE_REL_TOL) -> SurfaceMesh:
    """New mesh where vertices closer than ``rel_tol * bbox diagonal`` are one vertex.

    Parameters
    ----------
    surface : SurfaceMesh
        Input mesh (not modified).
    rel_tol : float, default :data:`DEFAULT_MERGE_REL_TOL` (1e-8)
        Merge distance relative to the bounding box diagonal; 0 merges only
        exactly equal positions. Chains of close vertices merge transitively.

    Each merged vertex keeps the position and attributes of its lowest-index
    member; merged vertices keep their relative order. Faces that end up with
    a repeated vertex are removed together with their face attributes.
    """
    V = surface.vertices
    n = V.shape[0]
    if n == 0:
        return surface.copy()
    tol = float(rel_tol) * surface.bounding_box_diagonal
    if tol > 0:
        pairs = cKDTree(V).query_pairs(tol, output_type="ndarray")
        g = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, labels = connected_components(g, directed=False)
    else:
        _, labels = np.unique(V, axis=0, return_inverse=True)
        labels = labels.reshape(-1)
    # representative = lowest index of each cluster
    rep = np.full(labels.max() + 1, n, dtype=np.int64)
    np.minimum.at(rep, labels, np.arange(n))
    keep = np.sort(rep)
    new_id = np.empty(n, dtype=np.int64)
    new_id[keep] = np.arange(keep.size)
    remap = new_id[rep[labels]]
    F = remap[surface.faces]
    good = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    va = {k: np.asarray(a)[keep] for k, a in surface.vertex_attributes.items()}
    fa = {k: np.asarray(a)[good] for k, a in surface.face_attributes.items()}
    return SurfaceMesh(V[keep], F[good], va, fa)

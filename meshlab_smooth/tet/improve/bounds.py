"""What a frozen boundary allows: upper bounds on the reachable tet quality.

With the boundary frozen (boundary triangles unchanged, as in the tet
improvement benchmark), every boundary triangle stays a face of exactly one tet, and that tet
can be no better than the best tet on that triangle with a freely placed apex.
So the best-apex quality of the worst boundary triangles bounds the worst tet of
*any* mesh with that boundary, whatever the improvement method (a bound in the
spirit of the "sliver-free" analyses of Cheng, Dey, Edelsbrunner et al., here
for the fixed boundary faces). Also reported: the interior (domain) dihedral
angle at every boundary edge, which bounds the dihedral of any tet at that edge,
and the *caps* -- tets whose four vertices are boundary vertices and that own two
or more boundary faces, the boundary-induced slivers of a TetGen mesh made
without quality switches. Caps are fixable only by inserting an interior vertex
(nothing that moves interior vertices or flips interior faces reaches them).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.tet.improve._kernels import QUALITY_CODES, REG_DIHEDRAL, tet_quality
from meshlab_smooth.tet.mesh import LOCAL_EDGES, TetMesh
from meshlab_smooth.tet.quality import dihedral_angles
from meshlab_smooth.tet.quality import tet_quality as metrics

#: Measures :func:`best_apex_quality` can maximise (the radius ratio has no bound here).
MEASURE_CODES = {k: v for k, v in QUALITY_CODES.items() if k != "radius_ratio"}


def _triangle_angles(P: np.ndarray, F: np.ndarray) -> np.ndarray:
    a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]

    def ang(u, v):
        cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    return np.stack([ang(b - a, c - a), ang(a - b, c - b), ang(a - c, b - c)], axis=1)


def best_apex_quality(tri: np.ndarray, quality: str = "combined", starts: int = 2) -> tuple[float, np.ndarray]:
    """Best quality of a tet on triangle ``tri`` (3, 3) over its apex position.

    Parameters
    ----------
    tri : (3, 3) array
        The triangle's corners.
    quality : {"combined", "min_dihedral", "solid_angle"}, default "combined"
        Measure, normalized as in :mod:`~meshlab_smooth.tet.improve._kernels`
        (1 for the regular tet).
    starts : int, default 2
        Nelder-Mead starts (apex heights 0.4, 0.8, ... x the regular height).

    Returns
    -------
    (float, (3,) array)
        The best quality and the apex reaching it.
    """
    from scipy.optimize import minimize

    qm = MEASURE_CODES[quality]
    tri = np.asarray(tri, dtype=np.float64)
    c = tri.mean(axis=0)
    n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    area2 = np.linalg.norm(n)
    if area2 == 0.0:
        return 0.0, c
    n /= area2
    h = np.sqrt(2.0 / 3.0) * np.mean(np.linalg.norm(tri - np.roll(tri, 1, axis=0), axis=1))
    P = np.zeros((4, 3))
    P[:3] = tri

    def f(x):
        P[3] = x
        return -tet_quality(P, 0, 1, 2, 3, qm)

    best_q, best_x = 0.0, c + h * n
    for k in range(starts):
        x0 = c + (0.4 + 0.4 * k) * h * n
        r = minimize(f, x0, method="Nelder-Mead",
                     options={"xatol": 1e-7 * h, "fatol": 1e-9, "maxiter": 2000,
                              "initial_simplex": x0 + 0.3 * h * np.vstack([np.zeros(3), np.eye(3)])})
        if -r.fun > best_q:
            best_q, best_x = -r.fun, r.x
    return float(best_q), best_x


def boundary_bounds(tet: TetMesh, worst: int = 24) -> dict:
    """Upper bounds that a frozen boundary puts on the worst tet, and the caps.

    Parameters
    ----------
    tet : TetMesh
        Oriented tet mesh.
    worst : int, default 24
        Boundary triangles examined by :func:`best_apex_quality`: the ones with the
        smallest and the largest angles (worst // 2 each).

    Returns
    -------
    dict
        ``caps`` (tets with 4 boundary vertices and >= 2 boundary faces),
        ``cap_slivers`` (caps with radius ratio > 10, see
        :mod:`meshlab_smooth.tet.quality`), ``boundary_min_angle`` /
        ``boundary_max_angle`` (degrees, over the boundary triangles),
        ``min_boundary_edge_angle`` (degrees: the smallest interior dihedral of
        the domain at a boundary edge), and the best-apex bounds
        ``bound_min_dihedral`` (degrees), ``bound_min_solid_norm`` and
        ``bound_combined``: no mesh with these boundary triangles does better.
    """

    P, tets = tet.points, tet.tets
    bnd = tet.boundary_vertex_mask
    nbf = np.bincount(tet.boundary_face_tets, minlength=tet.n_tets)
    caps = bnd[tets].all(axis=1) & (nbf >= 2)
    rr = metrics(tet)["radius_ratio"]
    # interior dihedral of the domain at each boundary edge: the sum over its tets
    dih = dihedral_angles(tet)
    e = np.sort(tets[:, LOCAL_EDGES], axis=2).reshape(-1, 2)
    key = e[:, 0] * tet.n_points + e[:, 1]
    uk, inv = np.unique(key, return_inverse=True)
    esum = np.bincount(inv, weights=dih.ravel())
    be = np.sort(tet.boundary_edges, axis=1)
    edge_angle = esum[np.searchsorted(uk, be[:, 0] * tet.n_points + be[:, 1])]
    F = tet.boundary_faces
    ang = _triangle_angles(P, F)
    k = max(1, worst // 2)
    pick = np.unique(np.concatenate([np.argsort(ang.min(axis=1))[:k], np.argsort(-ang.max(axis=1))[:k]]))
    bd = bs = bc = np.inf
    for f in pick:
        tri = P[F[f]]
        bd = min(bd, best_apex_quality(tri, "min_dihedral")[0])
        bs = min(bs, best_apex_quality(tri, "solid_angle")[0])
        bc = min(bc, best_apex_quality(tri, "combined")[0])
    return {
        "caps": int(caps.sum()),
        "cap_slivers": int((caps & (rr > 10.0)).sum()),
        "boundary_min_angle": float(ang.min()),
        "boundary_max_angle": float(ang.max()),
        "min_boundary_edge_angle": float(edge_angle.min()) if len(edge_angle) else float("nan"),
        "bound_min_dihedral": float(np.degrees(bd * REG_DIHEDRAL)),
        "bound_min_solid_norm": float(bs),
        "bound_combined": float(bc),
    }

"""Shape quality of tetrahedra, vectorized over all tets.

Metrics (ideal value 1 unless an angle):

* ``min_dihedral`` / ``max_dihedral``: extreme of the six dihedral angles, degrees
  (ideal 70.5288; the thesis "A Comparative Study of Mesh Smoothing Methods with
  Flipping in 2D and 3D", Table 2.1/2.2);
* ``radius_ratio``: R / (3 r), circumradius over three times the inradius (thesis
  Table 2.1; Verdict ``tet_radius_ratio``); grows for slivers, the thesis counts
  tets with radius ratio > 10 as slivers (sec. 4.3);
* ``aspect_ratio``: Verdict ``tet_aspect_ratio``, L_max / (2 sqrt(6) r);
* ``aspect_gamma``: Verdict ``tet_aspect_gamma``, (rms edge)^3 / (6 sqrt(2) V).
  Current Verdict (VTK >= 9) divides by 6 sqrt(2) = 8.485281 so the regular tet
  scores exactly 1; the 8.479670 of old Verdict releases scores it 1.00066;
* ``scaled_jacobian``: Verdict ``tet_scaled_jacobian``, sqrt(2) * 6V divided by the
  largest product of the three edge lengths at a corner (1 regular, <= 0 flat or
  inverted);
* ``volume``: signed volume det[b - a, c - a, d - a] / 6;
* ``min_solid_angle``: smallest of the four vertex solid angles (steradians), by the
  Van Oosterom-Strackee formula tan(omega / 2) = |det[a, b, c]| / (abc + (a.b)c +
  (a.c)b + (b.c)a) evaluated with atan2 (A. Van Oosterom, J. Strackee, "The solid
  angle of a plane triangle", IEEE Trans. Biomed. Eng. 30, 1983), the quality
  criterion of "On Measuring the Quality of 3-D Triangulation";
  ``min_solid_angle_normalized`` divides it by the regular tet's solid angle
  3 arccos(1/3) - pi = 0.5513 sr, so the regular tet scores 1.

Seed 0 conjectures 0.175 pi / 3 sr as a reachable lower bound of the smallest
solid angle; :func:`quality_summary` reports the share of tets below it.

Tets that are flat (zero volume, decided exactly by ``orient3d``) get the worst
value of every metric: ratios ``inf``, ``min_dihedral`` and solid angles 0,
``max_dihedral`` 180, scaled Jacobian 0. By default inverted tets are scored as
worst too (``inverted_is_worst=True``); their scaled Jacobian and volume keep
their negative sign. No metric is ever NaN and no floating-point warning escapes.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.mesh import LOCAL_EDGES, LOCAL_FACES, TetMesh, tet_orientation

#: Solid angle at a vertex of the regular tetrahedron, 3 arccos(1/3) - pi (sr).
REGULAR_SOLID_ANGLE = 3.0 * np.arccos(1.0 / 3.0) - np.pi
#: Dihedral angle of the regular tetrahedron, arccos(1/3) (degrees).
REGULAR_DIHEDRAL = float(np.degrees(np.arccos(1.0 / 3.0)))
#: Seed 0's conjectured lower bound of the smallest solid angle, 0.175 pi / 3 (sr).
SOLID_ANGLE_BOUND = 0.175 * np.pi / 3.0
#: Radius ratio above which the thesis counts a tet as a sliver (sec. 4.3).
SLIVER_RADIUS_RATIO = 10.0

#: Per-tet scalar metrics returned by :func:`tet_quality`, in report order.
METRICS = (
    "min_dihedral",
    "max_dihedral",
    "radius_ratio",
    "aspect_ratio",
    "aspect_gamma",
    "scaled_jacobian",
    "volume",
    "min_solid_angle",
    "min_solid_angle_normalized",
)

# Edges at each corner (indices into LOCAL_EDGES), for the scaled Jacobian.
_CORNER_EDGES = np.array([[0, 1, 2], [0, 3, 4], [1, 3, 5], [2, 4, 5]])
# The other three vertices of each corner.
_CORNER_OTHERS = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def _arrays(mesh_or_points, tets=None):
    if isinstance(mesh_or_points, TetMesh):
        return mesh_or_points.points, mesh_or_points.tets
    if tets is None:
        raise MeshInputError("pass a TetMesh, or points and tets arrays")
    points = np.asarray(mesh_or_points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    if points.ndim != 2 or points.shape[1] != 3 or tets.ndim != 2 or tets.shape[1] != 4:
        raise MeshInputError(
            f"expected points (n, 3) and tets (m, 4), got {points.shape} and {tets.shape}"
        )
    if len(tets) and (tets.min() < 0 or tets.max() >= len(points)):
        raise MeshInputError(f"tet ids must lie in [0, {len(points)})")
    return points, tets


class _Geometry:
    """Quantities shared by the metrics, computed once."""

    def __init__(self, points, tets, sign=None):
        p = points[tets]  # (m, 4, 3)
        self.p = p
        self.edge_vec = p[:, LOCAL_EDGES[:, 1]] - p[:, LOCAL_EDGES[:, 0]]  # (m, 6, 3)
        self.edge_len = np.linalg.norm(self.edge_vec, axis=2)
        f = p[:, LOCAL_FACES]  # (m, 4, 3, 3)
        self.face_normal = 0.5 * np.cross(f[:, :, 1] - f[:, :, 0], f[:, :, 2] - f[:, :, 0])
        self.face_area = np.linalg.norm(self.face_normal, axis=2)  # (m, 4)
        u, v, w = (p[:, i] - p[:, 0] for i in (1, 2, 3))
        self.det = np.einsum("ij,ij->i", u, np.cross(v, w))  # 6 V
        self.sign = tet_orientation(points, tets) if sign is None else np.asarray(sign)


def _bad(g: _Geometry, inverted_is_worst: bool) -> np.ndarray:
    """Tets scored as worst: flat ones, and inverted ones if asked."""
    return g.sign <= 0 if inverted_is_worst else g.sign == 0


def dihedral_angles(mesh_or_points, tets=None) -> np.ndarray:
    """The six dihedral angles (m, 6) in degrees; column k is at edge ``LOCAL_EDGES[k]``.

    Computed from the geometry alone (an inverted tet gets the angles of its
    shape); interior angle at edge ij is pi minus the angle between the outward
    normals of the two faces through ij, via atan2 so it is accurate near 0 and 180.
    Faces of zero area give 0.
    """
    points, tets = _arrays(mesh_or_points, tets)
    return _dihedral(_Geometry(points, tets, sign=np.ones(len(tets), np.int8)))


def _dihedral(g: _Geometry) -> np.ndarray:
    # faces through edge k are those opposite the two vertices of the opposite edge 5 - k
    opp = LOCAL_EDGES[::-1]
    n1 = g.face_normal[:, opp[:, 0]]
    n2 = g.face_normal[:, opp[:, 1]]
    cross = np.linalg.norm(np.cross(n1, n2), axis=2)
    dot = np.einsum("ijk,ijk->ij", n1, n2)
    return np.degrees(np.arctan2(cross, -dot + 0.0))


def solid_angles(mesh_or_points, tets=None) -> np.ndarray:
    """The four vertex solid angles (m, 4) in steradians (Van Oosterom-Strackee).

    Column i is the angle at local vertex i. Geometric (orientation ignored); a flat
    tet gets 0 at its vertices, or 2 pi at a vertex inside the opposite triangle.
    """
    points, tets = _arrays(mesh_or_points, tets)
    return _solid(_Geometry(points, tets, sign=np.ones(len(tets), np.int8)))


def _solid(g: _Geometry) -> np.ndarray:
    p = g.p
    vec = p[:, _CORNER_OTHERS] - p[:, :, None, :]  # (m, 4, 3, 3): corner -> other three
    ln = np.linalg.norm(vec, axis=3)  # (m, 4, 3)
    a, b, c = vec[:, :, 0], vec[:, :, 1], vec[:, :, 2]
    la, lb, lc = ln[:, :, 0], ln[:, :, 1], ln[:, :, 2]
    dot = lambda x, y: np.einsum("ijk,ijk->ij", x, y)  # noqa: E731
    den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la
    num = np.abs(g.det)[:, None] * np.ones((1, 4))
    # + 0.0 turns -0.0 into +0.0 so a collapsed corner gives 0, not 2 pi
    return 2.0 * np.arctan2(num, den + 0.0)


def tet_quality(
    mesh_or_points,
    tets=None,
    *,
    metrics=None,
    inverted_is_worst: bool = True,
    orientation=None,
) -> dict[str, np.ndarray]:
    """Per-tet quality metrics.

    Parameters
    ----------
    mesh_or_points : TetMesh or array_like (n, 3)
        The mesh, or its points (then ``tets`` is required).
    tets : array_like (m, 4), optional
        Tets when points are given; default None.
    metrics : iterable of str, optional
        Subset of :data:`METRICS`; default all.
    inverted_is_worst : bool, default True
        Score inverted tets (negative exact orientation) like flat ones (worst).
        False scores them by shape, like VTK's vtkMeshQuality.
    orientation : array_like (m,) of int, optional
        Precomputed exact orientation signs; default computed with ``orient3d``.

    Returns
    -------
    dict str -> ndarray (m,) float64
    """
    points, tets = _arrays(mesh_or_points, tets)
    want = tuple(METRICS if metrics is None else metrics)
    unknown = [k for k in want if k not in METRICS]
    if unknown:
        raise MeshInputError(f"unknown tet metric(s) {unknown}; known: {', '.join(METRICS)}")
    g = _Geometry(points, tets, orientation)
    bad = _bad(g, inverted_is_worst)
    flat = g.sign == 0
    out: dict[str, np.ndarray] = {}
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        absvol = np.abs(g.det) / 6.0
        area = g.face_area.sum(axis=1)
        if {"min_dihedral", "max_dihedral"} & set(want):
            dih = _dihedral(g)
            if "min_dihedral" in want:
                out["min_dihedral"] = np.where(bad, 0.0, dih.min(axis=1))
            if "max_dihedral" in want:
                out["max_dihedral"] = np.where(bad, 180.0, dih.max(axis=1))
        if "radius_ratio" in want:
            # Circumcentre offset from vertex 0: n / (2 det) with
            # n = |u|^2 (v x w) + |v|^2 (w x u) + |w|^2 (u x v); so R = |n| / (2 |det|),
            # r = |det| / (2 area) and R / (3 r) = |n| area / (3 det^2). Unlike the
            # Cayley-Menger product, n does not cancel to 0 for flat tets whose four
            # vertices are nearly cocircular, so those slivers get a huge ratio, not 0.
            p = g.p
            u, v, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
            n = (np.einsum("ij,ij->i", u, u)[:, None] * np.cross(v, w)
                 + np.einsum("ij,ij->i", v, v)[:, None] * np.cross(w, u)
                 + np.einsum("ij,ij->i", w, w)[:, None] * np.cross(u, v))
            rr = np.linalg.norm(n, axis=1) * area / (3.0 * g.det * g.det)
            out["radius_ratio"] = _worst(rr, bad, np.inf)
        if "aspect_ratio" in want:
            ar = g.edge_len.max(axis=1) * area / (2.0 * np.sqrt(6.0) * 3.0 * absvol)
            out["aspect_ratio"] = _worst(ar, bad, np.inf)
        if "aspect_gamma" in want:
            rms = np.sqrt(np.mean(g.edge_len**2, axis=1))
            ag = rms**3 / (6.0 * np.sqrt(2.0) * absvol)
            out["aspect_gamma"] = _worst(ag, bad, np.inf)
        if "scaled_jacobian" in want:
            L2 = g.edge_len**2
            corner = np.sqrt(np.prod(L2[:, _CORNER_EDGES], axis=2).max(axis=1))
            corner = np.maximum(corner, np.abs(g.det))
            sj = np.sqrt(2.0) * g.det / corner
            sj = np.where(np.isfinite(sj) & ~flat, sj, 0.0)
            out["scaled_jacobian"] = sj
        if "volume" in want:
            # magnitude from floats, sign from the exact predicate
            mag = np.where(absvol > 0, absvol, np.finfo(np.float64).tiny)
            out["volume"] = np.where(flat, 0.0, np.sign(g.sign) * mag)
        if "min_solid_angle" in want or "min_solid_angle_normalized" in want:
            om = np.where(bad, 0.0, _solid(g).min(axis=1))
            if "min_solid_angle" in want:
                out["min_solid_angle"] = om
            if "min_solid_angle_normalized" in want:
                out["min_solid_angle_normalized"] = om / REGULAR_SOLID_ANGLE
    return {k: out[k] for k in want}


def _worst(values: np.ndarray, bad: np.ndarray, worst: float) -> np.ndarray:
    return np.where(bad | ~np.isfinite(values), worst, values)


def quality_summary(
    mesh_or_quality,
    tets=None,
    *,
    sliver_radius_ratio: float = SLIVER_RADIUS_RATIO,
    solid_angle_bound: float = SOLID_ANGLE_BOUND,
) -> dict:
    """Statistics of every metric and the counts the thesis and the solid-angle paper report.

    Parameters
    ----------
    mesh_or_quality : TetMesh, array_like points, or dict from :func:`tet_quality`
        What to summarise (points need ``tets``).
    tets : array_like (m, 4), optional
        Tets when points are given.
    sliver_radius_ratio : float, default 10.0
        Radius ratio above which a tet counts as a sliver (thesis sec. 4.3).
    solid_angle_bound : float, default 0.175 pi / 3 sr
        Seed 0's conjectured bound on the smallest solid angle.

    Returns
    -------
    dict
        ``n_tets``; for each metric ``<metric>_{min,max,mean,p1,p5,p50}``
        (percentiles take actual tet values, so inf never becomes NaN);
        ``min_dihedral_below_10``, ``min_dihedral_below_20`` (counts),
        ``slivers`` (count), ``sliver_radius_ratio``, ``solid_angle_bound_sr``,
        ``share_below_solid_angle_bound`` (fraction of tets), ``inverted`` and
        ``degenerate`` (counts).
    """
    if isinstance(mesh_or_quality, dict):
        q = mesh_or_quality
        missing = [k for k in ("min_dihedral", "radius_ratio", "min_solid_angle", "volume") if k not in q]
        if missing:
            raise MeshInputError(f"quality dict lacks {missing}")
    else:
        q = tet_quality(mesh_or_quality, tets)
    n = len(q["volume"])
    out: dict = {"n_tets": int(n)}
    for key in METRICS:
        if key not in q:
            continue
        v = np.asarray(q[key], dtype=np.float64)
        if n == 0:
            stats = dict.fromkeys(("min", "max", "mean", "p1", "p5", "p50"), float("nan"))
        else:
            with np.errstate(invalid="ignore", over="ignore"):
                p1, p5, p50 = np.percentile(v, [1, 5, 50], method="nearest")
                stats = {
                    "min": v.min(), "max": v.max(), "mean": v.mean(),
                    "p1": p1, "p5": p5, "p50": p50,
                }
        for s, val in stats.items():
            out[f"{key}_{s}"] = float(val)
    md = np.asarray(q["min_dihedral"])
    out["min_dihedral_below_10"] = int(np.count_nonzero(md < 10.0))
    out["min_dihedral_below_20"] = int(np.count_nonzero(md < 20.0))
    out["sliver_radius_ratio"] = float(sliver_radius_ratio)
    out["slivers"] = int(np.count_nonzero(np.asarray(q["radius_ratio"]) > sliver_radius_ratio))
    out["solid_angle_bound_sr"] = float(solid_angle_bound)
    below = np.count_nonzero(np.asarray(q["min_solid_angle"]) < solid_angle_bound)
    out["share_below_solid_angle_bound"] = float(below / n) if n else 0.0
    vol = np.asarray(q["volume"])
    out["inverted"] = int(np.count_nonzero(vol < 0))
    out["degenerate"] = int(np.count_nonzero(vol == 0))
    return out


#: metrics shown by :func:`format_quality_summary`, in order
_TABLE_METRICS = ("min_dihedral", "max_dihedral", "radius_ratio", "aspect_ratio",
                  "scaled_jacobian", "min_solid_angle_normalized")


def format_quality_summary(summary: dict, after: dict | None = None) -> str:
    """A compact text table of :func:`quality_summary` (or a before/after pair)."""
    rows = [(summary, "")] if after is None else [(summary, "before "), (after, "after  ")]
    lines = []
    for s, label in rows:
        lines.append(f"{label}tets {s['n_tets']}  slivers (radius ratio > {s['sliver_radius_ratio']:g}) "
                     f"{s['slivers']}  min dihedral < 10/20 deg: {s['min_dihedral_below_10']} / "
                     f"{s['min_dihedral_below_20']}  below solid-angle bound: "
                     f"{100 * s['share_below_solid_angle_bound']:.2f}%  inverted {s['inverted']}")
    lines.append(f"{'metric':28s}" + "".join(f"{c:>10s}" for c in ("min", "p1", "p50", "mean", "max")))
    for key in _TABLE_METRICS:
        for s, label in rows:
            if f"{key}_min" not in s:
                continue
            cells = "".join(f"{s[f'{key}_{c}']:10.4g}" for c in ("min", "p1", "p50", "mean", "max"))
            lines.append(f"{(label.strip() + ' ' if label else '') + key:28s}{cells}")
    return "\n".join(lines)

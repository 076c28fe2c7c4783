"""Triangle quality metrics (Verdict / VTK / ParaView definitions), vectorized.

Every metric takes vertices ``V`` (n, 3) or (n, 2) and faces ``F`` (m, 3) and
returns an (m,) float64 array. With edge lengths a, b, c, L_min / L_max the
shortest / longest edge, area A, inradius r = 2A / (a + b + c) and circumradius
R = abc / (4A):

=================  ===============================================  =====
metric             definition                                       ideal
=================  ===============================================  =====
min_angle          smallest interior angle, degrees                 60
max_angle          largest interior angle, degrees                  60
aspect_ratio       L_max / (2 sqrt(3) r)                            1
radius_ratio       R / (2 r)                                        1
edge_ratio         L_max / L_min                                    1
scaled_jacobian    min over corners of 2A / (|e1| |e2|) * 2/sqrt(3)  1
area               A                                                --
=================  ===============================================  =====

The scaled Jacobian is unsigned (surfaces in 3D have no reference normal).
A zero-area face (see :func:`meshlab_smooth.mesh.geometry.degenerate_face_mask`)
gets the worst value of every metric: min angle 0, max angle 180, every ratio
(aspect, radius and edge ratio) inf, scaled Jacobian 0, area 0; never NaN and
never a floating point warning.

References: C. Stimpson et al., "The Verdict Geometric Quality Library",
SAND2007-1751 (triangle metrics); metric table 2.1 / 2.2 of the reference
thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 2.3).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.mesh import geometry as _geo

_SQRT3 = np.sqrt(3.0)


class _Parts:
    """Shared intermediate quantities of all metrics for one (V, F)."""

    def __init__(self, vertices, faces):
        V = _geo.as_points3(vertices)
        F = np.asarray(faces)
        if F.size == 0:
            F = np.zeros((0, 3), dtype=np.int64)
        if F.ndim != 2 or F.shape[1] != 3:
            raise MeshInputError(f"triangle quality: faces must have shape (m, 3), got {F.shape}")
        F = F.astype(np.int64, copy=False)
        if F.size and (F.min() < 0 or F.max() >= V.shape[0]):
            raise MeshInputError(
                f"triangle quality: face indices must be in 0..{V.shape[0] - 1}, got {F.min()}..{F.max()}"
            )
        # at unit scale (exact, a power of two): no overflow near 1e300, no underflow near 1e-300
        self.scale = _geo.unit_scale(V)
        E = _geo.face_edge_vectors(V * self.scale if self.scale != 1.0 else V, F)  # corner i -> i+1
        self.L = np.linalg.norm(E, axis=2)  # (m, 3)
        cross = np.cross(E[:, 0], -E[:, 2])  # (p1 - p0) x (p2 - p0)
        self.twice_area = np.linalg.norm(cross, axis=1)
        self.lmax = self.L.max(axis=1) if len(F) else np.zeros(0)
        self.lmin = self.L.min(axis=1) if len(F) else np.zeros(0)
        self.perimeter = self.L.sum(axis=1)
        with np.errstate(invalid="ignore"):
            # NaN coordinates give NaN everywhere; they are not "degenerate"
            self.degenerate = self.twice_area <= _geo.DEGENERATE_REL_TOL * self.lmax * self.lmax
        self.E = E
        self.ok = ~self.degenerate

    def corner_angles(self) -> np.ndarray:
        """(m, 3) interior angle in radians at corner i, between edges i and i-1."""
        out_e = self.E  # leaves corner i
        in_e = -np.roll(self.E, 1, axis=1)  # also leaves corner i (reversed edge i-1)
        cr = np.linalg.norm(np.cross(out_e, in_e), axis=2)
        dot = np.einsum("mij,mij->mi", out_e, in_e)
        return np.arctan2(cr, dot)  # atan2 is accurate for tiny and near-180 angles

    def result(self, good_values: np.ndarray, worst: float) -> np.ndarray:
        out = np.full(self.degenerate.shape, worst, dtype=np.float64)
        out[self.ok] = good_values
        return out


def _min_angle(p: _Parts) -> np.ndarray:
    a = np.degrees(p.corner_angles()[p.ok].min(axis=1)) if p.ok.any() else np.zeros(0)
    return p.result(a, 0.0)


def _max_angle(p: _Parts) -> np.ndarray:
    a = np.degrees(p.corner_angles()[p.ok].max(axis=1)) if p.ok.any() else np.zeros(0)
    return p.result(a, 180.0)


def _aspect_ratio(p: _Parts) -> np.ndarray:
    ok = p.ok
    # L_max / (2 sqrt3 r) with r = 2A / perimeter = L_max * perimeter / (2 sqrt3 * twice_area)
    return p.result(p.lmax[ok] * p.perimeter[ok] / (2.0 * _SQRT3 * p.twice_area[ok]), np.inf)


def _radius_ratio(p: _Parts) -> np.ndarray:
    ok = p.ok
    L = p.L[ok]
    ta = p.twice_area[ok]
    R = L.prod(axis=1) / (2.0 * ta)  # abc / (4A)
    r = ta / p.perimeter[ok]  # 2A / (a + b + c)
    return p.result(R / (2.0 * r), np.inf)


def _edge_ratio(p: _Parts) -> np.ndarray:
    ok = p.ok
    return p.result(p.lmax[ok] / p.lmin[ok], np.inf)


def _scaled_jacobian(p: _Parts) -> np.ndarray:
    ok = p.ok
    L = p.L[ok]
    # corner i is between edges i and i-1; 2A / (|e_i| |e_{i-1}|) = sin(angle_i)
    prod = np.max(L * np.roll(L, 1, axis=1), axis=1)
    return p.result(p.twice_area[ok] / prod * (2.0 / _SQRT3), 0.0)


def _area(p: _Parts) -> np.ndarray:
    with np.errstate(over="ignore"):  # the area of a 1e300-sized triangle is beyond float range: inf
        return 0.5 * p.twice_area / p.scale / p.scale  # not / scale**2, which can underflow


_FUNCS = {
    "min_angle": _min_angle,
    "max_angle": _max_angle,
    "aspect_ratio": _aspect_ratio,
    "radius_ratio": _radius_ratio,
    "edge_ratio": _edge_ratio,
    "scaled_jacobian": _scaled_jacobian,
    "area": _area,
}


def _public(name: str, func):
    def metric(vertices, faces) -> np.ndarray:
        return func(_Parts(vertices, faces))

    metric.__name__ = name
    metric.__qualname__ = name
    metric.__doc__ = (
        f"Verdict triangle ``{name}`` of every face, (m,) float64 (see module docstring).\n\n"
        "Parameters\n----------\nvertices : array_like (n, 3) or (n, 2)\n    Vertex positions.\n"
        "faces : array_like of int (m, 3)\n    Triangles.\n"
    )
    return metric


min_angle = _public("min_angle", _min_angle)
max_angle = _public("max_angle", _max_angle)
aspect_ratio = _public("aspect_ratio", _aspect_ratio)
radius_ratio = _public("radius_ratio", _radius_ratio)
edge_ratio = _public("edge_ratio", _edge_ratio)
scaled_jacobian = _public("scaled_jacobian", _scaled_jacobian)
area = _public("area", _area)

#: metric name -> function(vertices, faces) -> (m,) float64
METRICS = {
    "min_angle": min_angle,
    "max_angle": max_angle,
    "aspect_ratio": aspect_ratio,
    "radius_ratio": radius_ratio,
    "edge_ratio": edge_ratio,
    "scaled_jacobian": scaled_jacobian,
    "area": area,
}

#: ideal (equilateral) value of every metric; None for area
IDEAL = {
    "min_angle": 60.0,
    "max_angle": 60.0,
    "aspect_ratio": 1.0,
    "radius_ratio": 1.0,
    "edge_ratio": 1.0,
    "scaled_jacobian": 1.0,
    "area": None,
}

#: metrics where a larger value is a better triangle
HIGHER_IS_BETTER = frozenset({"min_angle", "scaled_jacobian", "area"})


def metric_name(metric: str) -> str:
    """Normalise a metric name ('Min Angle', 'min-angle' -> 'min_angle').

    Raises :class:`FilterError` naming the valid metrics if unknown.
    """
    key = str(metric).strip().lower().replace("-", "_").replace(" ", "_")
    if key not in METRICS:
        raise FilterError(f"unknown triangle quality metric '{metric}'; valid metrics: {', '.join(METRICS)}")
    return key


def triangle_quality(vertices, faces, metric: str) -> np.ndarray:
    """Value of ``metric`` for every face, (m,) float64.

    Parameters
    ----------
    vertices : array_like (n, 3) or (n, 2)
        Vertex positions.
    faces : array_like of int (m, 3)
        Triangles.
    metric : str
        One of :data:`METRICS` (case and '-' / ' ' vs '_' do not matter).
    """
    return METRICS[metric_name(metric)](vertices, faces)


def all_triangle_metrics(vertices, faces) -> dict[str, np.ndarray]:
    """Every metric of :data:`METRICS` at once (shares the edge computations).

    Parameters
    ----------
    vertices : array_like (n, 3) or (n, 2)
        Vertex positions.
    faces : array_like of int (m, 3)
        Triangles.
    """
    p = _Parts(vertices, faces)
    return {name: f(p) for name, f in _FUNCS.items()}


def degenerate_faces(vertices, faces) -> np.ndarray:
    """Boolean (m,) mask of the zero-area faces that get the worst metric values."""
    return _Parts(vertices, faces).degenerate.copy()

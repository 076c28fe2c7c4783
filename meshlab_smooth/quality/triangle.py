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
A zero-area face (see :func:`meshlab_smooth.surface.geometry.degenerate_face_mask`)
gets the worst value of every metric: min angle 0, max angle 180, every ratio
(aspect, radius and edge ratio) inf, scaled Jacobian 0, area 0; never NaN and
never a floating point warning.

References: C. Stimpson et al., "The Verdict Geometric Quality Library",
SAND2007-1751 (triangle metrics); metric table 2.1 / 2.2 of the reference
thesis ("A comparative study of mesh smoothing methods
with flipping in 2D and 3D", sec. 2.3).
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.jit import kernel
from meshlab_smooth.surface import geometry as _geo

_SQRT3 = math.sqrt(3.0)
_DEGREES = 180.0 / math.pi
_DEG_TOL = _geo.DEGENERATE_REL_TOL
#: the row of every metric in the kernel's output
ROWS = ("min_angle", "max_angle", "aspect_ratio", "radius_ratio", "edge_ratio", "scaled_jacobian", "area")


@kernel
def _corner_angle(e0x, e0y, e0z, e1x, e1y, e1z, e2x, e2y, e2z, ta, k):  # pragma: no cover - compiled
    """The angle at corner ``k``, between edge k and the reversed edge k - 1: atan2(2A, dot), as
    |e_k x e_k-1| is twice the area at every corner (atan2: accurate for tiny and nearly flat angles)."""
    if k == 0:
        d = -(e0x * e2x + e0y * e2y + e0z * e2z)
    elif k == 1:
        d = -(e1x * e0x + e1y * e0y + e1z * e0z)
    else:
        d = -(e2x * e1x + e2y * e1y + e2z * e1z)
    return math.atan2(ta, d)


@kernel
def _metrics_nb(V, F, scale, wanted, out, degenerate):  # pragma: no cover - compiled
    """The metrics ``wanted`` (7,) bool of every face in one pass (rows of ``out`` in :data:`ROWS`
    order; rows not wanted are left as they are)."""
    angles = wanted[0] or wanted[1]
    for f in range(F.shape[0]):
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        p0x, p0y, p0z = V[a, 0] * scale, V[a, 1] * scale, V[a, 2] * scale
        p1x, p1y, p1z = V[b, 0] * scale, V[b, 1] * scale, V[b, 2] * scale
        p2x, p2y, p2z = V[c, 0] * scale, V[c, 1] * scale, V[c, 2] * scale
        # edge i goes from corner i to corner i + 1
        e0x, e0y, e0z = p1x - p0x, p1y - p0y, p1z - p0z
        e1x, e1y, e1z = p2x - p1x, p2y - p1y, p2z - p1z
        e2x, e2y, e2z = p0x - p2x, p0y - p2y, p0z - p2z
        l0 = math.sqrt(e0x * e0x + e0y * e0y + e0z * e0z)
        l1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
        l2 = math.sqrt(e2x * e2x + e2y * e2y + e2z * e2z)
        # (p1 - p0) x (p2 - p0) = e0 x (-e2)
        cx = -(e0y * e2z - e0z * e2y)
        cy = -(e0z * e2x - e0x * e2z)
        cz = -(e0x * e2y - e0y * e2x)
        ta = math.sqrt(cx * cx + cy * cy + cz * cz)
        lmax = max(l0, l1, l2)
        lmin = min(l0, l1, l2)
        per = l0 + l1 + l2
        if wanted[6]:
            out[6, f] = 0.5 * ta / scale / scale  # not / scale**2, which can underflow
        if ta <= _DEG_TOL * lmax * lmax:  # False for NaN: NaN coordinates give NaN, not "degenerate"
            degenerate[f] = True
            out[0, f] = 0.0
            out[1, f] = 180.0
            out[2, f] = np.inf
            out[3, f] = np.inf
            out[4, f] = np.inf
            out[5, f] = 0.0
            continue
        if angles:
            # the smallest angle is opposite the shortest edge, the largest opposite the longest;
            # edge i is opposite corner i + 2
            kmin = 0 if (l0 <= l1 and l0 <= l2) else (1 if l1 <= l2 else 2)
            kmax = 0 if (l0 >= l1 and l0 >= l2) else (1 if l1 >= l2 else 2)
            out[0, f] = _corner_angle(e0x, e0y, e0z, e1x, e1y, e1z, e2x, e2y, e2z, ta, (kmin + 2) % 3) * _DEGREES
            out[1, f] = _corner_angle(e0x, e0y, e0z, e1x, e1y, e1z, e2x, e2y, e2z, ta, (kmax + 2) % 3) * _DEGREES
        if wanted[2]:
            out[2, f] = lmax * per / (2.0 * _SQRT3 * ta)
        if wanted[3]:
            R = l0 * l1 * l2 / (2.0 * ta)  # abc / (4A)
            r = ta / per  # 2A / (a + b + c)
            out[3, f] = R / (2.0 * r)
        if wanted[4]:
            out[4, f] = lmax / lmin
        if wanted[5]:
            # corner i is between edges i and i - 1: 2A / (|e_i| |e_i-1|) = sin(angle_i)
            out[5, f] = ta / max(l0 * l2, l1 * l0, l2 * l1) * (2.0 / _SQRT3)


def _checked(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    V = np.ascontiguousarray(_geo.as_points3(vertices))
    F = np.asarray(faces)
    if F.size == 0:
        F = np.zeros((0, 3), dtype=np.int64)
    if F.ndim != 2 or F.shape[1] != 3:
        raise MeshInputError(f"triangle quality: faces must have shape (m, 3), got {F.shape}")
    F = np.ascontiguousarray(F, dtype=np.int64)
    if F.size and (F.min() < 0 or F.max() >= V.shape[0]):
        raise MeshInputError(
            f"triangle quality: face indices must be in 0..{V.shape[0] - 1}, got {F.min()}..{F.max()}"
        )
    return V, F


def _compute(vertices, faces, names=ROWS) -> tuple[np.ndarray, np.ndarray]:
    """The metrics ``names`` as rows of a (7, m) array (other rows undefined) and the degenerate
    mask (m,): one pass over the faces on every core, at unit scale (exact, a power of two: no
    overflow near 1e300, no underflow near 1e-300)."""
    V, F = _checked(vertices, faces)
    out = np.empty((len(ROWS), F.shape[0]))
    degenerate = np.zeros(F.shape[0], dtype=np.bool_)
    if F.shape[0]:
        wanted = np.array([name in names for name in ROWS])
        with np.errstate(over="ignore"):  # the area of a 1e300-sized triangle is beyond float range: inf
            _metrics_nb(V, F, _geo.unit_scale(V), wanted, out, degenerate)
    return out, degenerate


def _public(name: str):
    row = ROWS.index(name)

    def metric(vertices, faces) -> np.ndarray:
        return _compute(vertices, faces, (name,))[0][row]

    metric.__name__ = name
    metric.__qualname__ = name
    metric.__doc__ = (
        f"Verdict triangle ``{name}`` of every face, (m,) float64 (see module docstring).\n\n"
        "Parameters\n----------\nvertices : array_like (n, 3) or (n, 2)\n    Vertex positions.\n"
        "faces : array_like of int (m, 3)\n    Triangles.\n"
    )
    return metric


min_angle = _public("min_angle")
max_angle = _public("max_angle")
aspect_ratio = _public("aspect_ratio")
radius_ratio = _public("radius_ratio")
edge_ratio = _public("edge_ratio")
scaled_jacobian = _public("scaled_jacobian")
area = _public("area")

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
    """Every metric of :data:`METRICS` at once (one pass over the faces); ``vertices`` and
    ``faces`` as in :func:`triangle_quality`."""
    out, _ = _compute(vertices, faces)
    return {name: out[k] for k, name in enumerate(ROWS)}


def metrics_and_degenerate(vertices, faces) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """:func:`all_triangle_metrics` and :func:`degenerate_faces` from the same pass."""
    out, degenerate = _compute(vertices, faces)
    return {name: out[k] for k, name in enumerate(ROWS)}, degenerate


def degenerate_faces(vertices, faces) -> np.ndarray:
    """Boolean (m,) mask of the zero-area faces that get the worst metric values."""
    return _compute(vertices, faces, ())[1]

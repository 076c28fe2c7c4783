"""Small numba geometry helpers on 3-vectors held in rows of float64 arrays.

Shared by the flip kernels and the sequential smoothing kernels; each is a
plain scalar computation (no allocation), so numba inlines them cheaply.
"""

from __future__ import annotations

import math


from meshlab_smooth.jit import kernel


@kernel(inline="always")
def sub(P, a, b):  # pragma: no cover - compiled
    """``P[a] - P[b]`` as a tuple."""
    return P[a, 0] - P[b, 0], P[a, 1] - P[b, 1], P[a, 2] - P[b, 2]


@kernel(inline="always")
def cross(u, w):  # pragma: no cover - compiled
    return u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]


@kernel(inline="always")
def dot(u, w):  # pragma: no cover - compiled
    return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]


@kernel(inline="always")
def norm(u):  # pragma: no cover - compiled
    return math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])


@kernel
def unit(u):  # pragma: no cover - compiled
    """``u / |u|`` and ``|u|`` (zero vector for zero length)."""
    n = norm(u)
    if n == 0.0:
        return (0.0, 0.0, 0.0), 0.0
    return (u[0] / n, u[1] / n, u[2] / n), n


@kernel
def angle_between(u, w):  # pragma: no cover - compiled
    """Unsigned angle (radians) between vectors ``u`` and ``w`` (atan2: accurate near 0 and pi)."""
    return math.atan2(norm(cross(u, w)), dot(u, w))


@kernel
def corner_angle(P, v, a, b):  # pragma: no cover - compiled
    """Angle at ``P[v]`` of triangle ``(v, a, b)``."""
    return angle_between(sub(P, a, v), sub(P, b, v))


@kernel
def tri_cross(P, a, b, c):  # pragma: no cover - compiled
    """``(P[b] - P[a]) x (P[c] - P[a])`` (twice the area times the unit normal)."""
    return cross(sub(P, b, a), sub(P, c, a))



@kernel
def tri_max_edge_sq(P, a, b, c):  # pragma: no cover - compiled
    u = sub(P, b, a)
    w = sub(P, c, b)
    s = sub(P, a, c)
    return max(dot(u, u), dot(w, w), dot(s, s))


@kernel(inline="always")
def segment_toward_line(u, v, w):  # pragma: no cover - compiled
    """``(t, ok)``: the parameter in [0, 1] of the point of segment ``r + t u`` nearest the line ``q + s v``
    (``w = r - q``); ``ok`` False (t = 0.5) when they are parallel."""
    uu, uv, vv = dot(u, u), dot(u, v), dot(v, v)
    uw, vw = dot(u, w), dot(v, w)
    den = uu * vv - uv * uv
    if den <= 0.0:
        return 0.5, False
    return min(1.0, max(0.0, (uv * vw - vv * uw) / den)), True

"""Orientation sign of tetrahedra, ``orient3d(a, b, c, d)``.

The exact predicate ``meshlab_smooth.predicates.orient3d`` is used when it exists.
Until then this module supplies a stand-in with the same signature and the same
sign convention: +1 when ``det[b - a, c - a, d - a] > 0`` (positive volume),
-1 when negative, 0 when the four points are exactly coplanar.

The stand-in follows Shewchuk's adaptive scheme (J. R. Shewchuk, "Adaptive
Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates",
Discrete Comput. Geom. 18, 1997): the float determinant is trusted when its
magnitude exceeds the static error bound ``(7 + 56 eps) eps * permanent``;
the few rows below the bound are decided exactly with ``fractions.Fraction``
(every float is a rational, so the result is the exact sign).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

_EPS = 2.0**-53
# Shewchuk's o3derrboundA: bound on the rounding error of the float determinant
# relative to its permanent (the same expression with absolute values).
_O3D_ERRBOUND = (7.0 + 56.0 * _EPS) * _EPS


def _exact_sign(a, b, c, d) -> int:
    """Exact sign of det[b - a, c - a, d - a] for one tetrahedron (float triples)."""
    fa = [Fraction(float(x)) for x in a]
    u = [Fraction(float(x)) - y for x, y in zip(b, fa)]
    v = [Fraction(float(x)) - y for x, y in zip(c, fa)]
    w = [Fraction(float(x)) - y for x, y in zip(d, fa)]
    det = (
        u[0] * (v[1] * w[2] - v[2] * w[1])
        + u[1] * (v[2] * w[0] - v[0] * w[2])
        + u[2] * (v[0] * w[1] - v[1] * w[0])
    )
    return (det > 0) - (det < 0)


def orient3d_fallback(a, b, c, d) -> np.ndarray:
    """Sign of the volume of tetrahedra (a, b, c, d), exact.

    Parameters
    ----------
    a, b, c, d : array_like, shape (3,) or (n, 3)
        Vertex coordinates (float64); broadcast against each other.

    Returns
    -------
    numpy.ndarray of int8, shape () or (n,)
        +1 if det[b - a, c - a, d - a] > 0, -1 if < 0, 0 if exactly coplanar.
    """
    a, b, c, d = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (a, b, c, d)))
    scalar = a.ndim == 1
    a, b, c, d = (np.atleast_2d(x) for x in (a, b, c, d))
    u, v, w = b - a, c - a, d - a
    t0 = v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1]
    t1 = v[:, 2] * w[:, 0] - v[:, 0] * w[:, 2]
    t2 = v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]
    det = u[:, 0] * t0 + u[:, 1] * t1 + u[:, 2] * t2
    perm = (
        np.abs(u[:, 0]) * (np.abs(v[:, 1] * w[:, 2]) + np.abs(v[:, 2] * w[:, 1]))
        + np.abs(u[:, 1]) * (np.abs(v[:, 2] * w[:, 0]) + np.abs(v[:, 0] * w[:, 2]))
        + np.abs(u[:, 2]) * (np.abs(v[:, 0] * w[:, 1]) + np.abs(v[:, 1] * w[:, 0]))
    )
    sign = np.sign(det).astype(np.int8)
    # ``<=`` so that an underflowed (0 == 0) case also goes to the exact path.
    unsure = ~(np.abs(det) > _O3D_ERRBOUND * perm)
    for i in np.flatnonzero(unsure):
        sign[i] = _exact_sign(a[i], b[i], c[i], d[i])
    return sign[0] if scalar else sign


def _pick():
    try:  # the exact predicate package, once it is written
        from meshlab_smooth.predicates import orient3d as exact  # type: ignore[attr-defined]
    except ImportError:
        return orient3d_fallback
    return exact


orient3d = _pick()

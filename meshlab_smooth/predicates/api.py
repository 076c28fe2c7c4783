"""Vectorized robust predicates over numpy arrays of points.

Every function takes point arguments as arrays whose last axis holds the
coordinates (2 for the planar predicates, 3 for the spatial ones); the leading
axes broadcast against each other like numpy. The result is an ``int8`` array of
the broadcast leading shape with values -1, 0, +1, or a Python ``int`` when every
argument is a single point. Signs are exact for every finite float64 input (see
:mod:`meshlab_smooth.predicates.kernels` for the method and the conventions);
NaN or infinite coordinates raise :class:`meshlab_smooth.errors.GeometryError`.

Reference: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
Fast Robust Geometric Predicates", Discrete Comput. Geom. 18:305-363 (1997).
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from ..errors import GeometryError
from .kernels import incircle_nb, incircle_sos_nb, insphere_sos_xyz, insphere_xyz, orient2d_nb, orient3d_xyz


@kernel
def _orient2d_loop(a, b, c, out):
    for i in range(out.shape[0]):
        out[i] = orient2d_nb(a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1])


@kernel
def _incircle_loop(a, b, c, d, out):
    for i in range(out.shape[0]):
        out[i] = incircle_nb(a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1], d[i, 0], d[i, 1])


@kernel
def _orient3d_loop(a, b, c, d, out):
    for i in range(out.shape[0]):
        out[i] = orient3d_xyz(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2],
            c[i, 0], c[i, 1], c[i, 2], d[i, 0], d[i, 1], d[i, 2],
        )


@kernel
def _insphere_loop(a, b, c, d, e, out):
    for i in range(out.shape[0]):
        out[i] = insphere_xyz(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2], c[i, 0], c[i, 1], c[i, 2],
            d[i, 0], d[i, 1], d[i, 2], e[i, 0], e[i, 1], e[i, 2],
        )


@kernel
def _incircle_sos_loop(a, b, c, d, r, out):
    for i in range(out.shape[0]):
        out[i] = incircle_sos_nb(
            a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1], d[i, 0], d[i, 1],
            r[i, 0], r[i, 1], r[i, 2], r[i, 3],
        )


@kernel
def _insphere_sos_loop(a, b, c, d, e, r, out):
    for i in range(out.shape[0]):
        out[i] = insphere_sos_xyz(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2], c[i, 0], c[i, 1], c[i, 2],
            d[i, 0], d[i, 1], d[i, 2], e[i, 0], e[i, 1], e[i, 2],
            r[i, 0], r[i, 1], r[i, 2], r[i, 3], r[i, 4],
        )


_NAMES = "abcde"


def _prepare(args, dim, func):
    """Broadcast point arguments to (n, dim) float64 arrays; validate."""
    arrays = []
    for k, x in enumerate(args):
        try:
            arr = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"{func}: argument {_NAMES[k]} is not numeric: {exc}") from None
        if arr.ndim == 0 or arr.shape[-1] != dim:
            raise GeometryError(
                f"{func}: argument {_NAMES[k]} must have {dim} coordinates on its last axis, "
                f"got shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise GeometryError(f"{func}: argument {_NAMES[k]} contains NaN or infinite coordinates")
        arrays.append(arr)
    single = all(a.ndim == 1 for a in arrays)
    try:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise GeometryError(f"{func}: point arrays do not broadcast: {shapes}") from None
    flat = [np.broadcast_to(a, lead + (dim,)).reshape(-1, dim) for a in arrays]
    return flat, lead, single


def _prepare_priorities(pri, nargs, lead, func):
    if len(pri) != nargs:
        raise GeometryError(f"{func}: expected {nargs} priority arguments, got {len(pri)}")
    cols = []
    for p in pri:
        arr = np.asarray(p)
        if not np.issubdtype(arr.dtype, np.integer):
            raise GeometryError(f"{func}: priorities must be integers, got dtype {arr.dtype}")
        try:
            cols.append(np.broadcast_to(arr.astype(np.int64), lead).reshape(-1))
        except ValueError:
            raise GeometryError(f"{func}: priorities do not broadcast to shape {lead}") from None
    return np.stack(cols, axis=1)


def _finish(out, lead, single):
    if single:
        return int(out[0])
    return out.reshape(lead)


def orient2d(a, b, c):
    """Orientation of planar triangles (a, b, c).

    Parameters
    ----------
    a, b, c : array_like, shape (..., 2)
        Points; leading axes broadcast.

    Returns
    -------
    numpy.ndarray of int8 (or int for single points)
        +1 counterclockwise, -1 clockwise, 0 collinear (exact).
    """
    (a, b, c), lead, single = _prepare((a, b, c), 2, "orient2d")
    out = np.empty(a.shape[0], dtype=np.int8)
    _orient2d_loop(a, b, c, out)
    return _finish(out, lead, single)


def incircle(a, b, c, d):
    """In-circle test: +1 if d is strictly inside the circumcircle of the
    counterclockwise triangle (a, b, c), -1 outside, 0 cocircular; the sign is
    reversed when (a, b, c) is clockwise (Shewchuk's convention). Points have
    shape (..., 2) and broadcast."""
    (a, b, c, d), lead, single = _prepare((a, b, c, d), 2, "incircle")
    out = np.empty(a.shape[0], dtype=np.int8)
    _incircle_loop(a, b, c, d, out)
    return _finish(out, lead, single)


def orient3d(a, b, c, d):
    """Orientation of tetrahedra: +1 iff det[b-a, c-a, d-a] > 0 (positive signed
    volume), -1 negative, 0 coplanar. Points have shape (..., 3) and broadcast.

    Note: this is the NEGATIVE of Shewchuk's orient3d (his is positive when d is
    below the plane of counterclockwise a, b, c).
    """
    (a, b, c, d), lead, single = _prepare((a, b, c, d), 3, "orient3d")
    out = np.empty(a.shape[0], dtype=np.int8)
    _orient3d_loop(a, b, c, d, out)
    return _finish(out, lead, single)


def insphere(a, b, c, d, e):
    """In-sphere test: for (a, b, c, d) with orient3d = +1, +1 if e is strictly
    inside their circumsphere, -1 outside, 0 cospherical; reversed when
    (a, b, c, d) is negatively oriented. Points have shape (..., 3)."""
    (a, b, c, d, e), lead, single = _prepare((a, b, c, d, e), 3, "insphere")
    out = np.empty(a.shape[0], dtype=np.int8)
    _insphere_loop(a, b, c, d, e, out)
    return _finish(out, lead, single)


def incircle_sos(a, b, c, d, priorities):
    """In-circle test with symbolic perturbation: like :func:`incircle` but a
    cocircular tie is broken consistently by the integer ``priorities``
    ``(pa, pb, pc, pd)`` (e.g. point indices or lexicographic ranks; each
    broadcasts to the points' leading shape; larger = perturbed more). Never 0
    for non-collinear a, b, c and d distinct from them. See
    :mod:`meshlab_smooth.predicates.kernels` (Devillers & Teillaud 2011)."""
    (a, b, c, d), lead, single = _prepare((a, b, c, d), 2, "incircle_sos")
    r = _prepare_priorities(priorities, 4, lead, "incircle_sos")
    out = np.empty(a.shape[0], dtype=np.int8)
    _incircle_sos_loop(a, b, c, d, r, out)
    return _finish(out, lead, single)


def insphere_sos(a, b, c, d, e, priorities):
    """In-sphere test with symbolic perturbation by integer ``priorities``
    ``(pa, pb, pc, pd, pe)``; never 0 for non-flat (a, b, c, d) and e distinct
    from them. Same conventions as :func:`insphere`."""
    (a, b, c, d, e), lead, single = _prepare((a, b, c, d, e), 3, "insphere_sos")
    r = _prepare_priorities(priorities, 5, lead, "insphere_sos")
    out = np.empty(a.shape[0], dtype=np.int8)
    _insphere_sos_loop(a, b, c, d, e, r, out)
    return _finish(out, lead, single)

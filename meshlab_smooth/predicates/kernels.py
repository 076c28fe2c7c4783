"""Robust geometric predicates as numba kernels (exact sign for every float64 input).

Each predicate first evaluates its determinant in floating point and compares
it with Shewchuk's static error bound (``ccwerrboundA``, ``iccerrboundA``,
``o3derrboundA``, ``isperrboundA``, inflated by 2**-40 to cover the absolute
error that gradual underflow could add). When the bound cannot certify the sign
the determinant is evaluated *exactly* with floating-point expansion arithmetic
(:mod:`meshlab_smooth.predicates.expansion`) after an exact power-of-two
rescaling of the input; only inputs whose nonzero coordinates differ in
magnitude by more than about 2**158 (insphere; 2**210, 2**300 and 2**480 for
incircle, orient3d and orient2d), where even expansions could underflow, fall
back to Python rationals through ``numba.objmode``.

Reference: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
Fast Robust Geometric Predicates", Discrete Comput. Geom. 18:305-363 (1997).
The exact stage here is a two-stage variant of his adaptive scheme (filter,
then exact), written independently from the paper; when every coordinate
difference is exact and a small integer multiple of a common power of two
(grids), the exact determinant is computed in int64 instead.

Conventions (all return the int -1, 0 or +1)
--------------------------------------------
``orient2d_nb(ax, ay, bx, by, cx, cy)``
    +1 if a, b, c are counterclockwise, -1 clockwise, 0 collinear
    (sign of det[[ax-cx, ay-cy], [bx-cx, by-cy]], as Shewchuk's orient2d).
``incircle_nb(ax, ay, bx, by, cx, cy, dx, dy)``
    for counterclockwise a, b, c: +1 if d is strictly inside their
    circumcircle, -1 outside, 0 cocircular; the sign flips for clockwise a, b, c
    (as Shewchuk's incircle).
``orient3d_nb(a, b, c, d)``
    +1 iff det[b-a, c-a, d-a] > 0, i.e. the tetrahedron (a, b, c, d) has
    positive signed volume (d lies on the side of plane abc towards which
    (b-a) x (c-a) points). **This is the negative of Shewchuk's orient3d.**
``insphere_nb(a, b, c, d, e)``
    for (a, b, c, d) with orient3d_nb = +1: +1 if e is strictly inside their
    circumsphere, -1 outside, 0 cospherical; the sign flips when (a, b, c, d)
    is negatively oriented. (The negative of Shewchuk's insphere.)

The 2D kernels take *scalars*. The 3D kernels ``orient3d_nb`` / ``insphere_nb`` take 1-D float64
arrays of length 3; ``orient3d_xyz`` / ``insphere_xyz`` take scalars.

Symbolic perturbation
---------------------
``incircle_sos_nb`` and ``insphere_sos_xyz`` never return
0 for non-degenerate simplices: each point i is lifted to
``|p_i|^2 + eps**(N - r_i)`` for an infinitesimal eps, where ``r_i`` is an integer
*priority* given by the caller (distinct per point; a larger priority is a
larger perturbation). A tie is then decided by the cofactors of the lifted
determinant in decreasing priority order, which reduces to orient2d/orient3d
calls (Devillers & Teillaud, "Perturbations for Delaunay and weighted Delaunay
3D triangulations", Comput. Geom. 44(3), 2011, as in CGAL's Delaunay
triangulations, here extended to examine every cofactor so that flat simplices
are handled too). The result equals the sign of the perturbed determinant, so
it is alternating in its arguments like the exact one. The Delaunay code uses
the lexicographic rank of each point as its priority, so the triangulation of a
degenerate point set does not depend on the insertion order. If the query point
has the top priority and the simplex is positively oriented, the answer is -1
(outside): it was lifted above the sphere.

Non-finite input
----------------
The floating-point filter rejects NaN/inf (comparisons fail), and the exact
stage then raises :class:`meshlab_smooth.errors.GeometryError`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from meshlab_smooth.jit import kernel

from ..errors import GeometryError
from . import _rational
from .expansion import exp_add, exp_from_diff, exp_mul, exp_sign, two_diff
from .expansion import sign as _sgn

_EPS = 2.0**-53
# Shewchuk's static bounds, times (1 + 2**-40): the slack covers gradual-underflow
# errors, which are below 2**-760 whenever the filter is allowed to answer (see
# _FILTER_MIN / _FILTER_MAXDIFF).
_SLACK = 1.0 + 2.0**-40
CCWERRBOUND_A = (3.0 + 16.0 * _EPS) * _EPS * _SLACK
ICCERRBOUND_A = (10.0 + 96.0 * _EPS) * _EPS * _SLACK
O3DERRBOUND_A = (7.0 + 56.0 * _EPS) * _EPS * _SLACK
ISPERRBOUND_A = (16.0 + 224.0 * _EPS) * _EPS * _SLACK
# The filter answers only if the error bound is at least 2**-700 and no
# coordinate difference exceeds 2**100 in magnitude: then no product overflows
# and underflowed products perturb the result by less than the slack above.
_FILTER_MIN = 2.0**-700
_FILTER_MAXDIFF = 2.0**100
# After rescaling the largest |coordinate| into [0.5, 1), expansion arithmetic is
# exact if every nonzero coordinate is at least this large (degree-d
# polynomials need the lowest bit of every coordinate to be >= 2**(-1074/d)).
_MINSCALED = (0.0, 0.0, 2.0**-480, 2.0**-300, 2.0**-210, 2.0**-158)

KIND_ORIENT2D = 0
KIND_INCIRCLE = 1
KIND_ORIENT3D = 2
KIND_INSPHERE = 3
# Per kind: polynomial degree, dimension, number of points, reference point,
# lifted. Read from an array so numba does not specialise the exact stage for
# each literal kind (which would compile it four times).
_SPEC = np.array([[2, 2, 3, 2, 0], [4, 2, 4, 3, 1], [3, 3, 4, 0, 0], [5, 3, 5, 4, 1]], dtype=np.int64)
_KINDS = np.arange(4, dtype=np.int64)


@kernel
def _rescale(coords, degree):
    """Scale ``coords`` in place by a power of two so that max |c| is in [0.5, 1).

    Returns 0 when the scaled copy is exact and expansion arithmetic of the given
    polynomial degree cannot underflow, 1 when the Python-rational fallback is
    needed, 2 when every coordinate is zero. Raises GeometryError on NaN/inf.
    """
    big = 0.0
    for i in range(coords.shape[0]):
        v = coords[i]
        if not np.isfinite(v):
            raise GeometryError("predicate input contains NaN or infinite coordinates")
        a = abs(v)
        if a > big:
            big = a
    if big == 0.0:
        return 2
    _, ex = math.frexp(big)
    lim = _MINSCALED[degree]
    status = 0
    for i in range(coords.shape[0]):
        v = coords[i]
        if v != 0.0:
            s = math.ldexp(v, -ex)
            # Exactness of the scaling itself and the dynamic-range condition.
            if abs(s) < lim or math.ldexp(s, ex) != v:
                status = 1
            coords[i] = s
    return status


@kernel
def _fallback(kind, coords):
    with numba.objmode(r="int64"):
        r = _rational.exact_sign(kind, coords)
    return r


# ---------------------------------------------------------------------------
# exact stages (expansion arithmetic on rescaled input)
# ---------------------------------------------------------------------------


_MAXLEN = 96  # longest compressed entry expansion (a lifted coordinate) kept
# Laplace expansion of a 4x4 determinant by the 2x2 minors of rows (0, 1) and
# their complements in rows (2, 3): column pairs, complementary pairs, signs.
_PAIRS = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], dtype=np.int64)
_COMPL = np.array([[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]], dtype=np.int64)
_PSIGN = np.array([1, -1, 1, 1, -1, 1], dtype=np.int64)


@kernel
def _minor2(ent, lens, r0, r1, c0, c1):
    """Exact 2x2 minor of rows r0, r1 and columns c0, c1."""
    a = exp_mul(ent[r0, c0, : lens[r0, c0]], ent[r1, c1, : lens[r1, c1]])
    b = exp_mul(ent[r0, c1, : lens[r0, c1]], ent[r1, c0, : lens[r1, c0]])
    return exp_add(a, -b)


@kernel
def _exact_core(co, dim, npts, ref, lifted):
    """Exact sign of det M, where the rows of M are p_k - p_ref for every point
    k != ref (in order) of the flat coordinate array ``co`` (npts points of
    dimension dim), with an extra last column |p_k - p_ref|^2 if ``lifted``.

    Entries are expansions (coordinate differences are exact two-term
    expansions, lifts exact sums of squares); the determinant is a Laplace
    expansion over 2x2 minors, written with loops to keep the code small.
    """
    n = npts - 1
    ent = np.zeros((n, n, _MAXLEN))
    lens = np.zeros((n, n), dtype=np.int64)
    r = 0
    for k in range(npts):
        if k == ref:
            continue
        lift = np.zeros(1)
        for c in range(dim):
            e = exp_from_diff(co[k * dim + c], co[ref * dim + c])
            ent[r, c, : e.shape[0]] = e
            lens[r, c] = e.shape[0]
            if lifted:
                lift = exp_add(lift, exp_mul(e, e))
        if lifted:
            ent[r, dim, : lift.shape[0]] = lift
            lens[r, dim] = lift.shape[0]
        r += 1
    if n == 2:
        # np.int64 rows / columns: literals would compile one specialization per call site
        return exp_sign(_minor2(ent, lens, np.int64(0), np.int64(1), np.int64(0), np.int64(1)))
    acc = np.zeros(1)
    if n == 3:
        for j in range(3):
            c0 = 1 if j == 0 else 0
            c1 = 1 if j == 2 else 2
            term = exp_mul(ent[0, j, : lens[0, j]], _minor2(ent, lens, np.int64(1), np.int64(2), c0, c1))
            acc = exp_add(acc, -term if j == 1 else term)
        return exp_sign(acc)
    for q in range(6):
        top = _minor2(ent, lens, np.int64(0), np.int64(1), _PAIRS[q, 0], _PAIRS[q, 1])
        bot = _minor2(ent, lens, np.int64(2), np.int64(3), _COMPL[q, 0], _COMPL[q, 1])
        term = exp_mul(top, bot)
        acc = exp_add(acc, -term if _PSIGN[q] < 0 else term)
    return exp_sign(acc)


# Largest |integer coordinate difference| for which the determinant of each kind
# is exact in int64 (orient2d 2 M^2, incircle 24 M^4, orient3d 6 M^3, insphere
# 72 M^5 below 2**63).
_INT_LIMIT = np.array([2.0**30, 2.0**14, 2.0**20, 2.0**11])


@kernel
def _low_bit(d):
    """Exponent of the lowest set bit of the nonzero double d."""
    m, e = math.frexp(d)
    mi = np.int64(abs(m) * 9007199254740992.0)  # m * 2**53, exact
    tz = 0
    while (mi & 1) == 0:
        mi >>= 1
        tz += 1
    return e - 53 + tz


@kernel
def _int_det_sign(co, dim, npts, ref, lifted, limit):
    """Sign of the determinant of :func:`_exact_core` in int64 arithmetic when
    every coordinate difference is exact and, after division by their common
    lowest power of two, an integer of magnitude <= ``limit`` (grids and other
    small-integer input). Returns 2 when that does not hold."""
    n = npts - 1
    diffs = np.empty(n * dim)
    r = 0
    low = 10000
    for k in range(npts):
        if k == ref:
            continue
        for c in range(dim):
            d, tail = two_diff(co[k * dim + c], co[ref * dim + c])
            if tail != 0.0:
                return 2  # the difference is not a double
            diffs[r * dim + c] = d
            if d != 0.0:
                lb = _low_bit(d)
                if lb < low:
                    low = lb
        r += 1
    m = np.zeros((4, 4), dtype=np.int64)
    for r in range(n):
        lift = np.int64(0)
        for c in range(dim):
            v = math.ldexp(diffs[r * dim + c], -low) if low < 10000 else 0.0
            if abs(v) > limit:
                return 2
            iv = np.int64(v)
            m[r, c] = iv
            lift += iv * iv
        if lifted:
            m[r, dim] = lift
    if n == 2:
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    elif n == 3:
        det = (
            m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
            - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
            + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0])
        )
    else:
        det = np.int64(0)
        for q in range(6):
            a0 = _PAIRS[q, 0]
            a1 = _PAIRS[q, 1]
            b0 = _COMPL[q, 0]
            b1 = _COMPL[q, 1]
            top = m[0, a0] * m[1, a1] - m[0, a1] * m[1, a0]
            bot = m[2, b0] * m[3, b1] - m[2, b1] * m[3, b0]
            det += _PSIGN[q] * top * bot
    return _sgn(det)  # a nonzero int64 keeps its sign as a float


@kernel
def _exact(kind, co):
    """Exact sign of predicate ``kind`` for the flat coordinates ``co``."""
    keep = co.copy()
    st = _rescale(co, _SPEC[kind, 0])
    if st == 2:
        return 0
    if st == 1:
        return _fallback(kind, keep)
    # orient2d: rows a-c, b-c; incircle: Shewchuk's determinant (rows p-d, lifted);
    # orient3d: det[b-a, c-a, d-a]; insphere: minus Shewchuk's determinant.
    s = _int_det_sign(co, _SPEC[kind, 1], _SPEC[kind, 2], _SPEC[kind, 3], _SPEC[kind, 4] != 0, _INT_LIMIT[kind])
    if s == 2:
        s = _exact_core(co, _SPEC[kind, 1], _SPEC[kind, 2], _SPEC[kind, 3], _SPEC[kind, 4] != 0)
    return -s if kind == KIND_INSPHERE else s


@kernel
def orient2d_exact(ax, ay, bx, by, cx, cy):
    """Exact orient2d (no filter); see module docstring for the convention."""
    return _exact(_KINDS[0], np.array([ax, ay, bx, by, cx, cy]))


@kernel
def incircle_exact(ax, ay, bx, by, cx, cy, dx, dy):
    """Exact incircle (no filter)."""
    return _exact(_KINDS[1], np.array([ax, ay, bx, by, cx, cy, dx, dy]))


@kernel
def orient3d_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """Exact orient3d (no filter), package convention (+1 = positive volume)."""
    return _exact(_KINDS[2], np.array([ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz]))


@kernel
def insphere_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """Exact insphere (no filter), package convention."""
    return _exact(_KINDS[3], np.array([ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez]))


# ---------------------------------------------------------------------------
# filtered predicates (the ones to call)
# ---------------------------------------------------------------------------


#: what a filter returns when floating point cannot certify the sign
UNSURE = 2


@kernel
def orient2d_filter(ax, ay, bx, by, cx, cy):
    """The floating-point stage of :func:`orient2d_nb`: the sign, or :data:`UNSURE`."""
    acx = ax - cx
    bcx = bx - cx
    acy = ay - cy
    bcy = by - cy
    detleft = acx * bcy
    detright = acy * bcx
    det = detleft - detright
    errbound = CCWERRBOUND_A * (abs(detleft) + abs(detright))
    m = max(max(abs(acx), abs(bcx)), max(abs(acy), abs(bcy)))
    if abs(det) > errbound and errbound >= _FILTER_MIN and m <= _FILTER_MAXDIFF:
        return _sgn(det)
    return UNSURE


@kernel
def orient2d_nb(ax, ay, bx, by, cx, cy):
    """+1 if (a, b, c) counterclockwise, -1 clockwise, 0 collinear. Scalars."""
    r = orient2d_filter(ax, ay, bx, by, cx, cy)
    return r if r != UNSURE else orient2d_exact(ax, ay, bx, by, cx, cy)


@kernel
def incircle_filter(ax, ay, bx, by, cx, cy, dx, dy):
    """The floating-point stage of :func:`incircle_nb`: the sign, or :data:`UNSURE`."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    alift = adx * adx + ady * ady
    cdxady = cdx * ady
    adxcdy = adx * cdy
    blift = bdx * bdx + bdy * bdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    clift = cdx * cdx + cdy * cdy
    det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady)
    permanent = (
        (abs(bdxcdy) + abs(cdxbdy)) * alift
        + (abs(cdxady) + abs(adxcdy)) * blift
        + (abs(adxbdy) + abs(bdxady)) * clift
    )
    errbound = ICCERRBOUND_A * permanent
    m = max(max(max(abs(adx), abs(bdx)), max(abs(cdx), abs(ady))), max(abs(bdy), abs(cdy)))
    if abs(det) > errbound and errbound >= _FILTER_MIN and m <= _FILTER_MAXDIFF:
        return _sgn(det)
    return UNSURE


@kernel
def incircle_nb(ax, ay, bx, by, cx, cy, dx, dy):
    """+1 if d inside the circle through counterclockwise a, b, c; -1 outside;
    0 cocircular (sign flips for clockwise a, b, c). Scalars."""
    r = incircle_filter(ax, ay, bx, by, cx, cy, dx, dy)
    return r if r != UNSURE else incircle_exact(ax, ay, bx, by, cx, cy, dx, dy)


# The same predicates for kernels where the exact stage is rarely reached (the surface
# flips: planar meshes only): it runs through Python, so that it is compiled on first use
# instead of with every kernel that calls it (about 12 s of a cold start).
def _orient2d_exact_py(ax, ay, bx, by, cx, cy):
    return int(orient2d_exact(ax, ay, bx, by, cx, cy))


def _incircle_exact_py(ax, ay, bx, by, cx, cy, dx, dy):
    return int(incircle_exact(ax, ay, bx, by, cx, cy, dx, dy))


@kernel
def orient2d_lazy_nb(ax, ay, bx, by, cx, cy):
    """:func:`orient2d_nb` with its exact stage compiled on first use."""
    r = orient2d_filter(ax, ay, bx, by, cx, cy)
    if r != UNSURE:
        return r
    with numba.objmode(r="int64"):
        r = _orient2d_exact_py(ax, ay, bx, by, cx, cy)
    return r


@kernel
def incircle_lazy_nb(ax, ay, bx, by, cx, cy, dx, dy):
    """:func:`incircle_nb` with its exact stage compiled on first use."""
    r = incircle_filter(ax, ay, bx, by, cx, cy, dx, dy)
    if r != UNSURE:
        return r
    with numba.objmode(r="int64"):
        r = _incircle_exact_py(ax, ay, bx, by, cx, cy, dx, dy)
    return r


@kernel
def orient3d_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """+1 iff det[b-a, c-a, d-a] > 0 (positive volume), -1 negative, 0 coplanar.
    Scalars. NOTE: the negative of Shewchuk's orient3d."""
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    adz = az - dz
    bdz = bz - dz
    cdz = cz - dz
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    cdxady = cdx * ady
    adxcdy = adx * cdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady)
    permanent = (
        (abs(bdxcdy) + abs(cdxbdy)) * abs(adz)
        + (abs(cdxady) + abs(adxcdy)) * abs(bdz)
        + (abs(adxbdy) + abs(bdxady)) * abs(cdz)
    )
    errbound = O3DERRBOUND_A * permanent
    m = max(
        max(max(abs(adx), abs(bdx)), max(abs(cdx), abs(ady))),
        max(max(abs(bdy), abs(cdy)), max(abs(adz), max(abs(bdz), abs(cdz)))),
    )
    if abs(det) > errbound and errbound >= _FILTER_MIN and m <= _FILTER_MAXDIFF:
        return -_sgn(det)
    return orient3d_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)


@kernel
def insphere_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """For positively oriented (a, b, c, d): +1 if e strictly inside the
    circumsphere, -1 outside, 0 cospherical. Scalars."""
    aex = ax - ex
    bex = bx - ex
    cex = cx - ex
    dex = dx - ex
    aey = ay - ey
    bey = by - ey
    cey = cy - ey
    dey = dy - ey
    aez = az - ez
    bez = bz - ez
    cez = cz - ez
    dez = dz - ez
    aexbey = aex * bey
    bexaey = bex * aey
    ab = aexbey - bexaey
    bexcey = bex * cey
    cexbey = cex * bey
    bc = bexcey - cexbey
    cexdey = cex * dey
    dexcey = dex * cey
    cd = cexdey - dexcey
    dexaey = dex * aey
    aexdey = aex * dey
    da = dexaey - aexdey
    aexcey = aex * cey
    cexaey = cex * aey
    ac = aexcey - cexaey
    bexdey = bex * dey
    dexbey = dex * bey
    bd = bexdey - dexbey
    abc = aez * bc - bez * ac + cez * ab
    bcd = bez * cd - cez * bd + dez * bc
    cda = cez * da + dez * ac + aez * cd
    dab = dez * ab + aez * bd + bez * da
    alift = aex * aex + aey * aey + aez * aez
    blift = bex * bex + bey * bey + bez * bez
    clift = cex * cex + cey * cey + cez * cez
    dlift = dex * dex + dey * dey + dez * dez
    det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd)
    aezp = abs(aez)
    bezp = abs(bez)
    cezp = abs(cez)
    dezp = abs(dez)
    aexbeyp = abs(aexbey)
    bexaeyp = abs(bexaey)
    bexceyp = abs(bexcey)
    cexbeyp = abs(cexbey)
    cexdeyp = abs(cexdey)
    dexceyp = abs(dexcey)
    dexaeyp = abs(dexaey)
    aexdeyp = abs(aexdey)
    aexceyp = abs(aexcey)
    cexaeyp = abs(cexaey)
    bexdeyp = abs(bexdey)
    dexbeyp = abs(dexbey)
    permanent = (
        ((cexdeyp + dexceyp) * bezp + (dexbeyp + bexdeyp) * cezp + (bexceyp + cexbeyp) * dezp) * alift
        + ((dexaeyp + aexdeyp) * cezp + (aexceyp + cexaeyp) * dezp + (cexdeyp + dexceyp) * aezp) * blift
        + ((aexbeyp + bexaeyp) * dezp + (bexdeyp + dexbeyp) * aezp + (dexaeyp + aexdeyp) * bezp) * clift
        + ((bexceyp + cexbeyp) * aezp + (cexaeyp + aexceyp) * bezp + (aexbeyp + bexaeyp) * cezp) * dlift
    )
    errbound = ISPERRBOUND_A * permanent
    m = max(
        max(max(abs(aex), abs(bex)), max(abs(cex), abs(dex))),
        max(max(max(abs(aey), abs(bey)), max(abs(cey), abs(dey))), max(max(aezp, bezp), max(cezp, dezp))),
    )
    if abs(det) > errbound and errbound >= _FILTER_MIN and m <= _FILTER_MAXDIFF:
        return -_sgn(det)
    return insphere_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez)




@kernel
def orient3d_nb(a, b, c, d):
    """orient3d on length-3 float64 arrays: +1 iff det[b-a, c-a, d-a] > 0."""
    return orient3d_xyz(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2])


@kernel
def insphere_nb(a, b, c, d, e):
    """insphere on length-3 float64 arrays (see module docstring)."""
    return insphere_xyz(
        a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2], e[0], e[1], e[2]
    )


# ---------------------------------------------------------------------------
# symbolic perturbation
# ---------------------------------------------------------------------------


@kernel
def _top_priority(r, done):
    """Index of the largest priority in the tuple ``r`` among the points whose
    bit in the mask ``done`` is not set (the first such index on ties)."""
    k = -1
    best = 0
    for i in range(len(r)):
        if not (done >> i) & 1 and (k == -1 or r[i] > best):
            k = i
            best = r[i]
    return k


@kernel
def incircle_sos_nb(ax, ay, bx, by, cx, cy, dx, dy, ra, rb, rc, rd):
    """incircle_nb with ties broken by symbolic perturbation of the lifting.

    ``ra..rd`` are distinct integer priorities (larger = perturbed more). The
    answer is the sign of the first nonzero lift cofactor in decreasing priority
    order: for d it is -orient2d(a, b, c), for a, b or c it is orient2d with
    that point replaced by d. Never returns 0 unless a, b, c, d are collinear
    or d coincides with one of them.
    """
    s = incircle_nb(ax, ay, bx, by, cx, cy, dx, dy)
    if s != 0:
        return s
    r = (np.int64(ra), np.int64(rb), np.int64(rc), np.int64(rd))
    done = 0  # bit mask of points already examined
    for _ in range(4):
        k = _top_priority(r, done)
        done |= 1 << k
        if k == 3:
            o = -orient2d_nb(ax, ay, bx, by, cx, cy)
        elif k == 2:
            o = orient2d_nb(ax, ay, bx, by, dx, dy)
        elif k == 1:
            o = orient2d_nb(ax, ay, dx, dy, cx, cy)
        else:
            o = orient2d_nb(dx, dy, bx, by, cx, cy)
        if o != 0:
            return o
    return 0


@kernel
def insphere_sos_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez, ra, rb, rc, rd, re):
    """insphere_xyz with ties broken by symbolic perturbation of the lifting
    (priorities ``ra..re``, larger = perturbed more): the sign of the first
    nonzero lift cofactor in decreasing priority order (for e:
    -orient3d(a, b, c, d); for a vertex: orient3d with it replaced by e). Never
    returns 0 unless all five points are coplanar or e is a vertex."""
    s = insphere_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez)
    if s != 0:
        return s
    r = (np.int64(ra), np.int64(rb), np.int64(rc), np.int64(rd), np.int64(re))
    done = 0
    for _ in range(5):
        k = _top_priority(r, done)
        done |= 1 << k
        if k == 4:
            o = -orient3d_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)
        elif k == 3:
            o = orient3d_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, ex, ey, ez)
        elif k == 2:
            o = orient3d_xyz(ax, ay, az, bx, by, bz, ex, ey, ez, dx, dy, dz)
        elif k == 1:
            o = orient3d_xyz(ax, ay, az, ex, ey, ez, cx, cy, cz, dx, dy, dz)
        else:
            o = orient3d_xyz(ex, ey, ez, bx, by, bz, cx, cy, cz, dx, dy, dz)
        if o != 0:
            return o
    return 0

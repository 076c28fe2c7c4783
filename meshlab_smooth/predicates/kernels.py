"""Robust geometric predicates as numba kernels (exact sign for every float64 input).

Each predicate first evaluates its determinant in floating point and compares
it with Shewchuk's static error bound (``ccwerrboundA``, ``iccerrboundA``,
``o3derrboundA``, ``isperrboundA``, inflated by 2**-40 to cover the absolute
error that gradual underflow could add). When the bound cannot certify the sign
the determinant is evaluated *exactly* with floating-point expansion arithmetic
(:mod:`meshlab_smooth.predicates.expansion`) after an exact power-of-two
rescaling of the input; only inputs whose coordinates span more than ~2**160
binary orders of magnitude (where even expansions would underflow) fall back
to Python rationals through ``numba.objmode``.

Reference: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
Fast Robust Geometric Predicates", Discrete Comput. Geom. 18:305-363 (1997).
The exact stage here is a two-stage variant of his adaptive scheme (filter,
then exact), written independently from the paper.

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

The 2D kernels take *scalars*; ``orient2d_pt`` / ``incircle_pt`` take length-2
arrays. The 3D kernels ``orient3d_nb`` / ``insphere_nb`` take 1-D float64
arrays of length 3; ``orient3d_xyz`` / ``insphere_xyz`` take scalars.

Symbolic perturbation
---------------------
``incircle_sos_nb`` and ``insphere_sos_nb`` / ``insphere_sos_xyz`` never return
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

from ..errors import GeometryError
from . import _rational
from .expansion import exp_add, exp_from_diff, exp_mul, exp_sign, exp_sub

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


@numba.njit(cache=True, inline="always")
def _sgn(x):
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    return 0


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def _fallback(kind, coords):
    with numba.objmode(r="int64"):
        r = _rational.exact_sign(kind, coords)
    return r


# ---------------------------------------------------------------------------
# exact stages (expansion arithmetic on rescaled input)
# ---------------------------------------------------------------------------


@numba.njit(cache=True)
def orient2d_exact(ax, ay, bx, by, cx, cy):
    """Exact orient2d (no filter); see module docstring for the convention."""
    co = np.array([ax, ay, bx, by, cx, cy])
    keep = co.copy()
    st = _rescale(co, 2)
    if st == 2:
        return 0
    if st == 1:
        return _fallback(KIND_ORIENT2D, keep)
    acx = exp_from_diff(co[0], co[4])
    acy = exp_from_diff(co[1], co[5])
    bcx = exp_from_diff(co[2], co[4])
    bcy = exp_from_diff(co[3], co[5])
    return exp_sign(exp_sub(exp_mul(acx, bcy), exp_mul(acy, bcx)))


@numba.njit(cache=True)
def incircle_exact(ax, ay, bx, by, cx, cy, dx, dy):
    """Exact incircle (no filter)."""
    co = np.array([ax, ay, bx, by, cx, cy, dx, dy])
    keep = co.copy()
    st = _rescale(co, 4)
    if st == 2:
        return 0
    if st == 1:
        return _fallback(KIND_INCIRCLE, keep)
    adx = exp_from_diff(co[0], co[6])
    ady = exp_from_diff(co[1], co[7])
    bdx = exp_from_diff(co[2], co[6])
    bdy = exp_from_diff(co[3], co[7])
    cdx = exp_from_diff(co[4], co[6])
    cdy = exp_from_diff(co[5], co[7])
    alift = exp_add(exp_mul(adx, adx), exp_mul(ady, ady))
    blift = exp_add(exp_mul(bdx, bdx), exp_mul(bdy, bdy))
    clift = exp_add(exp_mul(cdx, cdx), exp_mul(cdy, cdy))
    bc = exp_sub(exp_mul(bdx, cdy), exp_mul(cdx, bdy))
    ca = exp_sub(exp_mul(cdx, ady), exp_mul(adx, cdy))
    ab = exp_sub(exp_mul(adx, bdy), exp_mul(bdx, ady))
    det = exp_add(exp_add(exp_mul(alift, bc), exp_mul(blift, ca)), exp_mul(clift, ab))
    return exp_sign(det)


@numba.njit(cache=True)
def orient3d_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """Exact orient3d (no filter), package convention (+1 = positive volume)."""
    co = np.array([ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz])
    keep = co.copy()
    st = _rescale(co, 3)
    if st == 2:
        return 0
    if st == 1:
        return _fallback(KIND_ORIENT3D, keep)
    adx = exp_from_diff(co[0], co[9])
    ady = exp_from_diff(co[1], co[10])
    adz = exp_from_diff(co[2], co[11])
    bdx = exp_from_diff(co[3], co[9])
    bdy = exp_from_diff(co[4], co[10])
    bdz = exp_from_diff(co[5], co[11])
    cdx = exp_from_diff(co[6], co[9])
    cdy = exp_from_diff(co[7], co[10])
    cdz = exp_from_diff(co[8], co[11])
    bc = exp_sub(exp_mul(bdx, cdy), exp_mul(cdx, bdy))
    ca = exp_sub(exp_mul(cdx, ady), exp_mul(adx, cdy))
    ab = exp_sub(exp_mul(adx, bdy), exp_mul(bdx, ady))
    det = exp_add(exp_add(exp_mul(adz, bc), exp_mul(bdz, ca)), exp_mul(cdz, ab))
    # det is Shewchuk's orient3d = det[a-d, b-d, c-d] = -det[b-a, c-a, d-a].
    return -exp_sign(det)


@numba.njit(cache=True)
def insphere_exact_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """Exact insphere (no filter), package convention."""
    co = np.array([ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez])
    keep = co.copy()
    st = _rescale(co, 5)
    if st == 2:
        return 0
    if st == 1:
        return _fallback(KIND_INSPHERE, keep)
    aex = exp_from_diff(co[0], co[12])
    aey = exp_from_diff(co[1], co[13])
    aez = exp_from_diff(co[2], co[14])
    bex = exp_from_diff(co[3], co[12])
    bey = exp_from_diff(co[4], co[13])
    bez = exp_from_diff(co[5], co[14])
    cex = exp_from_diff(co[6], co[12])
    cey = exp_from_diff(co[7], co[13])
    cez = exp_from_diff(co[8], co[14])
    dex = exp_from_diff(co[9], co[12])
    dey = exp_from_diff(co[10], co[13])
    dez = exp_from_diff(co[11], co[14])
    ab = exp_sub(exp_mul(aex, bey), exp_mul(bex, aey))
    bc = exp_sub(exp_mul(bex, cey), exp_mul(cex, bey))
    cd = exp_sub(exp_mul(cex, dey), exp_mul(dex, cey))
    da = exp_sub(exp_mul(dex, aey), exp_mul(aex, dey))
    ac = exp_sub(exp_mul(aex, cey), exp_mul(cex, aey))
    bd = exp_sub(exp_mul(bex, dey), exp_mul(dex, bey))
    abc = exp_add(exp_sub(exp_mul(aez, bc), exp_mul(bez, ac)), exp_mul(cez, ab))
    bcd = exp_add(exp_sub(exp_mul(bez, cd), exp_mul(cez, bd)), exp_mul(dez, bc))
    cda = exp_add(exp_add(exp_mul(cez, da), exp_mul(dez, ac)), exp_mul(aez, cd))
    dab = exp_add(exp_add(exp_mul(dez, ab), exp_mul(aez, bd)), exp_mul(bez, da))
    alift = exp_add(exp_add(exp_mul(aex, aex), exp_mul(aey, aey)), exp_mul(aez, aez))
    blift = exp_add(exp_add(exp_mul(bex, bex), exp_mul(bey, bey)), exp_mul(bez, bez))
    clift = exp_add(exp_add(exp_mul(cex, cex), exp_mul(cey, cey)), exp_mul(cez, cez))
    dlift = exp_add(exp_add(exp_mul(dex, dex), exp_mul(dey, dey)), exp_mul(dez, dez))
    left = exp_sub(exp_mul(dlift, abc), exp_mul(clift, dab))
    right = exp_sub(exp_mul(blift, cda), exp_mul(alift, bcd))
    # Shewchuk's insphere; the package convention is its negative.
    return -exp_sign(exp_add(left, right))


# ---------------------------------------------------------------------------
# filtered predicates (the ones to call)
# ---------------------------------------------------------------------------


@numba.njit(cache=True)
def orient2d_nb(ax, ay, bx, by, cx, cy):
    """+1 if (a, b, c) counterclockwise, -1 clockwise, 0 collinear. Scalars."""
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
    return orient2d_exact(ax, ay, bx, by, cx, cy)


@numba.njit(cache=True)
def incircle_nb(ax, ay, bx, by, cx, cy, dx, dy):
    """+1 if d inside the circle through counterclockwise a, b, c; -1 outside;
    0 cocircular (sign flips for clockwise a, b, c). Scalars."""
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
    return incircle_exact(ax, ay, bx, by, cx, cy, dx, dy)


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def orient2d_pt(a, b, c):
    """orient2d_nb on length-2 arrays."""
    return orient2d_nb(a[0], a[1], b[0], b[1], c[0], c[1])


@numba.njit(cache=True)
def incircle_pt(a, b, c, d):
    """incircle_nb on length-2 arrays."""
    return incircle_nb(a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1])


@numba.njit(cache=True)
def orient3d_nb(a, b, c, d):
    """orient3d on length-3 float64 arrays: +1 iff det[b-a, c-a, d-a] > 0."""
    return orient3d_xyz(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2])


@numba.njit(cache=True)
def insphere_nb(a, b, c, d, e):
    """insphere on length-3 float64 arrays (see module docstring)."""
    return insphere_xyz(
        a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2], e[0], e[1], e[2]
    )


@numba.njit(cache=True)
def orient3d_exact(a, b, c, d):
    """Exact-stage orient3d on length-3 arrays (skips the filter; for testing)."""
    return orient3d_exact_xyz(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2])


@numba.njit(cache=True)
def insphere_exact(a, b, c, d, e):
    """Exact-stage insphere on length-3 arrays (skips the filter; for testing)."""
    return insphere_exact_xyz(
        a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2], e[0], e[1], e[2]
    )


# ---------------------------------------------------------------------------
# symbolic perturbation
# ---------------------------------------------------------------------------


@numba.njit(cache=True)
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
        k = -1
        best = 0
        for i in range(4):
            if not (done >> i) & 1 and (k == -1 or r[i] > best):
                k = i
                best = r[i]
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


@numba.njit(cache=True)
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
        k = -1
        best = 0
        for i in range(5):
            if not (done >> i) & 1 and (k == -1 or r[i] > best):
                k = i
                best = r[i]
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


@numba.njit(cache=True)
def insphere_sos_nb(a, b, c, d, e, ra, rb, rc, rd, re):
    """insphere_sos_xyz on length-3 arrays."""
    return insphere_sos_xyz(
        a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2], e[0], e[1], e[2],
        ra, rb, rc, rd, re,
    )

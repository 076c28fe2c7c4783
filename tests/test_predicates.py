"""Robust predicates against exact rational arithmetic (fractions.Fraction)."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from meshlab_smooth.errors import GeometryError
from meshlab_smooth.predicates import (
    incircle,
    incircle_sos,
    insphere,
    insphere_sos,
    orient2d,
    orient3d,
)
from meshlab_smooth.predicates import expansion as ex
from meshlab_smooth.predicates import kernels as K

# ---------------------------------------------------------------------------
# independent exact references (written here, not imported from the package)
# ---------------------------------------------------------------------------


def _sign(x):
    return (x > 0) - (x < 0)


def _det(m):
    """Exact determinant of a small square matrix of Fractions (Laplace)."""
    n = len(m)
    if n == 1:
        return m[0][0]
    if n == 2:
        return m[0][0] * m[1][1] - m[0][1] * m[1][0]
    total = Fraction(0)
    for j in range(n):
        if m[0][j] == 0:
            continue
        minor = [row[:j] + row[j + 1 :] for row in m[1:]]
        total += (-1) ** j * m[0][j] * _det(minor)
    return total


def _fr(p):
    return [Fraction(float(x)) for x in p]


def ref_orient2d(a, b, c):
    a, b, c = _fr(a), _fr(b), _fr(c)
    return _sign(_det([[b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]]))


def ref_incircle(a, b, c, d):
    rows = [_fr(p) for p in (a, b, c, d)]
    m = [[p[0], p[1], p[0] ** 2 + p[1] ** 2, Fraction(1)] for p in rows]
    # det[[x, y, x^2+y^2, 1]] is positive when d is inside a ccw circle abc.
    return _sign(_det(m))


def ref_orient3d(a, b, c, d):
    a, b, c, d = (_fr(p) for p in (a, b, c, d))
    return _sign(_det([[q[k] - a[k] for k in range(3)] for q in (b, c, d)]))


def ref_insphere(a, b, c, d, e):
    rows = [_fr(p) for p in (a, b, c, d, e)]
    m = [[p[0], p[1], p[2], p[0] ** 2 + p[1] ** 2 + p[2] ** 2, Fraction(1)] for p in rows]
    # det[[x, y, z, |p|^2, 1]] is negative when e is inside a positive tetrahedron
    # (checked on the unit tetrahedron in test_reference_conventions).
    return -_sign(_det(m))


def _check_all(func, ref, arrays):
    got = np.atleast_1d(func(*arrays))
    n = arrays[0].shape[0]
    want = np.array([ref(*(arr[i] for arr in arrays)) for i in range(n)])
    bad = np.nonzero(got != want)[0]
    assert bad.size == 0, f"{bad.size} mismatches, first at {bad[0]}: got {got[bad[0]]} want {want[bad[0]]}"
    return want


def test_reference_conventions():
    a, b, c, d = [0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0], [0.0, 0, 1]
    assert ref_orient3d(a, b, c, d) == 1 == orient3d(a, b, c, d)
    assert ref_insphere(a, b, c, d, [0.2, 0.2, 0.2]) == 1 == insphere(a, b, c, d, [0.2, 0.2, 0.2])
    assert ref_insphere(a, b, c, d, [3.0, 3, 3]) == -1 == insphere(a, b, c, d, [3.0, 3, 3])
    # swapping two vertices flips the orientation and the insphere sign
    assert orient3d(b, a, c, d) == -1
    assert insphere(b, a, c, d, [0.2, 0.2, 0.2]) == -1
    assert orient2d([0, 0], [1, 0], [0, 1]) == 1 == ref_orient2d([0, 0], [1, 0], [0, 1])
    assert incircle([1, 0], [0, 1], [-1, 0], [0, 0]) == 1 == ref_incircle([1, 0], [0, 1], [-1, 0], [0, 0])
    assert incircle([1, 0], [-1, 0], [0, 1], [0, 0]) == -1  # clockwise triangle flips the sign
    # Shewchuk's orient3d is the negative of ours: d above ccw abc is +1 here.
    assert orient3d([0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, -1]) == -1


# ---------------------------------------------------------------------------
# random and near-degenerate inputs
# ---------------------------------------------------------------------------

RNG = np.random.default_rng(20240611)


def _nudge(x, rng, max_ulps=3):
    """Move every entry of x by up to max_ulps ulps (np.nextafter)."""
    x = x.copy()
    steps = rng.integers(-max_ulps, max_ulps + 1, size=x.shape)
    for _ in range(max_ulps):
        up = steps > 0
        dn = steps < 0
        x[up] = np.nextafter(x[up], np.inf)
        x[dn] = np.nextafter(x[dn], -np.inf)
        steps = steps - np.sign(steps)
    return x


def test_random_general_position():
    n = 400
    p = [RNG.standard_normal((n, 3)) for _ in range(5)]
    _check_all(orient2d, ref_orient2d, [q[:, :2] for q in p[:3]])
    _check_all(incircle, ref_incircle, [q[:, :2] for q in p[:4]])
    _check_all(orient3d, ref_orient3d, p[:4])
    _check_all(insphere, ref_insphere, p)


def test_near_collinear_and_coplanar():
    n = 300
    a = RNG.uniform(-1, 1, (n, 3))
    b = RNG.uniform(-1, 1, (n, 3))
    t = RNG.uniform(-2, 3, (n, 1))
    c = _nudge(a + t * (b - a), RNG)  # on the line ab up to rounding and ulps
    want = _check_all(orient2d, ref_orient2d, [a[:, :2], b[:, :2], c[:, :2]])
    assert np.count_nonzero(want == 0) < n and len(set(want)) >= 2
    # exactly collinear: integers
    ai = RNG.integers(-1000, 1000, (n, 2)).astype(float)
    bi = RNG.integers(-1000, 1000, (n, 2)).astype(float)
    ki = RNG.integers(-5, 6, (n, 1)).astype(float)
    assert np.all(orient2d(ai, bi, ai + ki * (bi - ai)) == 0)
    # near-coplanar
    s = RNG.uniform(-2, 3, (n, 1))
    cc = RNG.uniform(-1, 1, (n, 3))
    d = _nudge(a + t * (b - a) + s * (cc - a), RNG)
    want = _check_all(orient3d, ref_orient3d, [a, b, cc, d])
    assert len(set(want)) >= 2
    ci = RNG.integers(-1000, 1000, (n, 3)).astype(float)
    a3 = RNG.integers(-1000, 1000, (n, 3)).astype(float)
    b3 = RNG.integers(-1000, 1000, (n, 3)).astype(float)
    d3 = a3 + ki * (b3 - a3) + RNG.integers(-5, 6, (n, 1)) * (ci - a3)
    assert np.all(orient3d(a3, b3, ci, d3) == 0)


def _circle_points(n, rng, center, radius):
    ang = rng.uniform(0, 2 * np.pi, n)
    return center + radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def test_near_cocircular():
    n = 300
    center = RNG.uniform(-5, 5, (n, 2))
    radius = RNG.uniform(0.1, 10, (n, 1))
    pts = [_circle_points(n, RNG, center, radius) for _ in range(3)]
    pts = [_nudge(p, RNG) for p in pts]
    d = _nudge(_circle_points(n, RNG, center, radius), RNG)
    pts[1], pts[2] = pts[2], pts[1]
    want = _check_all(incircle, ref_incircle, pts + [d])
    assert len(set(want)) >= 2


def _pythagorean_circle():
    """Integer points on x^2 + y^2 = 65^2 (exactly cocircular)."""
    r = 65
    return np.array([(x, y) for x in range(-r, r + 1) for y in range(-r, r + 1) if x * x + y * y == r * r], float)


def _integer_sphere(r2=50):
    rr = int(math.isqrt(r2))
    return np.array(
        [(x, y, z) for x in range(-rr, rr + 1) for y in range(-rr, rr + 1) for z in range(-rr, rr + 1)
         if x * x + y * y + z * z == r2],
        float,
    )


def test_exactly_cocircular_and_cospherical_are_zero():
    c = _pythagorean_circle()
    assert len(c) >= 12
    idx = RNG.integers(0, len(c), (200, 4))
    idx = idx[np.array([len(set(r)) == 4 for r in idx])]
    shift = np.array([0.375, -1.25])
    res = incircle(*(c[idx[:, k]] + shift for k in range(4)))
    flat = orient2d(*(c[idx[:, k]] for k in range(3)))
    assert np.all(res[flat != 0] == 0)
    s = _integer_sphere()
    assert len(s) >= 20
    idx = RNG.integers(0, len(s), (300, 5))
    idx = idx[np.array([len(set(r)) == 5 for r in idx])]
    shift3 = np.array([0.5, 0.25, -0.75])
    res = insphere(*(s[idx[:, k]] + shift3 for k in range(5)))
    flat = orient3d(*(s[idx[:, k]] for k in range(4)))
    assert np.all(res[flat != 0] == 0)
    # one ulp off the sphere/circle: matches the exact answer
    e = _nudge(s[idx[:, 4]] + shift3, RNG, 1)
    args = [s[idx[:, k]] + shift3 for k in range(4)] + [e]
    _check_all(insphere, ref_insphere, [a[flat != 0] for a in args])
    d = c[RNG.integers(0, len(c), 200)] * (1 + 2.0**-52 * RNG.choice([-1, 1], (200, 1)))
    args = [c[RNG.integers(0, len(c), 200)] for _ in range(3)] + [d]
    fl = orient2d(*args[:3])
    _check_all(incircle, ref_incircle, [a[fl != 0] for a in args])


def test_near_cospherical():
    n = 250
    center = RNG.uniform(-3, 3, (n, 3))
    radius = RNG.uniform(0.5, 4, (n, 1))

    def sph():
        v = RNG.standard_normal((n, 3))
        return center + radius * v / np.linalg.norm(v, axis=1, keepdims=True)

    pts = [_nudge(sph(), RNG) for _ in range(5)]
    want = _check_all(insphere, ref_insphere, pts)
    assert len(set(want)) >= 2


def test_kettner_near_collinear_grid():
    """Kettner et al., 'Classroom examples of robustness problems in geometric
    computations' (2008): orient2d(p, q, r) for p on a 256x256 grid of spacing
    2**-53 around (0.5, 0.5) against the line q=(12,12), r=(24,24)."""
    u = 2.0**-53
    i, j = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    p = np.stack([0.5 + i.ravel() * u, 0.5 + j.ravel() * u], axis=1)
    q = np.array([12.0, 12.0])
    r = np.array([24.0, 24.0])
    got = orient2d(p, q, r)
    # exact reference: sign of (qx-px)(ry-py) - (qy-py)(rx-px) with rationals
    px = [Fraction(float(x)) for x in p[:, 0]]
    py = [Fraction(float(y)) for y in p[:, 1]]
    want = np.array([_sign((12 - x) * (24 - y) - (12 - y) * (24 - x)) for x, y in zip(px, py)])
    assert np.array_equal(got, want)
    # the naive float evaluation gets it wrong somewhere (the point of the example)
    naive = np.sign((p[:, 0] - r[0]) * (q[1] - r[1]) - (p[:, 1] - r[1]) * (q[0] - r[0]))
    assert np.count_nonzero(naive != want) > 0
    assert set(np.unique(want)) == {-1, 0, 1}


@pytest.mark.parametrize("scale_exp", [-1070, -1000, -600, -300, 300, 600, 1000, 1020])
def test_huge_and_tiny_magnitudes(scale_exp):
    n = 60
    rng = np.random.default_rng(scale_exp + 2000)
    base = rng.uniform(-1, 1, (5, n, 3))
    base[3] = _nudge(base[0] + 0.3 * (base[1] - base[0]) + 0.5 * (base[2] - base[0]), rng)
    s = 2.0**scale_exp
    if scale_exp < -1000:
        # near the subnormal range: keep only a few bits so scaling stays exact
        base = np.round(base * 8) / 8
    pts = [b * s for b in base]
    assert all(np.all(np.isfinite(p)) for p in pts)
    _check_all(orient2d, ref_orient2d, [p[:, :2] for p in pts[:3]])
    _check_all(incircle, ref_incircle, [p[:, :2] for p in pts[:4]])
    _check_all(orient3d, ref_orient3d, pts[:4])
    _check_all(insphere, ref_insphere, pts)


def test_mixed_magnitudes():
    """Coordinates spanning ~2**600 in one call (exercises the rational fallback)."""
    n = 40
    rng = np.random.default_rng(7)
    pts = rng.uniform(-1, 1, (5, n, 3))
    mags = 2.0 ** rng.integers(-300, 300, (5, n, 3))
    pts = pts * mags
    pts[3, : n // 2] = pts[0, : n // 2]  # some degenerate cases
    pts[4, n // 2 :] = _nudge(pts[4, n // 2 :] * 0 + pts[1, n // 2 :], rng)
    _check_all(orient2d, ref_orient2d, [p[:, :2] for p in pts[:3]])
    _check_all(incircle, ref_incircle, [p[:, :2] for p in pts[:4]])
    _check_all(orient3d, ref_orient3d, pts[:4])
    _check_all(insphere, ref_insphere, pts)
    # tiny differences on top of huge coordinates
    big = np.array([1e300, -3e299, 7e299])
    a = big + np.array([0.0, 0.0, 0.0])
    b = np.nextafter(big, np.inf)
    c = np.nextafter(b, np.inf)
    d = np.array([1e300, -3e299, 7e299 * (1 + 2.0**-50)])
    assert orient3d(a, b, c, d) == ref_orient3d(a, b, c, d)


def test_exact_stage_directly():
    """The expansion stage alone (filter skipped) against rationals."""
    rng = np.random.default_rng(99)
    for _ in range(150):
        p = rng.standard_normal((5, 3)) * 2.0 ** rng.integers(-40, 40)
        if rng.random() < 0.5:
            p[4] = _nudge(p[0] + 0.25 * (p[1] - p[0]) + 0.5 * (p[2] - p[0]), rng)
        assert K.orient3d_exact_xyz(*p[[0, 1, 2, 4]].ravel()) == ref_orient3d(p[0], p[1], p[2], p[4])
        assert K.insphere_exact_xyz(*p.ravel()) == ref_insphere(*p)
        assert K.orient2d_exact(*p[:3, :2].ravel()) == ref_orient2d(*p[:3, :2])
        assert K.incircle_exact(*p[:4, :2].ravel()) == ref_incircle(*p[:4, :2])


def test_expansion_arithmetic_is_exact():
    rng = np.random.default_rng(5)

    def val(e):
        return sum(Fraction(float(x)) for x in e)

    for _ in range(300):
        a, b, c, d = rng.standard_normal(4) * 2.0 ** rng.integers(-60, 60, 4)
        e = ex.exp_from_diff(a, b)
        f = ex.exp_from_diff(c, d)
        assert val(e) == Fraction(a) - Fraction(b)
        prod = ex.exp_mul(e, f)
        assert val(prod) == val(e) * val(f)
        s = ex.exp_add(prod, ex.exp_mul(f, f))
        assert val(s) == val(prod) + val(f) * val(f)
        assert ex.exp_sign(s) == _sign(val(s))
        # components sorted by increasing magnitude, nonoverlapping
        mags = np.abs(s[s != 0])
        assert np.all(np.diff(mags) > 0)
        x, y = ex.two_product(a, c)
        assert Fraction(x) + Fraction(y) == Fraction(a) * Fraction(c)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_raise(bad):
    p2 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.3, 0.3]]
    p3 = [[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0], [0.0, 0, 1], [0.2, 0.2, 0.2]]
    for k in range(3):
        q = [list(x) for x in p2]
        q[k][1] = bad
        with pytest.raises(GeometryError, match="NaN or infinite"):
            orient2d(*q[:3])
        with pytest.raises(GeometryError, match="NaN or infinite"):
            incircle(*q)
    for k in range(5):
        q = [list(x) for x in p3]
        q[k][2] = bad
        with pytest.raises(GeometryError):
            insphere(*q)
        if k < 4:
            with pytest.raises(GeometryError):
                orient3d(*q[:4])
    # the numba kernels raise too (the filter rejects, the exact stage raises)
    with pytest.raises(GeometryError):
        K.orient2d_nb(0.0, bad, 1.0, 0.0, 0.0, 1.0)
    with pytest.raises(GeometryError):
        K.insphere_nb(*(np.array(x, float) for x in p3[:4]), np.array([bad, 0.0, 0.0]))


def test_shape_errors():
    with pytest.raises(GeometryError, match="2 coordinates"):
        orient2d([0, 0, 0], [1, 0], [0, 1])
    with pytest.raises(GeometryError, match="broadcast"):
        orient3d(np.zeros((3, 3)), np.zeros((4, 3)), np.zeros(3), np.ones(3))


def test_broadcasting_and_types():
    a = np.zeros(2)
    pts = RNG.standard_normal((4, 5, 2))
    out = orient2d(a, [1.0, 0.0], pts)
    assert out.shape == (4, 5) and out.dtype == np.int8
    assert np.array_equal(out, np.sign(pts[..., 1]).astype(np.int8))
    assert isinstance(orient2d(a, [1, 0], [0, 1]), int)


# ---------------------------------------------------------------------------
# symbolic perturbation
# ---------------------------------------------------------------------------


def _perm_parity(p):
    p = list(p)
    parity = 1
    for i in range(len(p)):
        while p[i] != i:
            j = p[i]
            p[i], p[j] = p[j], p[i]
            parity = -parity
    return parity


def _perturbed_lift_sign(rows, priorities, dim):
    """Sign of the lifted determinant with lift_i += delta**(N - priority_i),
    delta = 2**-100 (an explicit stand-in for the infinitesimal)."""
    delta = Fraction(1, 2**100)
    order = np.argsort(np.argsort(priorities))  # rank 0..N-1
    n = len(rows)
    m = []
    for p, rk in zip(rows, order):
        q = _fr(p)
        lift = sum(x * x for x in q) + delta ** (n - int(rk))
        m.append(q + [lift, Fraction(1)])
    return _sign(_det(m))


def test_incircle_sos_matches_explicit_perturbation_and_is_alternating():
    c = _pythagorean_circle()
    rng = np.random.default_rng(3)
    for _ in range(40):
        idx = rng.choice(len(c), 4, replace=False)
        pts = c[idx]
        if orient2d(*pts[:3]) == 0:
            continue
        pri = rng.permutation(50)[:4]
        s0 = incircle_sos(*pts, tuple(int(x) for x in pri))
        assert s0 in (-1, 1)
        # ref_incircle is sign(det[x, y, lift, 1]); same for the perturbed one
        assert s0 == _perturbed_lift_sign(list(pts), pri, 2)
        for perm in itertools.permutations(range(4)):
            s = incircle_sos(*pts[list(perm)], tuple(int(pri[k]) for k in perm))
            assert s == _perm_parity(perm) * s0


def test_insphere_sos_matches_explicit_perturbation_and_is_alternating():
    s = _integer_sphere()
    rng = np.random.default_rng(4)
    done = 0
    while done < 12:
        idx = rng.choice(len(s), 5, replace=False)
        pts = s[idx]
        if orient3d(*pts[:4]) == 0:
            continue
        done += 1
        pri = rng.permutation(100)[:5]
        s0 = insphere_sos(*pts, tuple(int(x) for x in pri))
        assert s0 in (-1, 1)
        assert s0 == -_perturbed_lift_sign(list(pts), pri, 3)
        for perm in itertools.permutations(range(5)):
            sp = insphere_sos(*pts[list(perm)], tuple(int(pri[k]) for k in perm))
            assert sp == _perm_parity(perm) * s0


def test_sos_exactly_one_diagonal_is_delaunay():
    """For 4 cocircular points in convex position exactly one diagonal passes
    the perturbed test, so flipping terminates."""
    c = _pythagorean_circle()
    ang = np.arctan2(c[:, 1], c[:, 0])
    c = c[np.argsort(ang)]
    rng = np.random.default_rng(11)
    for _ in range(50):
        i = np.sort(rng.choice(len(c), 4, replace=False))
        a, b, cc, d = c[i]
        pri = tuple(int(x) for x in rng.permutation(10)[:4])
        ac_ok = incircle_sos(a, b, cc, d, pri) < 0
        bd_ok = incircle_sos(a, b, d, cc, (pri[0], pri[1], pri[3], pri[2])) < 0
        assert ac_ok != bd_ok


# ---------------------------------------------------------------------------
# property tests
# ---------------------------------------------------------------------------

_floats = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False),
    st.floats(-1e-6, 1e-6, allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, 0.5, 1.0, -1.0, 2.0**-30, 1 + 2.0**-52, 1e100, -1e-100]),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(_floats, min_size=15, max_size=15))
def test_property_against_fractions(v):
    p = np.array(v).reshape(5, 3)
    assert orient2d(*p[:3, :2]) == ref_orient2d(*p[:3, :2])
    assert incircle(*p[:4, :2]) == ref_incircle(*p[:4, :2])
    assert orient3d(*p[:4]) == ref_orient3d(*p[:4])
    assert insphere(*p) == ref_insphere(*p)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(-8, 8), min_size=15, max_size=15), st.integers(-1070, 1000))
def test_property_small_integers_scaled(v, e):
    """Small-integer configurations are often degenerate; scaled by 2**e they
    probe the zero answers across the whole exponent range."""
    p = np.array(v, float).reshape(5, 3) * 2.0**e
    assert orient2d(*p[:3, :2]) == ref_orient2d(*p[:3, :2])
    assert incircle(*p[:4, :2]) == ref_incircle(*p[:4, :2])
    assert orient3d(*p[:4]) == ref_orient3d(*p[:4])
    assert insphere(*p) == ref_insphere(*p)

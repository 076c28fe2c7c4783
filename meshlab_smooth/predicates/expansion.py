"""Floating-point expansion arithmetic (exact sums and products of float64).

An *expansion* is a float64 array ``e[0:n]`` whose exact (real) value is the sum
of its components; components are nonoverlapping and sorted by increasing
magnitude, so the sign of the expansion is the sign of its last component.
Every routine here is exact under IEEE-754 round-to-nearest-even provided no
intermediate product underflows or overflows; the predicates in
:mod:`meshlab_smooth.predicates.kernels` rescale their input to guarantee it.

Reference: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
Fast Robust Geometric Predicates", Discrete & Computational Geometry 18(3),
305-363, 1997 (Two-Sum, Two-Product with Dekker's split, Fast-Expansion-Sum,
Scale-Expansion and Compress, all with zero elimination). This is an
independent implementation written from the paper's descriptions.

All functions are ``numba.njit`` so that predicate kernels compiled by numba
can call them; output arrays are passed in by the caller and the routines
return the number of components written.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

#: 2**ceil(53/2) + 1, the constant of Dekker's split for binary64.
SPLITTER = 134217729.0


@kernel
def sign(x):
    """Sign (-1, 0, +1) of the float x."""
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    return 0


@kernel
def two_sum(a, b):
    """Return (x, y) with x = fl(a + b) and x + y == a + b exactly (Knuth)."""
    x = a + b
    bv = x - a
    av = x - bv
    return x, (a - av) + (b - bv)


@kernel
def fast_two_sum(a, b):
    """Two-Sum that requires |a| >= |b| (or a == 0); three flops (Dekker)."""
    x = a + b
    return x, b - (x - a)


@kernel
def two_diff(a, b):
    """Return (x, y) with x = fl(a - b) and x + y == a - b exactly."""
    x = a - b
    bv = a - x
    av = x + bv
    return x, (a - av) + (bv - b)


@kernel
def split(a):
    """Dekker's split: a == hi + lo with hi, lo of at most 26 significant bits."""
    c = SPLITTER * a
    abig = c - a
    hi = c - abig
    return hi, a - hi


@kernel
def two_product(a, b):
    """Return (x, y) with x = fl(a * b) and x + y == a * b exactly (Dekker/Veltkamp,
    no fused multiply-add needed)."""
    x = a * b
    ahi, alo = split(a)
    bhi, blo = split(b)
    err1 = x - ahi * bhi
    err2 = err1 - alo * bhi
    err3 = err2 - ahi * blo
    return x, alo * blo - err3


@kernel
def _push_nonzero(h, hi, x):
    """Zero elimination: append x to h[:hi] unless it is 0; returns the new length."""
    if x != 0.0:
        h[hi] = x
        return hi + 1
    return hi


@kernel
def _push_last(h, hi, q):
    """Append the final (largest) component q, kept even if 0 when h[:hi] is
    empty so the result has at least one component; returns the length."""
    if q != 0.0 or hi == 0:
        h[hi] = q
        return hi + 1
    return hi


@kernel
def fast_expansion_sum(elen, e, flen, f, h):
    """h = e + f; returns len(h). Zero components are eliminated.

    Merges the components of both expansions by increasing magnitude and
    accumulates them with Two-Sum (Shewchuk's Fast-Expansion-Sum). ``h`` must
    have room for ``elen + flen`` components and must not alias ``e`` or ``f``.
    """
    ei = 0
    fi = 0
    # Q accumulates, starting from the smallest component of e U f.
    if fi >= flen or (ei < elen and abs(e[ei]) < abs(f[fi])):
        q = e[ei]
        ei += 1
    else:
        q = f[fi]
        fi += 1
    hi = 0
    while ei < elen or fi < flen:
        if fi >= flen or (ei < elen and abs(e[ei]) < abs(f[fi])):
            q, hh = two_sum(q, e[ei])
            ei += 1
        else:
            q, hh = two_sum(q, f[fi])
            fi += 1
        hi = _push_nonzero(h, hi, hh)
    return _push_last(h, hi, q)


@kernel
def scale_expansion(elen, e, b, h):
    """h = b * e for a float b; returns len(h) (at most 2*elen), zeros eliminated."""
    q, hh = two_product(e[0], b)
    hi = _push_nonzero(h, 0, hh)
    for i in range(1, elen):
        p1, p0 = two_product(e[i], b)
        s, hh = two_sum(q, p0)
        hi = _push_nonzero(h, hi, hh)
        q, hh = fast_two_sum(p1, s)
        hi = _push_nonzero(h, hi, hh)
    return _push_last(h, hi, q)


@kernel
def compress(elen, e, h):
    """Rewrite the expansion e into h with as few components as possible
    (nonadjacent); returns len(h). ``h`` may alias ``e``."""
    bottom = elen - 1
    q = e[bottom]
    for i in range(elen - 2, -1, -1):
        qnew, small = fast_two_sum(q, e[i])
        if small != 0.0:
            h[bottom] = qnew
            bottom -= 1
            q = small
        else:
            q = qnew
    top = 0
    for i in range(bottom + 1, elen):
        qnew, small = fast_two_sum(h[i], q)
        if small != 0.0:
            h[top] = small
            top += 1
        q = qnew
    h[top] = q
    return top + 1


# ---------------------------------------------------------------------------
# Convenience layer over whole arrays (allocating): used by the exact stages of
# the predicates, which run rarely, so clarity wins over avoiding allocations.
# ---------------------------------------------------------------------------


@kernel
def _pair(x, y):
    """The expansion of x + y for the output (x, y) of Two-Sum/Two-Product/Two-Diff
    (|y| small against x): [y, x], or [x] when y is 0."""
    if y == 0.0:
        out = np.empty(1)
        out[0] = x
        return out
    out = np.empty(2)
    out[0] = y
    out[1] = x
    return out


@kernel
def exp_from_diff(a, b):
    """The exact difference a - b as a (compressed) expansion array."""
    x, y = two_diff(a, b)
    return _pair(x, y)


@kernel
def exp_add(e, f):
    """Exact e + f (compressed)."""
    h = np.empty(e.shape[0] + f.shape[0])
    n = fast_expansion_sum(e.shape[0], e, f.shape[0], f, h)
    n = compress(n, h, h)
    return h[:n].copy()




@kernel
def exp_mul(e, f):
    """Exact e * f (compressed): the sum over the components of f of e scaled by
    that component."""
    if e.shape[0] < f.shape[0]:
        e, f = f, e
    if e.shape[0] == 1:
        x, y = two_product(e[0], f[0])
        return _pair(x, y)
    cap = 2 * e.shape[0] * f.shape[0]
    acc = np.empty(cap)
    out = np.empty(cap)
    tmp = np.empty(2 * e.shape[0])
    accn = scale_expansion(e.shape[0], e, f[0], acc)
    for j in range(1, f.shape[0]):
        tn = scale_expansion(e.shape[0], e, f[j], tmp)
        n = fast_expansion_sum(accn, acc, tn, tmp, out)
        acc, out = out, acc
        accn = n
    accn = compress(accn, acc, acc)
    return acc[:accn].copy()


@kernel
def exp_sign(e):
    """Sign (-1, 0, +1) of an expansion: the sign of its largest component."""
    return sign(e[e.shape[0] - 1])

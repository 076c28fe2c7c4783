"""Insertion orders for incremental Delaunay construction.

``hilbert_order`` sorts points along a Hilbert curve on a grid over their
bounding box (resolution chosen from the number of points, see
:func:`hilbert_keys`), so consecutive points are close and the
walking point location starting from the previous insertion takes few steps
(J. Skilling, "Programming the Hilbert curve", AIP Conf. Proc. 707, 2004, for
the index computation).

``brio_order`` is the Biased Randomized Insertion Order of Amenta, Choi and
Rote ("Incremental constructions con BRIO", SoCG 2003): the points are shuffled
and split into rounds of geometrically growing size (the last round holds about
half of the points), and each round is Hilbert-sorted. It keeps the expected
near-linear behaviour of randomized insertion while keeping most of the
locality of the curve order.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

from ..errors import GeometryError


@kernel
def _hilbert_keys(q, bits):
    """Hilbert index of integer grid coordinates q (n, d) with ``bits`` bits each."""
    n, dim = q.shape
    keys = np.empty(n, dtype=np.int64)
    x = np.empty(dim, dtype=np.int64)
    top = np.int64(1) << (bits - 1)
    for k in range(n):
        for i in range(dim):
            x[i] = q[k, i]
        # Skilling's AxesToTranspose: inverse undo ...
        m = top
        while m > 1:
            p = m - 1
            for i in range(dim):
                if x[i] & m:
                    x[0] ^= p
                else:
                    t = (x[0] ^ x[i]) & p
                    x[0] ^= t
                    x[i] ^= t
            m >>= 1
        # ... then Gray encode
        for i in range(1, dim):
            x[i] ^= x[i - 1]
        t = np.int64(0)
        m = top
        while m > 1:
            if x[dim - 1] & m:
                t ^= m - 1
            m >>= 1
        for i in range(dim):
            x[i] ^= t
        # interleave the transposed bits, most significant first
        key = np.int64(0)
        for b in range(bits - 1, -1, -1):
            for i in range(dim):
                key = (key << 1) | ((x[i] >> b) & 1)
        keys[k] = key
    return keys


def hilbert_keys(points, bits=None):
    """Hilbert-curve keys (int64) of points (n, 2) or (n, 3) over their bounding box.

    ``bits`` per coordinate defaults to about log2(n)/dim + 3 (at most 16 in 2D,
    21 in 3D): fine enough that cells hold a few points on average, coarse
    enough to keep the key computation cheap.
    """
    pts = np.asarray(points, dtype=np.float64)
    dim = pts.shape[1]
    if bits is None:
        need = int(np.ceil(np.log2(max(len(pts), 2)) / dim)) + 3
        bits = min(need, 16 if dim == 2 else 21)
    if len(pts):
        big = float(np.abs(pts).max())
        if big > 0:  # power-of-two scaling: no overflow in the differences below
            pts = np.ldexp(pts, -int(np.frexp(big)[1]))
    lo = pts.min(axis=0)
    span = float((pts.max(axis=0) - lo).max()) if len(pts) else 0.0
    if span == 0.0:
        return np.zeros(len(pts), dtype=np.int64)
    cells = (1 << bits) - 1
    q = np.floor((pts - lo) / span * cells).astype(np.int64)
    np.clip(q, 0, cells, out=q)
    return _hilbert_keys(q, bits)


def hilbert_order(points):
    """Permutation sorting ``points`` along a Hilbert curve."""
    return np.argsort(hilbert_keys(points), kind="stable")


def brio_order(points, seed=0, first_round=64, growth=2.0):
    """Biased randomized insertion order (rounds Hilbert-sorted).

    Parameters
    ----------
    points : ndarray (n, d)
    seed : int, default 0
        Seed of the shuffle (the order is deterministic for a given seed).
    first_round : int, default 64
        Size of the first round.
    growth : float, default 2.0
        Ratio between the sizes of consecutive rounds.
    """
    n = len(points)
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    keys = hilbert_keys(points)
    bounds = [n]
    while bounds[-1] > first_round:
        bounds.append(int(bounds[-1] / growth))
    bounds.append(0)
    bounds = sorted(set(bounds))
    out = np.empty(n, dtype=np.int64)
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        seg = perm[lo:hi]
        out[lo:hi] = seg[np.argsort(keys[seg], kind="stable")]
    return out


def insertion_order(points, order="brio", seed=0):
    """Dispatch on the ``order`` name: "brio" (default), "hilbert" or "input"."""
    if order == "brio":
        return brio_order(points, seed=seed)
    if order == "hilbert":
        return hilbert_order(points)
    if order == "input":
        return np.arange(len(points))

    raise GeometryError(f"unknown insertion order {order!r}; use 'brio', 'hilbert' or 'input'")

"""Open-addressing hash sets of non-negative int64 keys, for numba kernels.

A table is an int64 array whose size is a power of two, every slot -1 when empty. Slots are
found by Fibonacci hashing (the key times 2^64 / golden ratio, high bits) and linear probing;
any negative value other than -1 is an occupied slot that matches no key (a caller's mark, as
the tetrahedral cavity filler's matched faces). One home for the probe sequence keeps every
table of the package the same: the surface distance check's visited input faces, vertices and
edges, the constrained triangulation's edge sets and the cavity filler's face matching.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.jit import kernel

#: 2^64 / golden ratio, as a signed int64: consecutive keys spread over the whole table
_FIBONACCI = np.int64(-7046029254386353131)
#: the bits of the product a slot is taken from start here (tables up to 2^44 slots)
_SHIFT = 20


@kernel
def hash_slot(table, key):  # pragma: no cover - compiled
    """Slot of ``key`` in ``table``, or the empty slot it would take."""
    mask = table.shape[0] - 1
    h = (key * _FIBONACCI) >> _SHIFT & mask
    while table[h] != -1 and table[h] != key:
        h = (h + 1) & mask
    return h


@kernel
def hash_add(table, key):  # pragma: no cover - compiled
    """Put ``key`` in ``table`` (which must have an empty slot)."""
    table[hash_slot(table, key)] = key


@kernel
def hash_has(table, key):  # pragma: no cover - compiled
    """True if ``key`` is in ``table``."""
    return table[hash_slot(table, key)] == key


@kernel
def first_time(key, table, count):  # pragma: no cover - compiled
    """``(new, count)``: True if ``key`` was not in ``table`` holding ``count`` keys, and is now.

    Once the table is half full nothing more is added and every key is new: a caller then
    repeats work, never skips it (and probes stay short).
    """
    if 2 * count >= table.shape[0]:
        return True, count
    h = hash_slot(table, key)
    if table[h] == key:
        return False, count
    table[h] = key
    return True, count + 1

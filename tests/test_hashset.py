"""The kernels' hash set (meshlab_smooth.hashset): set semantics, marks, the half-full guard."""

from __future__ import annotations

import numpy as np

from meshlab_smooth.hashset import first_time, hash_add, hash_has, hash_slot


def test_added_keys_are_found_and_others_not():
    table = np.full(64, -1, np.int64)
    keys = [0, 1, 63, 64, 2**40 + 7, 12345]
    for k in keys:
        hash_add(table, np.int64(k))
    assert all(hash_has(table, np.int64(k)) for k in keys)
    assert not any(hash_has(table, np.int64(k)) for k in (2, 65, 2**40 + 8))
    assert (table >= 0).sum() == len(keys)


def test_a_mark_is_occupied_and_matches_no_key():
    # the cavity filler marks matched slots -3: probes pass over them, nothing lands on them
    table = np.full(8, -1, np.int64)
    h = hash_slot(table, np.int64(5))
    table[h] = -3
    h2 = hash_slot(table, np.int64(5))
    assert h2 != h and table[h2] == -1


def test_first_time_counts_new_keys_once_until_half_full():
    table = np.full(16, -1, np.int64)
    count = 0
    news = []
    for k in [3, 3, 4, 3, 4, 5]:
        new, count = first_time(np.int64(k), table, count)
        news.append(new)
    assert news == [True, False, True, False, False, True] and count == 3
    for k in range(100, 105):
        _, count = first_time(np.int64(k), table, count)
    assert count == 8  # half full: nothing more is added, every key is new (work repeated, never skipped)
    assert first_time(np.int64(3), table, count) == (True, 8)
    assert first_time(np.int64(999), table, count) == (True, 8)

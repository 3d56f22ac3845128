"""An indexed binary min-heap over parallel numpy arrays, keyed lexicographically
on ``(k1, k2)``, with ``pos[item]`` giving an item's slot (``-1`` when absent), so
keys can be decreased, increased or removed in O(log n)."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["heap_arrays", "heap_pop", "heap_push", "heap_remove"]


def heap_arrays(capacity: int, n_items: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(k1, k2, items, pos)`` for a heap of ``capacity`` slots over ``n_items`` ids."""
    return (
        np.empty(capacity, dtype=np.float64),
        np.empty(capacity, dtype=np.float64),
        np.empty(capacity, dtype=np.int32),
        np.full(n_items, -1, dtype=np.int32),
    )


@njit(cache=True, inline="always")
def _less(k1, k2, i, j):
    return k1[i] < k1[j] or (k1[i] == k1[j] and k2[i] < k2[j])


@njit(cache=True)
def _swap(k1, k2, items, pos, i, j):
    a = k1[i]
    k1[i] = k1[j]
    k1[j] = a
    b = k2[i]
    k2[i] = k2[j]
    k2[j] = b
    ii = items[i]
    items[i] = items[j]
    items[j] = ii
    pos[items[i]] = i
    pos[items[j]] = j


@njit(cache=True)
def _sift_up(k1, k2, items, pos, i):
    while i > 0:
        parent = (i - 1) >> 1
        if _less(k1, k2, i, parent):
            _swap(k1, k2, items, pos, i, parent)
            i = parent
        else:
            break


@njit(cache=True)
def _sift_down(k1, k2, items, pos, i, size):
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        right = left + 1
        if right < size and _less(k1, k2, right, left):
            best = right
        if _less(k1, k2, best, i):
            _swap(k1, k2, items, pos, i, best)
            i = best
        else:
            break


@njit(cache=True)
def heap_push(k1, k2, items, pos, size, item, key1, key2):
    """Insert ``item`` or change its key; returns the new size."""
    i = pos[item]
    if i >= 0:
        old1 = k1[i]
        old2 = k2[i]
        k1[i] = key1
        k2[i] = key2
        if key1 < old1 or (key1 == old1 and key2 < old2):
            _sift_up(k1, k2, items, pos, i)
        else:
            _sift_down(k1, k2, items, pos, i, size)
        return size
    k1[size] = key1
    k2[size] = key2
    items[size] = item
    pos[item] = size
    _sift_up(k1, k2, items, pos, size)
    return size + 1


@njit(cache=True)
def heap_pop(k1, k2, items, pos, size):
    """Remove the minimum; returns ``(item, new_size)``. ``size`` must be positive."""
    top = items[0]
    last = size - 1
    if last > 0:
        k1[0] = k1[last]
        k2[0] = k2[last]
        items[0] = items[last]
        pos[items[0]] = 0
    pos[top] = -1
    if last > 0:
        _sift_down(k1, k2, items, pos, 0, last)
    return top, last


@njit(cache=True)
def heap_remove(k1, k2, items, pos, size, item):
    """Remove ``item`` if present; returns the new size."""
    i = pos[item]
    if i < 0:
        return size
    last = size - 1
    pos[item] = -1
    if i != last:
        k1[i] = k1[last]
        k2[i] = k2[last]
        items[i] = items[last]
        moved = items[i]
        pos[moved] = i
        _sift_up(k1, k2, items, pos, i)
        _sift_down(k1, k2, items, pos, pos[moved], last)
    return last

"""An indexed binary min-heap over parallel numpy arrays, keyed lexicographically
on ``(k1, k2)``, with ``pos[item]`` giving an item's slot, so keys can be decreased,
increased or removed in O(log n).

``pos[item]`` is ``slot + 1`` while the item is on the heap and :data:`ABSENT` (0)
once it is off it, so ``np.zeros`` initialises ``pos`` without touching memory (the
OS zeroes pages on first use: a short search on a large grid does not pay for the
whole grid). Any value ``<= 0`` reads as "not on the heap"; the negative ones are
the caller's to use (best_first marks closed states ``-1``).

Sifts move a hole rather than swapping (one write per level instead of three).
Every function here except :func:`heap_remove` is ``inline="always"``: numba splices
it into the calling kernel at the IR level, so no call with array arguments sits in
a search loop. Called from Python they are ordinary compiled functions.

Kernels use these functions rather than writing the loops out: one heap layout,
and so one tie-breaking, everywhere. Two rules keep them as fast as loops written
out (the planner benchmark compares):

* An inlined function uses every array argument on every path. numba binds an
  inlined function's arguments to new variables, a reference-count pair each, and
  pairs whose arrays die on two different paths survive its pruning, which puts
  increments and decrements in the search loop. So :func:`heap_pop` sifts
  unconditionally: with one item left the sift writes it back into slot 0, and
  ``pos`` then marks it absent.
* Key changes take ``pos[item]`` from the caller, who has usually read it anyway
  (:func:`heap_push`), and a hot loop whose keys only drop skips the test for a
  raised key (:func:`heap_lower`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["ABSENT", "heap_arrays", "heap_lower", "heap_pop", "heap_push", "heap_remove"]

F64 = NDArray[np.float64]
I32 = NDArray[np.int32]

#: ``pos`` of an item not on the heap (what the heap writes when one leaves it).
ABSENT = 0


def heap_arrays(
    capacity: int, n_items: int, *, pos_zeroed: bool = True
) -> tuple[F64, F64, I32, I32]:
    """``(k1, k2, items, pos)`` for a heap of ``capacity`` slots over ``n_items`` ids.

    ``pos_zeroed=False`` leaves ``pos`` uninitialised, for a caller that never reads
    the ``pos`` of an id it has not pushed (JPS numbers its nodes densely and pushes
    each new one as ``ABSENT``): zeroing it cost JPS about 85 us a call on 512x512.
    """
    return (
        np.empty(capacity, dtype=np.float64),
        np.empty(capacity, dtype=np.float64),
        np.empty(capacity, dtype=np.int32),
        np.zeros(n_items, dtype=np.int32) if pos_zeroed else np.empty(n_items, dtype=np.int32),
    )


@njit(cache=True, nogil=True, inline="always")
def _place_up(
    k1: F64, k2: F64, items: I32, pos: I32, i: int, item: int, key1: float, key2: float
) -> None:
    """Move the hole at slot ``i`` up until ``(key1, key2)`` fits, and put ``item`` there."""
    while i > 0:
        up = (i - 1) >> 1
        fu = k1[up]
        if key1 < fu or (key1 == fu and key2 < k2[up]):
            k1[i] = fu
            k2[i] = k2[up]
            moved = items[up]
            items[i] = moved
            pos[moved] = i + 1
            i = up
        else:
            break
    k1[i] = key1
    k2[i] = key2
    items[i] = item
    pos[item] = i + 1


@njit(cache=True, nogil=True, inline="always")
def _place_down(
    k1: F64, k2: F64, items: I32, pos: I32, i: int, size: int, item: int, key1: float, key2: float
) -> None:
    """Move the hole at slot ``i`` down until ``(key1, key2)`` fits, and put ``item`` there."""
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        fc = k1[c]
        r = c + 1
        if r < size:
            fr = k1[r]
            if fr < fc or (fr == fc and k2[r] < k2[c]):
                c = r
                fc = fr
        if fc < key1 or (fc == key1 and k2[c] < key2):
            k1[i] = fc
            k2[i] = k2[c]
            moved = items[c]
            items[i] = moved
            pos[moved] = i + 1
            i = c
        else:
            break
    k1[i] = key1
    k2[i] = key2
    items[i] = item
    pos[item] = i + 1


@njit(cache=True, nogil=True, inline="always")
def heap_push(
    k1: F64, k2: F64, items: I32, pos: I32, size: int, item: int, key1: float, key2: float,
    pos_item: int,
) -> int:  # fmt: skip
    """Insert ``item`` or change its key; returns the new size.

    ``pos_item`` is ``pos[item]`` as the caller read it (no heap call since), or
    :data:`ABSENT` for an item the caller knows is not queued (its ``pos`` need not
    have been written then). Kernels usually have it at hand, having classified the
    item; passing it saves a load the compiler repeats, since the stores in between
    (to ``g``, ``parent``, ...) may alias ``pos`` as far as it knows.
    """
    i = pos_item - 1
    if i >= 0 and (key1 > k1[i] or (key1 == k1[i] and key2 > k2[i])):
        _place_down(k1, k2, items, pos, i, size, item, key1, key2)  # a raise
        return size
    return heap_lower(k1, k2, items, pos, size, item, key1, key2, pos_item)


@njit(cache=True, nogil=True, inline="always")
def heap_lower(
    k1: F64, k2: F64, items: I32, pos: I32, size: int, item: int, key1: float, key2: float,
    pos_item: int,
) -> int:  # fmt: skip
    """:func:`heap_push` for a key that is new or not above the queued one.

    Saves heap_push's test for a raised key, for kernels whose keys only drop while
    queued (A*: ``g`` drops, ``h`` is fixed).
    """
    i = pos_item - 1
    if i < 0:
        i = size
        size += 1
    _place_up(k1, k2, items, pos, i, item, key1, key2)
    return size


@njit(cache=True, nogil=True, inline="always")
def heap_pop(k1: F64, k2: F64, items: I32, pos: I32, size: int) -> tuple[int, int]:
    """Remove the minimum; returns ``(item, new_size)``. ``size`` must be positive."""
    top = items[0]
    size -= 1
    # No `if size > 0` around the sift: see the module docstring. With size == 0 the
    # last item is top itself, written back into slot 0 and then marked absent.
    _place_down(k1, k2, items, pos, 0, size, items[size], k1[size], k2[size])
    pos[top] = ABSENT
    return top, size


@njit(cache=True, nogil=True)
def heap_remove(k1: F64, k2: F64, items: I32, pos: I32, size: int, item: int) -> int:
    """Remove ``item`` if present; returns the new size."""
    i = pos[item] - 1
    if i < 0:
        return size
    last = size - 1
    pos[item] = ABSENT
    if i != last:
        moved, key1, key2 = items[last], k1[last], k2[last]
        _place_up(k1, k2, items, pos, i, moved, key1, key2)
        _place_down(k1, k2, items, pos, pos[moved] - 1, last, moved, key1, key2)
    return last

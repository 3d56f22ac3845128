"""Working arrays kept by each planning thread and reused across its queries.

A query on a 512 x 512 map that expands a few hundred cells would spend most of its
time allocating map-sized arrays and faulting in the pages it writes. So each
thread keeps one set of arrays per kernel kind (:func:`acquire`), sized to the
largest padded grid it has searched, and a search gives its set back with what it
touched: only those entries are reset (:func:`release`), so the reset costs what
the search did, not the map size. Kernels that mark states through a zeroed array
record each state they touch in a list for this (best-first search's and the
real-time kernel's ``seen``, JPS's node table, the real-time floods' queue).

A set is never shared: a search that finds its thread's set in use (a planner
calling another) gets a new one, and so does a grid above :data:`MAX_REUSED_CELLS`
cells (a thread would otherwise hold hundreds of megabytes), or a thread inside
:func:`fresh`: the harness's memory run, where tracemalloc must see every working
array allocated, as a first call on a new thread allocates it.

A kernel that keeps an account of its memory (``PlanResult.memory_bytes``: A*,
Dijkstra, JPS) reports the bytes of the arrays it used, whichever way it got them:
the accounting does not depend on the reuse. The real-time kernel keeps none; the
harness measures it in its memory run.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

__all__ = ["MAX_REUSED_CELLS", "acquire", "fresh", "release", "reusing"]

#: Largest padded grid whose working arrays a thread keeps (1024 x 1024 cells, about
#: 40 MB of arrays per thread for A*).
MAX_REUSED_CELLS = 1 << 20

T = TypeVar("T")

_local = threading.local()


@contextmanager
def fresh() -> Iterator[None]:
    """Within the block this thread's searches allocate new working arrays (the
    harness's memory run: tracemalloc sees each one)."""
    before = getattr(_local, "fresh", False)
    _local.fresh = True
    try:
        yield
    finally:
        _local.fresh = before


def reusing() -> bool:
    """Whether this thread's searches reuse their working arrays now (not in :func:`fresh`)."""
    return not getattr(_local, "fresh", False)


def acquire(kind: str, cells: int, make: Callable[[int, bool], T]) -> tuple[T, bool]:
    """This thread's ``kind`` arrays for ``cells`` padded cells: ``(arrays, kept)``.

    ``make(capacity, kept)`` builds a set whose reset state is ready for a search
    (its marks zeroed); with ``kept`` it will be reused, so it must let the search
    record what it touches. ``kept`` says the set belongs to the thread and must go
    back through :func:`release`; otherwise it is a new set for this search alone.
    """
    if cells > MAX_REUSED_CELLS or not reusing():
        return make(cells, False), False
    sets: dict[str, tuple[int, object, bool]] = _local.__dict__.setdefault("sets", {})
    held = sets.get(kind)
    if held is not None and held[2]:  # in use by an outer search on this thread
        return make(cells, False), False
    if held is None or held[0] < cells:
        capacity = cells
        arrays: object = make(capacity, True)
    else:
        capacity, arrays = held[0], held[1]
    sets[kind] = (capacity, arrays, True)
    return arrays, True  # type: ignore[return-value]  # make() built it for this kind


def release(kind: str, arrays: object, reset: Callable[[], None]) -> None:
    """Give ``kind``'s set back after ``reset()`` restored what the search touched.

    A reset that raises drops the set (the next search makes a new one).
    """
    sets: dict[str, tuple[int, object, bool]] = _local.__dict__.setdefault("sets", {})
    held = sets.get(kind)
    if held is None or held[1] is not arrays:
        return
    try:
        reset()
    except BaseException:
        del sets[kind]
        raise
    sets[kind] = (held[0], arrays, False)

"""The one sliced-search driver every compiled search shares.

numba code cannot read the clock, so a kernel does at most ``limit`` expansions per
call and returns :data:`PAUSED`; its state lives in arrays, so the next call resumes
where the last one stopped. :func:`run_in_slices` checks the time limit, the
expansion limit and cancellation between calls. Every kernel keeps its counters in
one int64 array whose first slots are :data:`EXPANSIONS`, :data:`GENERATED`,
:data:`PEAK_OPEN` and :data:`TOUCHED` (:func:`new_counters`), so the driver reads
the expansion count and :func:`search_result` shapes any search's
:class:`PlanResult` the same way; a kernel's own figures follow in later slots.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import EMPTY_PATH, Budget, PlanResult, Solution, Status

__all__ = [
    "BUDGET",
    "EXHAUSTED",
    "EXPANSIONS",
    "FOUND",
    "GENERATED",
    "PAUSED",
    "PEAK_OPEN",
    "SLICE_EXPANSIONS",
    "TOUCHED",
    "new_counters",
    "run_in_slices",
    "search_result",
    "status_of",
]

FOUND, EXHAUSTED, PAUSED, BUDGET = 0, 1, 2, 3
#: About a millisecond of work for the grid kernels: clock reads stay negligible.
SLICE_EXPANSIONS = 8192
#: The counter slots every kernel shares (see :func:`new_counters`).
EXPANSIONS, GENERATED, PEAK_OPEN, TOUCHED = range(4)
_SHARED = 4


def new_counters(own: int = 0) -> NDArray[np.int64]:
    """A zeroed counter array: the four shared slots, then ``own`` kernel-specific ones."""
    return np.zeros(_SHARED + own, dtype=np.int64)


def run_in_slices(
    step: Callable[[int], int],
    counters: NDArray[np.int64],
    budget: Budget,
    deadline_ns: int | None = None,
    *,
    slice_expansions: int | None = None,
) -> int:
    """Call ``step(limit)`` until it returns FOUND or EXHAUSTED, or the budget ends.

    ``counters[EXPANSIONS]`` is the kernel's running expansion count. Returns FOUND,
    EXHAUSTED or BUDGET. ``deadline_ns`` overrides the budget's time limit (a caller
    that started its clock earlier passes its own). Without a time limit or
    cancellation one call does all the work, unless ``slice_expansions`` is given
    (a real-time search's lookahead: the clock is read after every slice).
    """
    if deadline_ns is None:
        deadline_ns = budget.deadline_ns()
    sliced = deadline_ns is not None or budget.cancelled is not None
    if slice_expansions is not None:
        limit = slice_expansions
    else:
        limit = SLICE_EXPANSIONS if sliced else 1 << 62
    while True:
        this = limit
        if budget.max_expansions is not None:
            remaining = budget.max_expansions - int(counters[EXPANSIONS])
            if remaining <= 0:
                return BUDGET
            this = min(this, remaining)
        code = step(this)
        if code != PAUSED:
            return code
        if deadline_ns is not None and time.perf_counter_ns() >= deadline_ns:
            return BUDGET
        if budget.cancelled is not None and budget.cancelled():
            return BUDGET


_STATUS = {FOUND: Status.FOUND, EXHAUSTED: Status.NO_PATH, BUDGET: Status.BUDGET_EXHAUSTED}


def status_of(code: int) -> Status:
    """The contract status for a driver code."""
    return _STATUS[code]


def search_result(
    code: int,
    counters: NDArray[np.int64],
    path: Callable[[], NDArray[np.int64]],
    *,
    path_on_budget: bool = False,
    touched: int | None = None,
    lookahead_iterations: int = 0,
    replans: int = 0,
    solutions: tuple[Solution, ...] = (),
    extras: Mapping[str, float] | None = None,
    memory_bytes: int | None = None,
) -> PlanResult:
    """A search's :class:`PlanResult` from its driver code and counters.

    ``path()`` is called only when there is a path to report: on FOUND, and on
    BUDGET with ``path_on_budget`` (a real-time search's trajectory so far).
    ``touched`` replaces the counter slot for a kernel that counts it otherwise.
    ``memory_bytes``, the kernel's accounting of its working arrays, gets the path's
    bytes added (``None``: the kernel keeps no account).
    """
    status = status_of(code)
    has_path = status is Status.FOUND or (path_on_budget and status is Status.BUDGET_EXHAUSTED)
    route = path() if has_path else EMPTY_PATH
    return PlanResult(
        status=status,
        path=route,
        expansions=int(counters[EXPANSIONS]),
        generated=int(counters[GENERATED]),
        touched=int(counters[TOUCHED]) if touched is None else touched,
        peak_open=int(counters[PEAK_OPEN]),
        lookahead_iterations=lookahead_iterations,
        replans=replans,
        solutions=solutions,
        extras={} if extras is None else extras,
        memory_bytes=None if memory_bytes is None else memory_bytes + int(route.nbytes),
    )

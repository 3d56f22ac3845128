"""Run a compiled kernel in slices of expansions so that Python can read the clock.

numba code cannot read the clock, so a kernel does at most ``limit`` expansions per
call and returns :data:`PAUSED`; its state lives in arrays, so the next call resumes
where the last one stopped. :func:`run_in_slices` checks the time limit, the
expansion limit and cancellation between calls.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from gridpilot.plugins.contract import Budget

__all__ = ["BUDGET", "EXHAUSTED", "FOUND", "PAUSED", "SLICE_EXPANSIONS", "run_in_slices"]

FOUND, EXHAUSTED, PAUSED, BUDGET = 0, 1, 2, 3
#: About a millisecond of work for the grid kernels: clock reads stay negligible.
SLICE_EXPANSIONS = 8192


def run_in_slices(
    step: Callable[[int], int],
    expansions: Callable[[], int],
    budget: Budget,
    deadline_ns: int | None = None,
) -> int:
    """Call ``step(limit)`` until it returns FOUND or EXHAUSTED, or the budget ends.

    ``expansions()`` reports the kernel's running expansion count. Returns FOUND,
    EXHAUSTED or BUDGET. ``deadline_ns`` overrides the budget's time limit (a caller
    that started its clock earlier passes its own).
    """
    if deadline_ns is None:
        deadline_ns = budget.deadline_ns()
    sliced = deadline_ns is not None or budget.cancelled is not None
    while True:
        limit = SLICE_EXPANSIONS if sliced else 1 << 62
        if budget.max_expansions is not None:
            remaining = budget.max_expansions - expansions()
            if remaining <= 0:
                return BUDGET
            limit = min(limit, remaining)
        code = step(limit)
        if code != PAUSED:
            return code
        if deadline_ns is not None and time.perf_counter_ns() >= deadline_ns:
            return BUDGET
        if budget.cancelled is not None and budget.cancelled():
            return BUDGET

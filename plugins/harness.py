"""The measuring harness: runs a planner and measures it, trusting none of its claims.

* ``path_cost`` is recomputed from the returned path after every move is checked
  (in bounds, onto a free cell, to a neighbour, corner rule of the movement model);
  a real-time planner's path is its executed trajectory, revisits included.
* ``solving_time_ms`` is the wall time of ``plan()`` (``perf_counter_ns``) over
  ``repeats`` calls after one uncounted warm-up call (JIT compilation stays out).
* ``memory_kb`` is the peak the planner allocated during one call of its own,
  measured with tracemalloc (numpy buffers included) and never in a timed call.
* A ``no_path`` claim is checked by a flood fill; an illegal path or a false claim
  raises :class:`PlannerFault`, never becomes a result.
"""

from __future__ import annotations

import math
import statistics
import time
import tracemalloc
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Planner, PlanResult, Problem, Solution, Status
from gridpilot.plugins.errors import PlannerFault
from gridpilot.plugins.grid import Movement, moves_cost
from gridpilot.plugins.kernels.flood import reachable

__all__ = [
    "Metrics",
    "PlanOutcome",
    "measure",
    "path_cost",
    "plan_once",
    "plan_paper",
    "validate_path",
]

_NO_LIMITS = Budget()  # frozen, so one shared default is safe


def _cell(row: NDArray[np.int64]) -> tuple[int, int]:
    # Plain ints, so messages read "(3, 4)" rather than numpy scalar reprs.
    return int(row[0]), int(row[1])


#: Paths up to this many cells are checked in plain Python: numpy's cost per call,
#: not per cell, is what the vectorised check spends on them.
_SHORT_PATH = 16


def _short_path_cost(problem: Problem, path: NDArray[np.int64]) -> float | None:
    # The same checks as below, cell by cell; None at the first doubt, and the
    # vectorised check then names the fault.
    grid, movement = problem.grid, problem.movement
    blocked, width, height = grid.blocked, grid.width, grid.height
    straight = diagonal = 0
    px = py = -1
    for i, (x, y) in enumerate(path.tolist()):
        if not (0 <= x < width and 0 <= y < height) or blocked[y, x]:
            return None
        if i:
            adx, ady = abs(x - px), abs(y - py)
            if max(adx, ady) != 1 or (movement is Movement.FOUR and adx + ady != 1):
                return None
            if adx and ady:
                if movement is Movement.OCTILE and (blocked[py, x] or blocked[y, px]):
                    return None
                diagonal += 1
            else:
                straight += 1
        px, py = x, y
    return moves_cost(straight, diagonal)


def path_cost(problem: Problem, path: NDArray[np.int64], *, planner: str = "?") -> float:
    """Cost of ``path`` under the problem's movement model; :class:`PlannerFault` if illegal.

    Only the moves are checked here; whether the path starts and ends in the right
    place is :func:`validate_path`'s job.
    """
    path = np.asarray(path)
    if path.ndim != 2 or path.shape[1] != 2:
        raise PlannerFault(planner, f"path must be a (k, 2) array, got shape {path.shape}")
    if len(path) == 0:
        return 0.0
    if len(path) <= _SHORT_PATH and path.dtype.kind in "iu":
        cost = _short_path_cost(problem, path)
        if cost is not None:
            return cost
    grid = problem.grid
    xs, ys = path[:, 0], path[:, 1]
    outside = (xs < 0) | (xs >= grid.width) | (ys < 0) | (ys >= grid.height)
    if outside.any():
        i = int(np.argmax(outside))
        raise PlannerFault(planner, f"path step {i} {_cell(path[i])} is outside the grid")
    on_blocked = grid.blocked[ys, xs]
    if on_blocked.any():
        i = int(np.argmax(on_blocked))
        raise PlannerFault(planner, f"path step {i} {_cell(path[i])} is on a blocked cell")
    d = np.diff(path, axis=0)
    adx, ady = np.abs(d[:, 0]), np.abs(d[:, 1])
    not_adjacent = np.maximum(adx, ady) != 1
    if problem.movement is Movement.FOUR:
        not_adjacent |= (adx + ady) != 1
    if not_adjacent.any():
        i = int(np.argmax(not_adjacent))
        raise PlannerFault(
            planner, f"path moves from {_cell(path[i])} to {_cell(path[i + 1])}, not a neighbour"
        )
    diagonal = (adx == 1) & (ady == 1)
    if problem.movement is Movement.OCTILE and diagonal.any():
        src = path[:-1]
        side_x = grid.blocked[src[:, 1], src[:, 0] + d[:, 0]]
        side_y = grid.blocked[src[:, 1] + d[:, 1], src[:, 0]]
        cut = diagonal & (side_x | side_y)
        if cut.any():
            i = int(np.argmax(cut))
            raise PlannerFault(
                planner,
                f"path cuts a corner from {_cell(path[i])} to {_cell(path[i + 1])}",
            )
    n_diag = int(diagonal.sum())
    return moves_cost(len(d) - n_diag, n_diag)


def validate_path(problem: Problem, result: PlanResult, *, planner: str = "?") -> float:
    """Check ``result`` against ``problem``; returns the recomputed path cost (NaN if none)."""
    path = result.path
    if result.status is Status.FOUND:
        if len(path) == 0:
            raise PlannerFault(planner, "status is found but the path is empty")
        if tuple(path[0]) != tuple(problem.start):
            raise PlannerFault(
                planner, f"path starts at {_cell(path[0])}, not at the start {problem.start}"
            )
        if tuple(path[-1]) != tuple(problem.goal):
            raise PlannerFault(
                planner, f"path ends at {_cell(path[-1])}, not at the goal {problem.goal}"
            )
        return path_cost(problem, path, planner=planner)
    if result.status is Status.NO_PATH:
        if len(path):
            raise PlannerFault(planner, "status is no_path but a path was returned")
        if reachable(problem):
            raise PlannerFault(planner, "claims no_path but the goal is reachable")
        return math.nan
    if len(path):  # budget exhausted: a real-time planner may return its trajectory so far
        if tuple(path[0]) != tuple(problem.start):
            raise PlannerFault(planner, "a partial trajectory must begin at the start")
        path_cost(problem, path, planner=planner)
    return math.nan


@dataclass(frozen=True, slots=True)
class Metrics:
    """Measured figures for one planner on one problem (see the module docstring)."""

    status: Status
    path_cost: float
    path_length: int  #: cells on the path, endpoints included
    solving_time_ms: float  #: median over repeats
    solving_time_ms_mean: float
    solving_time_ms_std: float
    solving_time_ms_min: float
    solving_time_ms_max: float
    repeats: int
    memory_kb: float | None
    expansions: int
    generated: int
    touched: int
    peak_open: int
    lookahead_iterations: int
    replans: int
    optimal_cost: float | None
    suboptimality: float | None
    solutions: tuple[Solution, ...] = ()
    extras: Mapping[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready view (NaN costs become ``None``)."""
        out: dict[str, Any] = {}
        for name in self.__slots__:
            value = getattr(self, name)
            if isinstance(value, float) and math.isnan(value):
                value = None
            out[name] = value
        out["status"] = str(self.status)
        out["solutions"] = [
            {
                "epsilon": s.epsilon,
                "cost": s.cost,
                "elapsed_ms": s.elapsed_ms,
                "expansions": s.expansions,
            }
            for s in self.solutions
        ]
        out["extras"] = dict(self.extras)
        return out


@dataclass(frozen=True, slots=True)
class Measurement:
    """The last result of the timed runs and the metrics measured from them."""

    result: PlanResult
    metrics: Metrics


def _timed(
    planner: Planner, problem: Problem, params: Any, budget: Budget
) -> tuple[PlanResult, float]:
    t0 = time.perf_counter_ns()
    result = planner.plan(problem, params, budget)
    return result, (time.perf_counter_ns() - t0) / 1e6


def _traced(
    planner: Planner, problem: Problem, params: Any, budget: Budget
) -> tuple[PlanResult, float]:
    # One call under tracemalloc: its result and the peak KB it allocated.
    was_tracing = tracemalloc.is_tracing()
    if not was_tracing:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()[0]
        result = planner.plan(problem, params, budget)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        if not was_tracing:
            tracemalloc.stop()
    return result, max(peak - before, 0) / 1024.0


def memory_peak_kb(planner: Planner, problem: Problem, params: Any, budget: Budget) -> float:
    """Peak KB allocated by one ``plan()`` call, measured by tracemalloc."""
    return _traced(planner, problem, params, budget)[1]


def measure(
    planner: Planner,
    problem: Problem,
    params: Any = None,
    budget: Budget = _NO_LIMITS,
    *,
    repeats: int = 1,
    warmup: bool = True,
    memory: bool = True,
    optimal_cost: float | None = None,
) -> Measurement:
    """Run ``planner`` on ``problem`` and measure it.

    Parameters
    ----------
    params
        A validated ``planner.Params`` instance, or ``None`` for the defaults.
    repeats
        Timed calls; the time figures are their median, mean, spread and extremes.
    warmup
        Make one uncounted call first (compilation, caches).
    memory
        Measure ``memory_kb`` in one further call of its own.
    optimal_cost
        Known optimum, for ``suboptimality``.
    """
    if repeats < 1:
        raise ValueError("repeats must be at least 1")
    problem.check()
    if params is None:
        params = planner.Params()
    name = getattr(planner, "name", type(planner).__name__)
    if warmup:
        planner.plan(problem, params, budget)
    times = []
    result = None
    for _ in range(repeats):
        result, ms = _timed(planner, problem, params, budget)
        times.append(ms)
    assert result is not None
    if not isinstance(result, PlanResult):
        raise PlannerFault(name, f"plan() returned {type(result).__name__}, not a PlanResult")
    cost = validate_path(problem, result, planner=name)
    memory_kb = memory_peak_kb(planner, problem, params, budget) if memory else None
    sub = None
    if optimal_cost is not None and not math.isnan(cost):
        sub = cost / optimal_cost if optimal_cost > 0 else 1.0
    metrics = Metrics(
        status=result.status,
        path_cost=cost,
        path_length=len(result.path),
        solving_time_ms=statistics.median(times),
        solving_time_ms_mean=statistics.fmean(times),
        solving_time_ms_std=statistics.pstdev(times) if len(times) > 1 else 0.0,
        solving_time_ms_min=min(times),
        solving_time_ms_max=max(times),
        repeats=repeats,
        memory_kb=memory_kb,
        expansions=result.expansions,
        generated=result.generated,
        touched=result.touched,
        peak_open=result.peak_open,
        lookahead_iterations=result.lookahead_iterations,
        replans=result.replans,
        optimal_cost=optimal_cost,
        suboptimality=sub,
        solutions=result.solutions,
        extras=dict(result.extras),
    )
    return Measurement(result, metrics)


#: Figures of the full protocol that one run does not have, left out of its metrics.
_PROTOCOL_ONLY = {
    "solving_time_ms_mean",
    "solving_time_ms_std",
    "solving_time_ms_min",
    "solving_time_ms_max",
    "repeats",
    "optimal_cost",
    "suboptimality",
    "status",
}


@dataclass(frozen=True, slots=True)
class PlanOutcome:
    """One checked run of a planner: its status, path, JSON-ready metrics, and how
    each figure was obtained (``measured``: metric name -> method, in words)."""

    status: Status
    path: NDArray[np.int32]
    metrics: dict[str, Any]
    measured: Mapping[str, str] = field(default_factory=dict)


#: How :func:`plan_once` and :func:`plan_paper` obtain each figure, as replies state it.
_CHECKED = "recomputed by the harness from the returned path (every move checked)"
_COUNTED = "reported by the planner's own counters"
ONE_RUN: Mapping[str, str] = {
    "path_cost": _CHECKED,
    "solving_time_ms": "wall time of the one plan() call that produced this path (no warm-up)",
    "memory_kb": "not measured (ask measure_memory, or measure=paper)",
    "expansions": _COUNTED,
}
_MEMORY_RUN = "peak allocation under tracemalloc in one further run of its own"
PAPER_RUNS: Mapping[str, str] = {
    **ONE_RUN,
    "solving_time_ms": "median wall time of plan() over the repeats, after one warm-up call",
    "memory_kb": _MEMORY_RUN,
}


def plan_once(
    planner: Planner,
    problem: Problem,
    params: Any,
    budget: Budget = _NO_LIMITS,
    *,
    memory: bool = False,
) -> PlanOutcome:
    """Run ``planner`` once (no warm-up, no repeats) and measure it, as a plan request does.

    With ``memory``, ``memory_kb`` is measured in one further call of its own, within
    what is left of the budget's time limit; a figure that cannot be had is ``None``.
    """
    started = time.perf_counter_ns()
    measured = measure(planner, problem, params, budget, warmup=False, memory=False)
    metrics = {k: v for k, v in measured.metrics.as_dict().items() if k not in _PROTOCOL_ONLY}
    status = measured.metrics.status
    if memory and status is not Status.BUDGET_EXHAUSTED:
        limit = budget.time_limit_ms
        remaining = None if limit is None else limit - (time.perf_counter_ns() - started) / 1e6
        if remaining is None or remaining > 0:
            memory_budget = Budget(time_limit_ms=remaining, max_expansions=budget.max_expansions)
            metrics["memory_kb"] = _memory_of_same_outcome(planner, problem, params, memory_budget)
    for key, value in list(metrics.items()):
        if isinstance(value, float) and not math.isfinite(value):
            metrics[key] = None
    path = np.ascontiguousarray(measured.result.path, dtype=np.int32)
    how = dict(ONE_RUN)
    if metrics.get("memory_kb") is not None:
        how["memory_kb"] = _MEMORY_RUN
    return PlanOutcome(status, path, metrics, how)


def plan_paper(
    planner: Planner,
    problem: Problem,
    params: Any,
    budget: Budget = _NO_LIMITS,
    *,
    repeats: int = 5,
) -> PlanOutcome:
    """The paper's full protocol (warm-up, ``repeats`` timed runs, a memory run) as one
    request's answer, every call within ``budget`` and all of them within its time limit.

    The protocol stops early when the overall time limit has passed: the figures then
    come from the runs made, and a timed run cut short reports ``budget_exhausted``.
    """
    overall = budget.deadline_ns()
    inner = budget
    if overall is not None:
        deadline = overall  # bound once: the closure must not see a later rebinding
        outer_cancel = budget.cancelled

        def cancelled() -> bool:
            if time.perf_counter_ns() >= deadline:
                return True
            return outer_cancel is not None and outer_cancel()

        inner = Budget(budget.time_limit_ms, budget.max_expansions, cancelled)
    measured = measure(planner, problem, params, inner, repeats=repeats, memory=True)
    metrics = measured.metrics.as_dict()
    metrics.pop("status")
    for key, value in list(metrics.items()):
        if isinstance(value, float) and not math.isfinite(value):
            metrics[key] = None
    path = np.ascontiguousarray(measured.result.path, dtype=np.int32)
    return PlanOutcome(measured.metrics.status, path, metrics, dict(PAPER_RUNS))


def _memory_of_same_outcome(
    planner: Planner, problem: Problem, params: Any, budget: Budget
) -> float | None:
    # A run that ends differently from the timed one measured something else: no figure.
    result, kb = _traced(planner, problem, params, budget)
    return None if result.status is Status.BUDGET_EXHAUSTED else kb

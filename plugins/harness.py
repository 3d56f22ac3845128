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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.allocator import hold_steady
from gridpilot.plugins.contract import (
    Budget,
    Planner,
    PlanResult,
    Problem,
    Solution,
    Status,
    Timed,
)
from gridpilot.plugins.errors import GridpilotError, PlannerFault
from gridpilot.plugins.grid import Movement, moves_cost
from gridpilot.plugins.kernels import workspace
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.plugins.kernels.pathcheck import (
    CUT_CORNER,
    NOT_ADJACENT,
    ON_BLOCKED,
    OUTSIDE,
    check_many,
    check_moves,
)

__all__ = [
    "ACCOUNTED",
    "Metrics",
    "PlanOutcome",
    "measure",
    "path_cost",
    "plan_many",
    "plan_once",
    "plan_paper",
    "validate_path",
]

_NO_LIMITS = Budget()  # frozen, so one shared default is safe
_MODE = {Movement.FOUR: 0, Movement.OCTILE: 1, Movement.OCTILE_CORNER_CUTTING: 2}


def _cell(row: NDArray[np.int64]) -> tuple[int, int]:
    # Plain ints, so messages read "(3, 4)" rather than numpy scalar reprs.
    return int(row[0]), int(row[1])


def _as_path(path: NDArray[np.int64], planner: str) -> NDArray[np.int64]:
    # The path as an array of (x, y) rows, or the planner's fault.
    out: NDArray[np.int64] = np.asarray(path)
    if out.ndim != 2 or out.shape[1] != 2:
        raise PlannerFault(planner, f"path must be a (k, 2) array, got shape {out.shape}")
    return out


def path_cost(problem: Problem, path: NDArray[np.int64], *, planner: str = "?") -> float:
    """Cost of ``path`` under the problem's movement model; :class:`PlannerFault` if illegal.

    Only the moves are checked here; whether the path starts and ends in the right
    place is :func:`validate_path`'s job.
    """
    path = _as_path(path, planner)
    if len(path) == 0:
        return 0.0
    if path.dtype.kind not in "iu":
        raise PlannerFault(planner, f"path must hold integer cells, got dtype {path.dtype}")
    grid = problem.grid
    steps = np.ascontiguousarray(path, dtype=np.int64)
    code, i, n_diag = check_moves(grid.blocked, steps, _MODE[problem.movement])
    if code == OUTSIDE:
        raise PlannerFault(planner, f"path step {i} {_cell(steps[i])} is outside the grid")
    if code == ON_BLOCKED:
        raise PlannerFault(planner, f"path step {i} {_cell(steps[i])} is on a blocked cell")
    if code == NOT_ADJACENT:
        raise PlannerFault(
            planner, f"path moves from {_cell(steps[i])} to {_cell(steps[i + 1])}, not a neighbour"
        )
    if code == CUT_CORNER:
        raise PlannerFault(
            planner, f"path cuts a corner from {_cell(steps[i])} to {_cell(steps[i + 1])}"
        )
    n_moves = len(steps) - 1
    return moves_cost(n_moves - int(n_diag), int(n_diag))


def validate_path(problem: Problem, result: PlanResult, *, planner: str = "?") -> float:
    """Check ``result`` against ``problem``; returns the recomputed path cost (NaN if none)."""
    path = np.asarray(result.path)
    if len(path):
        path = _as_path(path, planner)
    if result.status is Status.FOUND:
        if len(path) == 0:
            raise PlannerFault(planner, "status is found but the path is empty")
        # Plain ints (tolist): a tuple of numpy scalars compares an element at a time.
        if tuple(path[0].tolist()) != tuple(problem.start):
            raise PlannerFault(
                planner, f"path starts at {_cell(path[0])}, not at the start {problem.start}"
            )
        if tuple(path[-1].tolist()) != tuple(problem.goal):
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
        if tuple(path[0].tolist()) != tuple(problem.start):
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
    # One call under tracemalloc: its result and the peak KB it allocated. The
    # kernels allocate their working arrays anew inside fresh(), as on a first call.
    was_tracing = tracemalloc.is_tracing()
    if not was_tracing:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()[0]
        with workspace.fresh():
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
    hold_steady()  # the same allocator state for every planner (plugins.allocator)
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
#: ``memory_kb`` of a planner that accounts for its working arrays (``memory_bytes``).
ACCOUNTED = (
    "bytes of the working arrays the planner's kernel used in this run, by its own "
    "accounting (exact for its numpy arrays; Python objects not counted); no further run"
)
PAPER_RUNS: Mapping[str, str] = {
    **ONE_RUN,
    "solving_time_ms": "median wall time of plan() over the repeats, after one warm-up call",
    "memory_kb": _MEMORY_RUN,
}
#: :data:`ONE_RUN` for a planner that accounts for its memory.
ONE_RUN_ACCOUNTED: Mapping[str, str] = {**ONE_RUN, "memory_kb": ACCOUNTED}
_ONE_RUN_TRACED: Mapping[str, str] = {**ONE_RUN, "memory_kb": _MEMORY_RUN}


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _once_metrics(result: PlanResult, cost: float, ms: float) -> dict[str, Any]:
    # The keys of Metrics.as_dict() less the protocol-only ones, in the same order.
    return {
        "path_cost": _finite(cost),
        "path_length": len(result.path),
        "solving_time_ms": ms,
        "memory_kb": None if result.memory_bytes is None else result.memory_bytes / 1024.0,
        "expansions": result.expansions,
        "generated": result.generated,
        "touched": result.touched,
        "peak_open": result.peak_open,
        "lookahead_iterations": result.lookahead_iterations,
        "replans": result.replans,
        "solutions": [
            {
                "epsilon": x.epsilon,
                "cost": _finite(x.cost),
                "elapsed_ms": x.elapsed_ms,
                "expansions": x.expansions,
            }
            for x in result.solutions
        ],
        "extras": {k: _finite(v) for k, v in result.extras.items()},
    }


def plan_once(
    planner: Planner,
    problem: Problem,
    params: Any,
    budget: Budget = _NO_LIMITS,
    *,
    memory: bool = False,
    checked: bool = False,
) -> PlanOutcome:
    """Run ``planner`` once (no warm-up, no repeats) and measure it, as a plan request does.

    ``memory_kb`` is the planner's own accounting of its working arrays when it keeps
    one (``PlanResult.memory_bytes``: no further run). Otherwise, with ``memory``,
    it is measured under tracemalloc in one further call of its own, within what is
    left of the budget's time limit; a figure that cannot be had is ``None``.
    ``checked`` says ``problem.check()`` has passed already (a batch checks once).
    """
    started = time.perf_counter_ns()
    if not checked:
        problem.check()
    name = getattr(planner, "name", type(planner).__name__)
    result, ms = _timed(planner, problem, params, budget)
    if not isinstance(result, PlanResult):
        raise PlannerFault(name, f"plan() returned {type(result).__name__}, not a PlanResult")
    cost = validate_path(problem, result, planner=name)
    metrics = _once_metrics(result, cost, ms)
    status = result.status
    path = np.ascontiguousarray(result.path, dtype=np.int32)
    if result.memory_bytes is not None:
        return PlanOutcome(status, path, metrics, ONE_RUN_ACCOUNTED)
    how = ONE_RUN
    if memory and status is not Status.BUDGET_EXHAUSTED:
        limit = budget.time_limit_ms
        remaining = None if limit is None else limit - (time.perf_counter_ns() - started) / 1e6
        if remaining is None or remaining > 0:
            memory_budget = Budget(time_limit_ms=remaining, max_expansions=budget.max_expansions)
            metrics["memory_kb"] = _memory_of_same_outcome(planner, problem, params, memory_budget)
            if metrics["memory_kb"] is not None:
                how = _ONE_RUN_TRACED
    return PlanOutcome(status, path, metrics, dict(how))


def plan_many(
    planner: Planner,
    problems: Sequence[Problem],
    params: Any,
    budget: Budget = _NO_LIMITS,
    *,
    deadline_ns: int | None = None,
) -> list[PlanOutcome | GridpilotError]:
    """Many problems for one planner (:meth:`Planner.plan_many`), each checked and
    measured as :func:`plan_once` does; a query's typed error takes its place (a
    :class:`PlannerFault` too: an illegal path fails its query alone).

    Each query has ``budget`` of its own; ``deadline_ns`` (absolute
    ``perf_counter_ns``) bounds them all. ``solving_time_ms`` is the wall time the
    planner's batch path took for that query (``measured`` says what was timed).
    The paths' moves are checked in one compiled pass over all of them.
    """
    name = getattr(planner, "name", type(planner).__name__)
    answers = planner.plan_many(problems, params, budget, deadline_ns)
    costs = _checked_costs(problems, answers, name)
    out: list[PlanOutcome | GridpilotError] = []
    how_of: dict[tuple[str, bool], dict[str, str]] = {}
    for answer, cost in zip(answers, costs, strict=True):
        if not isinstance(answer, Timed):
            out.append(answer)
            continue
        if isinstance(cost, GridpilotError):
            out.append(cost)
            continue
        result = answer.result
        accounted = result.memory_bytes is not None
        how = how_of.get((answer.clock, accounted))
        if how is None:
            how = dict(ONE_RUN_ACCOUNTED if accounted else ONE_RUN)
            how["solving_time_ms"] = f"wall time of {answer.clock} (no warm-up)"
            how_of[answer.clock, accounted] = how
        path = np.ascontiguousarray(result.path, dtype=np.int32)
        metrics = _once_metrics(result, cost, answer.elapsed_ms)
        out.append(PlanOutcome(result.status, path, metrics, how))
    return out


def _checked_costs(
    problems: Sequence[Problem], answers: Sequence[Timed | GridpilotError], planner: str
) -> list[float | GridpilotError]:
    # validate_path for each answer; the found paths of one grid checked in one pass
    # (moves and endpoints), the rest, and any path that fails, one by one (for the
    # fault's message).
    costs: list[float | GridpilotError | None] = [None] * len(answers)
    found: list[int] = []
    for i, answer in enumerate(answers):
        if not isinstance(answer, Timed):
            costs[i] = math.nan
            continue
        result = answer.result
        if not isinstance(result, PlanResult):
            kind = type(result).__name__
            costs[i] = PlannerFault(planner, f"plan() returned {kind}, not a PlanResult")
            continue
        path = result.path
        if (
            result.status is Status.FOUND
            and isinstance(path, np.ndarray)
            and path.ndim == 2
            and path.shape[1] == 2
            and len(path)
            and path.dtype.kind in "iu"
            and problems[i].grid is problems[0].grid
            and problems[i].movement is problems[0].movement
        ):
            found.append(i)
    if found:
        paths = [cast(Timed, answers[i]).result.path for i in found]
        lengths = np.fromiter((len(p) for p in paths), dtype=np.int64, count=len(paths))
        path_at = np.zeros(len(paths) + 1, dtype=np.int64)
        np.cumsum(lengths, out=path_at[1:])
        flat = np.ascontiguousarray(np.concatenate(paths), dtype=np.int64)
        first = problems[found[0]]
        rows = check_many(first.grid.blocked, flat, path_at, _MODE[first.movement])
        ends = np.array([problems[i].start + problems[i].goal for i in found], dtype=np.int64)
        ok = (
            (rows[:, 0] == 0)
            & (flat[path_at[:-1]] == ends[:, :2]).all(axis=1)
            & (flat[path_at[1:] - 1] == ends[:, 2:]).all(axis=1)
        )
        for j, i in enumerate(found):
            if ok[j]:
                diagonals = int(rows[j, 2])
                costs[i] = moves_cost(int(lengths[j]) - 1 - diagonals, diagonals)
    for i, answer in enumerate(answers):
        if costs[i] is None:
            assert isinstance(answer, Timed)
            try:
                costs[i] = validate_path(problems[i], answer.result, planner=planner)
            except GridpilotError as exc:
                costs[i] = exc
    return [c for c in costs if c is not None]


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

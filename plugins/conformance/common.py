"""The checks every planner gets, whatever its family (metadata, parameters, results,
legal paths, reachability, endpoint errors, budgets, concurrency)."""

from __future__ import annotations

import math
import re
import threading
import time
from typing import Any

import numpy as np
import pydantic

from gridpilot.plugins.conformance.cases import (
    BIG,
    HAND_MADE,
    Case,
    big_grid,
    make_case,
    solvable_cases,
    text_grid,
    unreachable_cases,
)
from gridpilot.plugins.conformance.families import check_guarantee
from gridpilot.plugins.conformance.runner import (
    SuiteOptions,
    Tripwire,
    call,
    declared_heuristics,
    declared_movements,
    fail,
    params,
    solve_all,
    validated_cost,
)
from gridpilot.plugins.contract import Budget, Family, Planner, PlanResult, Problem, Status
from gridpilot.plugins.errors import (
    BadParametersError,
    BlockedEndpointError,
    EndpointError,
    OutOfBoundsError,
)
from gridpilot.plugins.grid import Grid, Movement

__all__ = [
    "check_blocked_endpoints",
    "check_budget_max_expansions",
    "check_budget_time_limit",
    "check_concurrent_calls",
    "check_endpoints",
    "check_legal_paths",
    "check_metadata",
    "check_no_path_closed_room",
    "check_no_path_walled_off",
    "check_out_of_bounds_endpoints",
    "check_params_defaults",
    "check_params_rejected",
    "check_result_types",
    "check_start_is_goal",
]

_COUNTERS = ("expansions", "generated", "touched", "peak_open", "lookahead_iterations", "replans")


def check_metadata(planner: Planner, opts: SuiteOptions) -> None:
    """``name`` a short lower-case id; ``version``, one-line ``description`` and ``family`` set."""
    name = getattr(planner, "name", None)
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        fail(f"name {name!r} must be a short lower-case id ([a-z][a-z0-9_]*)")
    if not isinstance(planner.version, str) or not planner.version:
        fail(f"version must be a non-empty string, got {planner.version!r}")
    if not isinstance(planner.description, str) or not planner.description.strip():
        fail("description must be a one-line summary, got an empty one")
    if "\n" in planner.description:
        fail("description must fit on one line")
    if not isinstance(planner.family, Family):
        fail(f"family must be a plugins.contract.Family, got {planner.family!r}")


def check_params_defaults(planner: Planner, opts: SuiteOptions) -> None:
    """``Params()`` validates, equals ``parse_params({})``, survives a JSON round trip."""
    if not (isinstance(planner.Params, type) and issubclass(planner.Params, pydantic.BaseModel)):
        fail("Params must be a pydantic model")
    defaults = planner.Params()
    parsed = planner.parse_params({})
    if parsed != defaults:
        fail(f"parse_params({{}}) gives {parsed!r}, not the defaults {defaults!r}")
    dumped = defaults.model_dump(mode="json")
    if planner.parse_params(dumped) != defaults:
        fail(f"the defaults do not survive a JSON round trip: {dumped!r}")
    params(planner, opts)  # the suite's own overrides must validate too


def check_params_rejected(planner: Planner, opts: SuiteOptions) -> None:
    """An unknown key and a wrongly typed value each raise ``BadParametersError``."""
    attempts: list[dict[str, Any]] = [{"no_such_parameter_xyz": 1}]
    for name, info in planner.Params.model_fields.items():
        if info.annotation in (int, float, bool):
            attempts.append({name: "not a number"})
    for raw in attempts:
        try:
            planner.parse_params(raw)
        except BadParametersError as exc:
            if exc.planner != planner.name or not exc.errors:
                fail(f"BadParametersError for {raw!r} lacks the planner name or field errors")
            continue
        fail(f"parse_params({raw!r}) was accepted; expected BadParametersError")


def check_result_types(planner: Planner, opts: SuiteOptions) -> None:
    """A ``PlanResult`` with a ``Status``, a ``(k, 2)`` integer path, non-negative counters."""
    for case, result in solve_all(planner, opts):
        if not isinstance(result.status, Status):
            fail(f"{case.name}: status {result.status!r} is not a Status")
        path = result.path
        if not isinstance(path, np.ndarray) or path.ndim != 2 or path.shape[1] != 2:
            fail(f"{case.name}: path must be a (k, 2) numpy array, got {type(path).__name__}")
        if not np.issubdtype(path.dtype, np.integer):
            fail(f"{case.name}: path dtype is {path.dtype}, expected an integer type")
        for counter in _COUNTERS:
            value = getattr(result, counter)
            if not isinstance(value, int | np.integer) or value < 0:
                fail(f"{case.name}: {counter} = {value!r}, expected a non-negative int")


def check_legal_paths(planner: Planner, opts: SuiteOptions) -> None:
    """Every path passes the harness validator; a ``no_path`` claim is re-checked."""
    for case, result in solve_all(planner, opts):
        validated_cost(case, result, planner)


def check_endpoints(planner: Planner, opts: SuiteOptions) -> None:
    """Paths run start to goal; ``found`` exactly when the reference reaches the goal."""
    for case, result in solve_all(planner, opts):
        reachable = math.isfinite(case.optimum)
        if result.status is Status.BUDGET_EXHAUSTED:
            fail(f"{case.name}: budget_exhausted without any budget")
        if reachable and result.status is not Status.FOUND:
            fail(f"{case.name}: goal reachable (cost {case.optimum:.6g}), status {result.status}")
        if not reachable and result.status is not Status.NO_PATH:
            fail(f"{case.name}: the goal is unreachable but status is {result.status}")
        if result.status is Status.FOUND:
            first, last = tuple(result.path[0]), tuple(result.path[-1])
            if first != case.problem.start or last != case.problem.goal:
                want = (case.problem.start, case.problem.goal)
                fail(f"{case.name}: path runs {first} -> {last}, expected {want[0]} -> {want[1]}")


def check_start_is_goal(planner: Planner, opts: SuiteOptions) -> None:
    """start == goal gives ``found``, the one-cell path and cost 0."""
    values = params(planner, opts)
    grids = [("1x1", Grid.empty(1, 1), (0, 0)), ("open", text_grid(HAND_MADE[0][1]), (3, 2))]
    grids.append(("maze", text_grid(HAND_MADE[8][1]), (4, 4)))
    for movement in declared_movements(planner):
        for name, grid, cell in grids:
            case = make_case(f"{name}-start-is-goal", grid, cell, cell, movement)
            result = call(planner, case.problem, values, Budget(), opts, case.name)
            if result.status is not Status.FOUND:
                fail(f"{case.name}: status {result.status}, expected found")
            if result.path.tolist() != [list(cell)]:
                fail(f"{case.name}: path {result.path.tolist()}, expected [{list(cell)}]")
            if validated_cost(case, result, planner) != 0.0:
                fail(f"{case.name}: cost is not 0")


def _check_no_path(planner: Planner, opts: SuiteOptions, kind: str) -> None:
    values = params(planner, opts)
    for case in unreachable_cases(kind, declared_movements(planner)):
        assert math.isinf(case.optimum), case.name  # the suite's own grids must be sealed
        result = call(planner, case.problem, values, Budget(), opts, case.name)
        if result.status is not Status.NO_PATH:
            fail(f"{case.name}: goal is unreachable but status is {result.status}")
        validated_cost(case, result, planner)


def check_no_path_walled_off(planner: Planner, opts: SuiteOptions) -> None:
    """A wall across the grid gives ``no_path``."""
    _check_no_path(planner, opts, "walled_off")


def check_no_path_closed_room(planner: Planner, opts: SuiteOptions) -> None:
    """A sealed room (also one leaking only by a forbidden diagonal) gives ``no_path``."""
    _check_no_path(planner, opts, "closed_room")


def _expect_endpoint_error(
    planner: Planner, opts: SuiteOptions, problem: Problem, error: type[EndpointError], which: str
) -> None:
    values = params(planner, opts)
    what = f"{which} {problem.start if which == 'start' else problem.goal} on {problem.grid!r}"
    for budget_kind in ("unlimited", "zero expansions"):
        tripwire = Tripwire()
        budget = Budget(
            max_expansions=0 if budget_kind != "unlimited" else None, cancelled=tripwire
        )
        try:
            result = call(planner, problem, values, budget, opts, what)
        except error as exc:
            if exc.which != which:
                fail(f"{what}: {error.__name__} names {exc.which!r}, expected {which!r}")
        except Exception as exc:
            got = f"{type(exc).__name__}: {exc}"
            fail(f"{what} ({budget_kind} budget): raised {got}; expected {error.__name__}")
        else:
            fail(f"{what} ({budget_kind} budget): got {result.status}; expected {error.__name__}")
        if tripwire.polled:
            fail(f"{what}: the planner polled Budget.cancelled before checking its endpoints")


def check_out_of_bounds_endpoints(planner: Planner, opts: SuiteOptions) -> None:
    """``OutOfBoundsError`` naming the endpoint, before any search or budget poll."""
    grid = text_grid(HAND_MADE[0][1])  # 8 x 6
    outside = [(-1, 0), (0, -1), (8, 0), (0, 6), (8, 6), (-5, 100)]
    for cell in outside:
        _expect_endpoint_error(
            planner, opts, Problem(grid, cell, (1, 1)), OutOfBoundsError, "start"
        )
        _expect_endpoint_error(
            planner, opts, Problem(grid, (1, 1), cell), OutOfBoundsError, "goal"
        )


def check_blocked_endpoints(planner: Planner, opts: SuiteOptions) -> None:
    """``BlockedEndpointError`` naming the endpoint, before any search or budget poll."""
    grid = text_grid(HAND_MADE[5][1])  # wall_gap: (4, 0) is blocked
    _expect_endpoint_error(
        planner, opts, Problem(grid, (4, 0), (0, 0)), BlockedEndpointError, "start"
    )
    _expect_endpoint_error(
        planner, opts, Problem(grid, (0, 0), (4, 1)), BlockedEndpointError, "goal"
    )
    _expect_endpoint_error(
        planner, opts, Problem(grid, (4, 2), (4, 2)), BlockedEndpointError, "start"
    )


def check_budget_max_expansions(planner: Planner, opts: SuiteOptions) -> None:
    """``max_expansions=1`` on a big grid: no more expansions, no false ``no_path``."""
    values = params(planner, opts)
    problem = Problem(big_grid(), (0, 0), (BIG - 1, BIG - 1))
    case = Case("big-grid/max_expansions=1", problem, math.nan)
    result = call(planner, problem, values, Budget(max_expansions=1), opts, case.name)
    if result.status is Status.NO_PATH:
        fail(f"{case.name}: no_path claimed after at most one expansion; the goal is reachable")
    validated_cost(case, result, planner)  # a found path must be legal; a partial trajectory too
    if result.expansions > 1:
        fail(f"{case.name}: reported {result.expansions} expansions, over the limit of 1")


def check_budget_time_limit(planner: Planner, opts: SuiteOptions) -> None:
    """A 2 ms limit on a big grid returns within ``time_slack_ms`` (best of three)."""
    values = params(planner, opts)
    grid = big_grid()
    limit_ms = 2.0
    warm = Problem(Grid.empty(4, 4), (0, 0), (3, 3))
    call(planner, warm, values, Budget(), opts, "warm-up")  # compilation stays out
    for goal in ((BIG - 1, BIG - 1), (BIG // 2, BIG - 10)):
        problem = Problem(grid, (0, 0), goal)
        case = Case(f"big-grid/time_limit_ms={limit_ms:g}/goal={goal}", problem, math.nan)
        # Load on the machine only ever adds time, so the fastest of a few attempts
        # is the fair figure; a planner that ignores the limit is slow every time.
        times: list[float] = []
        for _ in range(3):
            t0 = time.perf_counter()
            budget = Budget(time_limit_ms=limit_ms)
            result = call(planner, problem, values, budget, opts, case.name)
            times.append((time.perf_counter() - t0) * 1e3)
            if result.status is Status.NO_PATH:
                fail(f"{case.name}: no_path claimed but the goal is reachable")
            validated_cost(case, result, planner)
            if times[-1] <= limit_ms + opts.time_slack_ms:
                break
        else:
            shown = ", ".join(f"{t:.1f}" for t in times)
            fail(f"{case.name}: returned after {shown} ms (slack {opts.time_slack_ms:g} ms)")


def check_concurrent_calls(planner: Planner, opts: SuiteOptions) -> None:
    """One instance answers several threads at once, each answer right for its problem."""
    values = params(planner, opts)
    movements, heuristics = declared_movements(planner), declared_heuristics(planner)
    drawn = solvable_cases(movements, heuristics, random_cases=opts.random_cases, seed=opts.seed)
    cases = [c for c in drawn if "random" in c.name][:12]
    cases += unreachable_cases("closed_room", (Movement.OCTILE,))[:2]
    threads = 4
    barrier = threading.Barrier(threads)
    failures: list[str] = []
    results: dict[tuple[int, int], PlanResult] = {}

    def worker(t: int) -> None:
        try:
            barrier.wait(timeout=opts.call_timeout_s)
            # Each thread walks the cases in its own order so different problems overlap.
            order = cases[t:] + cases[:t]
            for round_ in range(2):
                for case in order:
                    idx = cases.index(case)
                    results[(t * 2 + round_, idx)] = planner.plan(case.problem, values, Budget())
        except BaseException as exc:
            failures.append(f"thread {t}: {type(exc).__name__}: {exc}")

    pool = [threading.Thread(target=worker, args=(t,), daemon=True) for t in range(threads)]
    for th in pool:
        th.start()
    for th in pool:
        th.join(opts.call_timeout_s * len(cases))
        if th.is_alive():
            fail("a thread did not finish its plan() calls in time")
    if failures:
        fail("; ".join(failures))
    for (_, idx), result in sorted(results.items()):
        case = cases[idx]
        if result.status is not (Status.FOUND if math.isfinite(case.optimum) else Status.NO_PATH):
            fail(f"{case.name} (concurrent): status {result.status}")
        try:
            check_guarantee(planner, opts, case, result, values)
        except AssertionError as exc:
            raise AssertionError(f"under concurrent calls: {exc}") from None

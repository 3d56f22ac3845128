"""The family checks: each family's guarantee, checked against the reference optimum
(optimal and incremental: equal; bounded: within the bound; anytime: improving
solutions within their epsilon; real-time: a legal trajectory within the lookahead;
sessions: replans equal to a fresh reference on the changed grid)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gridpilot.plugins.capabilities import ParamRole, SessionKind, param_roles
from gridpilot.plugins.conformance.cases import Case, make_case
from gridpilot.plugins.conformance.runner import (
    TOLERANCE,
    SuiteOptions,
    close,
    declared_movements,
    fail,
    params,
    role_value,
    solve_all,
    validated_cost,
)
from gridpilot.plugins.contract import CellChange, Planner, PlanResult, Problem, Status
from gridpilot.plugins.grid import Cell, Grid

__all__ = [
    "check_anytime_solutions",
    "check_bounded_cost",
    "check_guarantee",
    "check_incremental_sessions",
    "check_optimal_cost",
    "check_real_time_trajectory",
]


def check_guarantee(
    planner: Planner, opts: SuiteOptions, case: Case, result: PlanResult, values: Any
) -> None:
    """The family's promise for one answered case (reachability already agreed)."""
    cost = validated_cost(case, result, planner)
    if result.status is not Status.FOUND:
        return
    opt = case.optimum
    if opts.optimal and not close(cost, opt):
        fail(f"{case.name}: cost {cost!r} but the optimum is {opt!r}")
    if cost < opt - TOLERANCE * max(1.0, opt):
        fail(f"{case.name}: cost {cost!r} is below the optimum {opt!r}: reference disagrees")
    if opts.bounded:
        bound = result.extras.get("bound")
        if bound is None:
            bound = role_value(planner, values, ParamRole.WEIGHT)
        if bound is None:
            fail(
                f"{case.name}: no bound: report extras['bound'] or declare the bound "
                "parameter with role(ParamRole.WEIGHT)"
            )
        if cost > bound * opt + TOLERANCE * max(1.0, opt):
            fail(f"{case.name}: cost {cost!r} exceeds bound {bound!r} * optimum {opt!r}")
    if opts.anytime:
        _check_anytime(case, result, cost)
    if opts.real_time:
        _check_real_time(planner, case, result, values)


def _check_anytime(case: Case, result: PlanResult, cost: float) -> None:
    opt, slack = case.optimum, TOLERANCE * max(1.0, case.optimum)
    solutions = result.solutions
    if not solutions:
        fail(f"{case.name}: status found but result.solutions is empty")
    for i, s in enumerate(solutions):
        if s.cost > s.epsilon * opt + slack:
            fail(f"{case.name}: solution {i} cost {s.cost!r} > {s.epsilon!r} * optimum {opt!r}")
        if i and s.epsilon > solutions[i - 1].epsilon:
            fail(f"{case.name}: epsilon rises from {solutions[i - 1].epsilon!r} to {s.epsilon!r}")
        if i and s.cost > solutions[i - 1].cost + slack:
            fail(f"{case.name}: solution cost rises from {solutions[i - 1].cost!r} to {s.cost!r}")
    last = solutions[-1]
    if not close(cost, last.cost):
        fail(f"{case.name}: the path costs {cost!r} but the last solution claims {last.cost!r}")
    if last.epsilon == 1.0 and not close(last.cost, opt):
        fail(f"{case.name}: last epsilon is 1.0 but cost {last.cost!r} != optimum {opt!r}")
    bound = result.extras.get("bound")
    if bound is not None:
        if bound < 1.0 - TOLERANCE:
            fail(f"{case.name}: extras['bound'] {bound!r} is below 1")
        if cost > bound * opt + slack:
            fail(f"{case.name}: cost {cost!r} > extras['bound'] {bound!r} * optimum {opt!r}")


def _check_real_time(planner: Planner, case: Case, result: PlanResult, values: Any) -> None:
    if case.problem.start != case.problem.goal and result.lookahead_iterations < 1:
        fail(f"{case.name}: lookahead_iterations is {result.lookahead_iterations}, expected >= 1")
    lookahead = role_value(planner, values, ParamRole.LOOKAHEAD)
    if lookahead is None:
        fail("no lookahead parameter: declare it with role(ParamRole.LOOKAHEAD)")
    most = result.extras.get("max_iteration_expansions")
    if most is not None and most > lookahead:
        fail(f"{case.name}: an iteration expanded {most:g} states, lookahead is {lookahead:g}")
    if result.expansions > result.lookahead_iterations * lookahead:
        fail(
            f"{case.name}: {result.expansions} expansions in {result.lookahead_iterations} "
            f"iterations exceed the lookahead {lookahead:g} per iteration"
        )
    ms = result.extras.get("max_iteration_ms")
    if ms is not None and not (ms >= 0.0 and math.isfinite(ms)):
        fail(f"{case.name}: extras['max_iteration_ms'] is {ms!r}")


def check_optimal_cost(planner: Planner, opts: SuiteOptions) -> None:
    """The family's cost promise on every solvable case (optimal, bounded, anytime)."""
    values = params(planner, opts)
    for case, result in solve_all(planner, opts, values):
        check_guarantee(planner, opts, case, result, values)


check_bounded_cost = check_optimal_cost  # the same walk; the flags decide what is asserted
check_anytime_solutions = check_optimal_cost


def check_real_time_trajectory(planner: Planner, opts: SuiteOptions) -> None:
    """A legal trajectory, iterations within the lookahead: default and a small lookahead."""
    default = params(planner, opts)
    field = param_roles(planner.Params).get(ParamRole.LOOKAHEAD)
    if field is None:
        fail("no lookahead parameter: declare it with role(ParamRole.LOOKAHEAD)")
    small = params(planner, opts, **{field: 4})
    for values in (default, small):
        for case, result in solve_all(planner, opts, values):
            if math.isfinite(case.optimum) and result.status is not Status.FOUND:
                fail(f"{case.name} ({field}={getattr(values, field)}): status {result.status}")
            check_guarantee(planner, opts, case, result, values)


def _session_step(
    rng: np.random.Generator, grid: Grid, start: Cell, goal: Cell, path: list[list[int]]
) -> tuple[list[CellChange], Cell | None]:
    """A few random cell toggles (never the endpoints) and maybe a start moved along the path."""
    new_start: Cell | None = None
    if len(path) > 2 and rng.random() < 0.6:
        step = int(rng.integers(1, min(4, len(path) - 1)))
        new_start = (int(path[step][0]), int(path[step][1]))
    keep = {start, goal} | ({new_start} if new_start else set())
    changes: list[CellChange] = []
    seen: set[Cell] = set()
    for _ in range(int(rng.integers(1, 5))):
        cell = (int(rng.integers(grid.width)), int(rng.integers(grid.height)))
        if path and rng.random() < 0.5:
            px, py = path[int(rng.integers(len(path)))]
            cell = (int(px), int(py))  # on the current path: forces real replanning
        if cell in keep or cell in seen:
            continue
        seen.add(cell)
        changes.append(CellChange(cell, not bool(grid.blocked[cell[1], cell[0]])))
    return changes, new_start


def check_incremental_sessions(planner: Planner, opts: SuiteOptions) -> None:
    """Replans after cell changes (and start moves, if declared) match a fresh reference."""
    values = params(planner, opts)
    moves_start = planner.capabilities.session is SessionKind.MOVING_START
    movements = declared_movements(planner)
    for seed in range(6):
        rng = np.random.default_rng([opts.seed, 7, seed])
        movement = movements[seed % len(movements)]
        side = 12 + 4 * seed
        blocked = rng.random((side, side)) < 0.2
        blocked[0, 0] = blocked[-1, -1] = False
        grid, start, goal = Grid(blocked), (0, 0), (side - 1, side - 1)
        session = planner.open_session(Problem(grid, start, goal, movement=movement), values)
        result = session.replan()
        label = f"session{seed}/initial"
        _check_session_result(planner, opts, make_case(label, grid, start, goal, movement), result)
        for step in range(8):
            changes, new_start = _session_step(rng, grid, start, goal, result.path.tolist())
            if not moves_start:
                new_start = None
            grid = grid.with_cells({c.cell: c.blocked for c in changes})
            start = new_start or start
            label = f"session{seed}/step{step}"
            try:
                result = session.replan(changes=changes, start=new_start)
            except Exception as exc:
                what = f"{len(changes)} cell changes" + (
                    f", start -> {new_start}" if new_start else ""
                )
                raise AssertionError(
                    f"{label} ({side}x{side}, {movement.value}, {what}): replan raised "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            case = make_case(label, grid, start, goal, movement)
            if session.problem.grid != grid or tuple(session.problem.start) != start:
                fail(f"{label}: session.problem does not reflect the changes and start applied")
            if result.replans < 1:
                fail(f"{label}: replan() reports replans = {result.replans}, expected >= 1")
            _check_session_result(planner, opts, case, result)


def _check_session_result(
    planner: Planner, opts: SuiteOptions, case: Case, result: PlanResult
) -> None:
    want = Status.FOUND if math.isfinite(case.optimum) else Status.NO_PATH
    if result.status is not want:
        fail(f"{case.name}: status {result.status}, the fresh reference says {want}")
    cost = validated_cost(case, result, planner)
    if want is Status.FOUND and not close(cost, case.optimum):
        fail(f"{case.name}: replanned cost {cost!r}, a fresh reference gives {case.optimum!r}")

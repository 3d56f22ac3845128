"""The navigation loop: observe, update the belief, replan when needed, one move.

:func:`run_episode` drives any installed planner (see
:mod:`gridpilot.plugins.dynamic.drivers`) from the start until the goal is reached,
proved unreachable, given up on, or a limit ends it. Step ``i`` is: the world
changes (``world_changes``), the agent senses (``observed``: the cells whose belief
changed), the planner decides (``planning_ms``, ``expansions``), the agent takes one
move (or waits one move in place). ``trajectory[i]`` is the agent's cell at step
``i``, start first; ``moves[i]`` describes step ``i``.

Statuses are sound: ``unreachable`` is only said when the goal is unreachable in
truth for good (unknown terrain under the freespace assumption, once the prior's
unverified obstacles are ruled out; or a scripted world with no event left).
Where the world may still change the agent waits up to ``wait_moves`` moves and
then ``gave_up``. ``max_moves`` or the time limit ends it ``budget_exhausted``.

The optimum (``optimal_cost``) is the omniscient one on the *initial* true map: for
unknown terrain (the truth never changes) it is the cost of the best path; in a
changing world it is the same reference, which the agent may beat or miss through
no fault of its own (``cost_ratio`` then compares against that reference).
Per-move figures cover every step, 0 ms where the agent only followed its plan.
"""

from __future__ import annotations

import gc
import itertools
import math
import time
import tracemalloc
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from gridpilot.plugins.allocator import hold_steady
from gridpilot.plugins.contract import Budget, CellChange, Planner, Problem, Status
from gridpilot.plugins.dynamic.drivers import driver_for
from gridpilot.plugins.dynamic.spec import EpisodeKind, EpisodeSpec
from gridpilot.plugins.dynamic.world import Belief, EventScript, RandomToggles, World
from gridpilot.plugins.errors import PlannerFault
from gridpilot.plugins.grid import SQRT2, Cell, Grid, Movement

__all__ = ["EpisodeMetrics", "EpisodeResult", "EpisodeStatus", "MoveRecord", "run_episode"]


_DEFAULT_SPEC = EpisodeSpec()
_NO_LIMITS = Budget()
_WARMUP_GRID = Grid(np.array([[0, 0, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 0, 0]], dtype=bool))


class EpisodeStatus(StrEnum):
    """How an episode ended."""

    REACHED = "reached"
    UNREACHABLE = "unreachable"  #: proved unreachable in truth, for good
    GAVE_UP = "gave_up"  #: unreachable now, the world may change, waiting ran out
    BUDGET_EXHAUSTED = "budget_exhausted"  #: max_moves, the time limit, or a planner's budget


def _changes_json(changes: tuple[CellChange, ...]) -> list[list[int | bool]]:
    return [[c.cell[0], c.cell[1], c.blocked] for c in changes]


@dataclass(frozen=True, slots=True)
class MoveRecord:
    """One step of an episode (see the module docstring)."""

    move: int
    cell: Cell
    observed: tuple[CellChange, ...]
    world_changes: tuple[CellChange, ...]
    replanned: bool
    planning_ms: float
    expansions: int

    def to_json(self) -> dict[str, Any]:
        return {
            "move": self.move,
            "cell": [self.cell[0], self.cell[1]],
            "observed": _changes_json(self.observed),
            "world_changes": _changes_json(self.world_changes),
            "replanned": self.replanned,
            "planning_ms": self.planning_ms,
            "expansions": self.expansions,
        }


@dataclass(frozen=True, slots=True)
class EpisodeMetrics:
    """An episode's figures; ``None`` where a figure does not exist or was not asked."""

    moves: int
    traversed_cost: float
    optimal_cost: float | None
    cost_ratio: float | None
    total_planning_ms: float
    max_move_planning_ms: float
    p95_move_planning_ms: float
    replans: int
    expansions: int
    peak_memory_kb: float | None

    def to_json(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__slots__}


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """A whole episode; :meth:`to_json` is the navigation reply (without ``selection``)."""

    status: EpisodeStatus
    planner: str
    trajectory: tuple[Cell, ...]
    moves: tuple[MoveRecord, ...]
    metrics: EpisodeMetrics

    def to_json(self) -> dict[str, Any]:
        return {
            "status": str(self.status),
            "planner": self.planner,
            "trajectory": [[x, y] for x, y in self.trajectory],
            "moves": [m.to_json() for m in self.moves],
            "metrics": self.metrics.to_json(),
        }


def _move_cost(a: Cell, b: Cell) -> float:
    return SQRT2 if a[0] != b[0] and a[1] != b[1] else (0.0 if a == b else 1.0)


def _legal(blocked: Any, a: Cell, b: Cell, movement: Movement) -> bool:
    height, width = blocked.shape
    dx, dy = b[0] - a[0], b[1] - a[1]
    if max(abs(dx), abs(dy)) != 1 or not (0 <= b[0] < width and 0 <= b[1] < height):
        return False
    if blocked[b[1], b[0]]:
        return False
    if dx and dy:
        if movement is Movement.FOUR:
            return False
        if movement is Movement.OCTILE and (blocked[a[1], b[0]] or blocked[b[1], a[0]]):
            return False
    return True


def _optimum(problem: Problem) -> float | None:
    from gridpilot.plugins.builtin.astar import AStarPlanner  # the reference, not the agent
    from gridpilot.plugins.harness import path_cost

    planner = AStarPlanner()
    result = planner.plan(problem, planner.Params(), Budget())
    return (
        path_cost(problem, result.path, planner="astar") if result.status is Status.FOUND else None
    )


def run_episode(
    planner: Planner,
    problem: Problem,
    spec: EpisodeSpec = _DEFAULT_SPEC,
    *,
    params: Any = None,
    prior: Grid | None = None,
    budget: Budget = _NO_LIMITS,
    memory: bool = False,
    optimum: bool = True,
    warmup: bool = True,
    cpu_time: bool = False,
) -> EpisodeResult:
    """Run one navigation episode of ``planner`` on ``problem.grid`` (the truth).

    Parameters
    ----------
    planner, params
        The agent's planner and its parsed parameters (default: its defaults).
    problem
        The true map, start, goal, movement and heuristic; checked first.
    spec
        The episode's kind, sensor, change process and limits.
    prior
        Unknown terrain: the map the agent starts with (default: all free).
    budget
        ``time_limit_ms`` for the whole episode; ``max_expansions`` per planner call.
    memory
        Also run the episode again under tracemalloc for ``peak_memory_kb`` (a run of
        its own: tracing slows the timed one down).
    optimum
        Compute ``optimal_cost`` (an A* on the initial true map, untimed).
    cpu_time
        Time planning with this thread's CPU time (``thread_time_ns``) instead of
        wall time: on a shared machine, preemption by other processes then stays
        out of the per-move figures (the benchmark's choice).
    warmup
        First run an untimed episode on a tiny map, so that JIT compilation (or
        loading numba's cache) stays out of the first move's planning time.

    Raises
    ------
    InputError
        Blocked or out-of-bounds endpoints, bad events, a prior of another size.
    PlannerFault
        The planner proposed an illegal move.
    """
    problem.check()
    if params is None:
        params = planner.parse_params({})
    if warmup:
        # An obstacle in view, so that the change-handling kernels are compiled too.
        tiny = Problem(_WARMUP_GRID, (0, 1), (4, 1), problem.movement, problem.heuristic)
        for kind in (EpisodeKind.UNKNOWN, EpisodeKind.CHANGES):
            spec_ = EpisodeSpec(kind=kind, sensor_radius=1, changes={"cells": 1, "every": 1})
            _run(planner, params, tiny, spec_, None, budget)
    # Collector pauses of the loop's own allocations would land in whichever
    # planning call they interrupt: the timed run goes without the cyclic collector.
    hold_steady()  # every planner on the same allocator (plugins.allocator)
    enabled = gc.isenabled()
    gc.disable()
    try:
        result = _run(planner, params, problem, spec, prior, budget, cpu_time)
    finally:
        if enabled:
            gc.enable()
    peak = None
    if memory:
        tracemalloc.start()
        try:
            again = _run(planner, params, problem, spec, prior, budget, cpu_time)
            peak = tracemalloc.get_traced_memory()[1] / 1024
        finally:
            tracemalloc.stop()
        if again.trajectory != result.trajectory:
            peak = None  # it measured another episode (a time limit cut in differently)
    best = _optimum(problem) if optimum else None
    traversed = sum(_move_cost(a, b) for a, b in itertools.pairwise(result.trajectory))
    ms = np.array([m.planning_ms for m in result.moves], dtype=np.float64)
    metrics = EpisodeMetrics(
        moves=len(result.trajectory) - 1,
        traversed_cost=traversed,
        optimal_cost=best,
        cost_ratio=(
            traversed / best
            if best and result.status is EpisodeStatus.REACHED and math.isfinite(best)
            else (1.0 if best == 0.0 and result.status is EpisodeStatus.REACHED else None)
        ),
        total_planning_ms=float(ms.sum()),
        max_move_planning_ms=float(ms.max()),
        p95_move_planning_ms=float(np.percentile(ms, 95)),
        replans=sum(m.replanned for m in result.moves),
        expansions=sum(m.expansions for m in result.moves),
        peak_memory_kb=peak,
    )
    return EpisodeResult(result.status, planner.name, result.trajectory, result.moves, metrics)


@dataclass(frozen=True, slots=True)
class _Run:
    status: EpisodeStatus
    trajectory: tuple[Cell, ...]
    moves: tuple[MoveRecord, ...]


def _run(
    planner: Planner, params: Any, problem: Problem, spec: EpisodeSpec, prior: Grid | None,
    budget: Budget, cpu_time: bool = False,
) -> _Run:  # fmt: skip
    world = World(problem.grid)
    goal, movement = problem.goal, problem.movement
    process: RandomToggles | EventScript | None = None
    if spec.kind is EpisodeKind.UNKNOWN:
        if prior is not None and prior.blocked.shape != world.blocked.shape:
            from gridpilot.plugins.errors import BadEpisodeError

            raise BadEpisodeError(
                f"the prior map is {prior.width}x{prior.height} but the map is "
                f"{world.width}x{world.height}"
            )
        belief = Belief(world.width, world.height, prior)
    else:
        belief = Belief.of_truth(world)
        if spec.kind is EpisodeKind.CHANGES:
            process = RandomToggles(spec.changes, spec.seed, goal)
        else:
            process = EventScript(spec.events, world, goal)
    driver = driver_for(planner, params, goal, movement, problem.heuristic)
    if cpu_time:
        driver.clock = time.thread_time_ns
    deadline = budget.deadline_ns()
    agent = problem.start
    trajectory: list[Cell] = [agent]
    records: list[MoveRecord] = []
    waited = 0
    step = 0
    while True:
        world_changes = (
            tuple(world.apply(process.changes(step, world, agent, driver.path))) if process else ()
        )
        if spec.kind is EpisodeKind.UNKNOWN:
            observed = belief.observe(world, agent, spec.sensor_radius, spec.sensor)
        else:
            observed = belief.tell(world_changes)
        status: EpisodeStatus | None = None
        ns, expansions, replanned = 0, 0, False
        nxt = agent
        over_time = deadline is not None and time.perf_counter_ns() >= deadline
        if agent == goal:
            status = EpisodeStatus.REACHED
        elif step >= spec.max_moves or over_time or (budget.cancelled and budget.cancelled()):
            status = EpisodeStatus.BUDGET_EXHAUSTED
        else:
            left = None if deadline is None else (deadline - time.perf_counter_ns()) / 1e6
            call = Budget(time_limit_ms=left, max_expansions=budget.max_expansions,
                          cancelled=budget.cancelled)  # fmt: skip
            decision = driver.decide(
                belief, agent, observed, call, every_move=spec.replan_every_move
            )
            ns, expansions, replanned = (
                decision.planning_ns,
                decision.expansions,
                decision.replanned,
            )
            if decision.status is Status.NO_PATH and spec.kind is EpisodeKind.UNKNOWN:
                relax = belief.unverified_obstacles()
                if relax:  # the prior's unseen obstacles may be wrong: drop them, retry
                    belief.tell(relax)
                    observed = [*observed, *relax]
                    decision = driver.decide(belief, agent, relax, call, every_move=True)
                    ns += decision.planning_ns
                    expansions += decision.expansions
            if decision.status is Status.BUDGET_EXHAUSTED:
                status = EpisodeStatus.BUDGET_EXHAUSTED
            elif decision.status is Status.NO_PATH:
                final = process is None or process.exhausted(step)
                if final:
                    status = EpisodeStatus.UNREACHABLE
                elif waited >= spec.wait_moves:
                    status = EpisodeStatus.GAVE_UP
                else:
                    waited += 1  # wait one move in place for the world to change
            else:
                waited = 0
                nxt = decision.path[1]
                if not (_legal(belief.blocked, agent, nxt, movement)
                        and _legal(world.blocked, agent, nxt, movement)):  # fmt: skip
                    raise PlannerFault(
                        planner.name, f"step {step}: illegal move from {agent} to {nxt}"
                    )
        records.append(
            MoveRecord(
                step, agent, tuple(observed), world_changes, replanned, ns / 1e6, expansions
            )
        )
        if status is not None:
            return _Run(status, tuple(trajectory), tuple(records))
        agent = nxt
        trajectory.append(agent)
        step += 1

"""ARA*: Anytime Repairing A* (Likhachev, Gordon, Thrun 2003)."""

from __future__ import annotations

import math
import time
from typing import ClassVar, Self

import numpy as np
import pydantic
from numpy.typing import NDArray

from gridpilot.plugins.capabilities import ParamRole, role
from gridpilot.plugins.contract import (
    Budget,
    Family,
    Planner,
    PlanResult,
    Problem,
    Solution,
    Status,
)
from gridpilot.plugins.grid import SQRT2
from gridpilot.plugins.kernels.arastar import improve_path, lower_bound, rekey
from gridpilot.plugins.kernels.heap import heap_arrays, heap_push
from gridpilot.plugins.kernels.slicing import BUDGET, EXHAUSTED, run_in_slices
from gridpilot.plugins.kernels.space import SearchSpace, heuristic

__all__ = ["MAX_PASSES", "ARAStarPlanner"]

#: Most passes (solutions) one plan makes; the Params check refuses schedules that need more.
MAX_PASSES = 1000


def _cost(path: NDArray[np.int64]) -> float:
    d = np.abs(np.diff(path, axis=0))
    n_diag = int(np.count_nonzero(d[:, 0] & d[:, 1]))
    return float(len(d) - n_diag) + SQRT2 * n_diag


class ARAStarPlanner(Planner):
    """ARA*: a series of weighted-A* passes with falling epsilon that reuse each other.

    Each pass (ImprovePath) expands a state at most once; states whose g improves
    after their expansion wait in INCONS for the next pass. Every pass's path is
    reported as a :class:`~gridpilot.plugins.contract.Solution`; the search stops after the
    pass at ``final_epsilon``, when the proven bound reaches ``final_epsilon``, or
    when the budget ends (then the best path so far is returned, status ``found``;
    ``budget_exhausted`` only if no pass completed).

    ``extras['bound']`` is the proven suboptimality bound of the returned path,
    ``min(epsilon, g(goal) / min over OPEN ∪ INCONS of (g + h))`` (at least 1),
    ``extras['epsilon']`` the epsilon of its pass and ``extras['passes']`` the
    number of completed passes.

    Parameters
    ----------
    initial_epsilon
        Weight of the first pass (the paper's 2.5).
    epsilon_decrement
        Epsilon falls by this much between passes, never below ``final_epsilon``.
    final_epsilon
        Weight of the last pass; 1.0 makes the last solution optimal.
    """

    name: ClassVar[str] = "arastar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.ANYTIME
    description: ClassVar[str] = (
        "ARA*: anytime weighted A* with falling epsilon, reusing work between passes"
    )

    class Params(Planner.Params):
        initial_epsilon: float = pydantic.Field(
            2.5,
            ge=1.0,
            le=1000.0,
            description="weight of the first pass (the paper's 2.5)",
            json_schema_extra=role(ParamRole.INITIAL_EPSILON),
        )
        epsilon_decrement: float = pydantic.Field(
            0.5, gt=0.0, le=1000.0, description="epsilon falls by this much between passes"
        )
        final_epsilon: float = pydantic.Field(
            1.0,
            ge=1.0,
            le=1000.0,
            description="weight of the last pass; 1.0 ends optimal",
            json_schema_extra=role(ParamRole.FINAL_EPSILON),
        )

        @pydantic.model_validator(mode="after")
        def _final_not_above_initial(self) -> Self:
            if self.final_epsilon > self.initial_epsilon:
                raise ValueError("final_epsilon must not exceed initial_epsilon")
            # A schedule that cannot reach final_epsilon in MAX_PASSES steps (or whose
            # step is lost to rounding: 1000 - 1e-300 == 1000) would repeat one pass
            # until the deadline, piling up identical solutions.
            span = self.initial_epsilon - self.final_epsilon
            if span > 0 and (
                self.initial_epsilon - self.epsilon_decrement >= self.initial_epsilon
                or span / self.epsilon_decrement > MAX_PASSES - 1
            ):
                raise ValueError(
                    f"epsilon_decrement {self.epsilon_decrement:g} takes more than "
                    f"{MAX_PASSES} passes from {self.initial_epsilon:g} to "
                    f"{self.final_epsilon:g}; use a decrement of at least "
                    f"{span / (MAX_PASSES - 1):.3g}"
                )
            return self

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        t0 = time.perf_counter_ns()
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        problem.check()
        space = SearchSpace.from_problem(problem)
        n = space.size
        g = np.full(n, np.inf, dtype=np.float64)
        parent = np.full(n, -1, dtype=np.int32)
        closed = np.zeros(n, dtype=np.int32)
        incons_flag = np.zeros(n, dtype=np.uint8)
        incons = np.empty(n, dtype=np.int32)
        n_incons = np.zeros(1, dtype=np.int64)
        k1, k2, items, pos = heap_arrays(n, n)
        heap_size = np.zeros(1, dtype=np.int64)
        counters = np.zeros(3, dtype=np.int64)  # expansions, generated, peak OPEN
        wp, goal, hkind = space.wp, space.goal, space.hkind

        epsilon = params.initial_epsilon
        g[space.start] = 0.0
        h0 = heuristic(space.start, goal, wp, hkind)
        heap_size[0] = heap_push(
            k1, k2, items, pos, 0, space.start, epsilon * h0, h0, int(pos[space.start])
        )
        counters[1] = counters[2] = 1

        solutions: list[Solution] = []
        path: NDArray[np.int64] | None = None
        bound = math.inf
        pass_id = 0
        status = Status.FOUND
        while True:
            pass_id += 1
            eps = epsilon  # bound into the closure for this pass

            def step(limit: int, eps: float = eps, pass_id: int = pass_id) -> int:
                return int(
                    improve_path(
                        space.free, space.offsets, space.costs, space.side_a, space.side_b,
                        wp, goal, hkind, eps, pass_id,
                        g, parent, closed, incons_flag, incons, n_incons,
                        k1, k2, items, pos, heap_size, counters, limit,
                    )
                )  # fmt: skip

            code = run_in_slices(step, lambda: int(counters[0]), budget, deadline)
            if code == BUDGET:
                if path is None:
                    status = Status.BUDGET_EXHAUSTED
                break
            if code == EXHAUSTED:  # only possible in the first pass: nothing reaches the goal
                status = Status.NO_PATH
                break
            path = space.path(parent, goal)
            floor = float(lower_bound(wp, goal, hkind, g, incons, n_incons, items, heap_size))
            # g(goal) / min(g + h) below 1 proves g(goal) optimal (see the paper's theorem).
            bound = max(1.0, min(epsilon, g[goal] / floor)) if floor > 0 else 1.0
            solutions.append(
                Solution(
                    epsilon=epsilon,
                    cost=_cost(path),
                    elapsed_ms=(time.perf_counter_ns() - t0) / 1e6,
                    expansions=int(counters[0]),
                )
            )
            if epsilon <= params.final_epsilon or bound <= params.final_epsilon:
                break
            if deadline is not None and time.perf_counter_ns() >= deadline:
                break
            if budget.cancelled is not None and budget.cancelled():
                break
            lowered = max(epsilon - params.epsilon_decrement, params.final_epsilon)
            if lowered >= epsilon or len(solutions) >= MAX_PASSES:
                break  # no progress left to make (the Params check makes this rare)
            epsilon = lowered
            rekey(
                wp,
                goal,
                hkind,
                epsilon,
                g,
                incons_flag,
                incons,
                n_incons,
                k1,
                k2,
                items,
                pos,
                heap_size,
            )

        extras: dict[str, float] = {"passes": float(len(solutions))}
        if solutions:
            extras["bound"] = bound
            extras["epsilon"] = solutions[-1].epsilon
        return PlanResult(
            status=status,
            path=path
            if status is Status.FOUND and path is not None
            else np.zeros((0, 2), np.int64),
            expansions=int(counters[0]),
            generated=int(counters[1]),
            touched=int(np.count_nonzero(np.isfinite(g))),
            peak_open=int(counters[2]),
            solutions=tuple(solutions),
            extras=extras,
        )

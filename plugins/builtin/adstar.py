"""AD*, Anytime Dynamic A* (Likhachev, Ferguson, Gordon, Stentz and Thrun 2005)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import ClassVar, Self

import numpy as np
import pydantic

from gridpilot.plugins.capabilities import Capabilities, Execution, ParamRole, SessionKind, role
from gridpilot.plugins.contract import (
    EMPTY_PATH,
    Budget,
    CellChange,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Solution,
    Status,
)
from gridpilot.plugins.errors import PlannerFault
from gridpilot.plugins.grid import SQRT2, Cell, Grid
from gridpilot.plugins.kernels import adstar as k
from gridpilot.plugins.kernels.changes import (
    affected_vertices,
    check_replan,
    current_grid,
    max_affected_vertices,
)
from gridpilot.plugins.kernels.slicing import BUDGET, run_in_slices
from gridpilot.plugins.kernels.space import (
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    SearchSpace,
    movement_mode,
)

__all__ = ["ADStarPlanner", "ADStarSession"]

_NO_LIMITS = Budget()


class ADStarSession:
    """AD* search state over a private copy of the grid; the start may move.

    Each :meth:`replan` applies the moved start and the cell changes and runs passes
    with epsilon falling to ``final_epsilon``, each pass reusing the last, starting
    from ``initial_epsilon`` after a change that blocks the current path (the
    paper's "increase epsilon" on significant change) and otherwise from where the
    last call stopped (see
    :mod:`gridpilot.plugins.kernels.adstar`). Every pass's path is a
    :class:`~gridpilot.plugins.contract.Solution` of the result; when the budget ends
    after one pass the best path so far is returned, with its bound.
    """

    def __init__(self, problem: Problem, params: ADStarPlanner.Params, *, planner: str) -> None:
        problem.check()
        self._planner, self._params = planner, params
        self._movement, self._heuristic = problem.movement, problem.heuristic
        self._space = space = SearchSpace.from_problem(problem)
        self._mode = movement_mode(space)
        self._start, self._goal = problem.start, problem.goal
        self._grid: Grid | None = problem.grid
        n = space.size
        # g, rhs and bp are written before they are read (``seen``: see the kernels).
        self._seen = np.zeros(n, dtype=np.uint8)
        self._g = np.empty(n, dtype=np.float64)
        self._rhs = np.empty(n, dtype=np.float64)
        self._bp = np.empty(n, dtype=np.int32)
        self._closed = np.zeros(n, dtype=np.int32)
        self._incons_flag = np.zeros(n, dtype=np.uint8)
        self._incons = np.empty(n, dtype=np.int32)
        self._k1 = np.empty(n, dtype=np.float64)
        self._k2 = np.empty(n, dtype=np.float64)
        self._items = np.empty(n, dtype=np.int32)
        self._pos = np.zeros(n, dtype=np.int32)
        self._counters = np.zeros(k.N_COUNTERS, dtype=np.int64)
        self._trace = np.empty(n, dtype=np.int64)
        self._scratch = np.empty(max_affected_vertices(space.offsets), dtype=np.int64)
        self._epsilon = params.initial_epsilon
        self._on_path: set[int] = set()
        self._pass = 1
        self._searches = 0
        goal = space.goal
        k.init_state(self._seen, self._g, self._rhs, goal)
        self._rhs[goal] = 0.0
        self._update(goal)

    @property
    def problem(self) -> Problem:
        """The problem as it stands after the changes and start moves applied so far."""
        if self._grid is None:
            self._grid = current_grid(self._space)
        return Problem(self._grid, self._start, self._goal, self._movement, self._heuristic)

    @property
    def epsilon(self) -> float:
        """The inflation of the last completed pass."""
        return self._epsilon

    def _update(self, s: int) -> None:
        sp = self._space
        k.update_state(
            sp.free, sp.offsets, sp.costs, sp.side_a, sp.side_b, sp.wp, sp.hkind, sp.goal,
            sp.index(self._start), self._epsilon, self._pass, s, self._g, self._rhs, self._bp,
            self._closed, self._incons_flag, self._incons, self._k1, self._k2, self._items,
            self._pos, self._counters, self._seen,
        )  # fmt: skip

    def _rekey(self) -> None:
        sp = self._space
        self._pass += 1  # CLOSED := {} (a cell is closed when its mark is this pass)
        k.rekey(
            sp.wp, sp.hkind, sp.index(self._start), self._epsilon, self._g, self._rhs,
            self._incons_flag, self._incons, self._k1, self._k2, self._items, self._pos,
            self._counters,
        )  # fmt: skip

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = _NO_LIMITS,
        *,
        deadline_ns: int | None = None,
    ) -> PlanResult:
        """Apply a moved start and cell changes, then improve the path down to
        ``final_epsilon``; raises as :func:`~gridpilot.plugins.kernels.changes.check_replan`."""
        t0 = time.perf_counter_ns()
        sp = self._space
        new_start = check_replan(sp, changes, start, current_start=self._start, goal=self._goal)
        deadline = budget.deadline_ns() if deadline_ns is None else deadline_ns
        self._start = new_start
        real = [c for c in changes if (sp.free[sp.index(c.cell)] == 0) != bool(c.blocked)]
        for change in real:
            sp.set_blocked((int(change.cell[0]), int(change.cell[1])), bool(change.blocked))
            self._grid = None
        if any(c.blocked and sp.index(c.cell) in self._on_path for c in real):
            # The paper leaves "significant change" to the user: here, a change that
            # blocks the current path. Then epsilon restarts, to answer soon.
            self._epsilon = self._params.initial_epsilon
        for change in real:
            x = sp.index((int(change.cell[0]), int(change.cell[1])))
            for i in range(
                int(affected_vertices(sp.offsets, sp.side_a, sp.side_b, x, self._scratch))
            ):
                self._update(int(self._scratch[i]))
        c = self._counters
        before = int(c[k.EXPANSIONS])
        # run_in_slices reads counters[EXPANSIONS], which runs on across the session's
        # replans: this replan's expansion cap is moved by what came before it.
        capped = dataclasses.replace(
            budget,
            max_expansions=None
            if budget.max_expansions is None
            else before + budget.max_expansions,
        )
        solutions: list[Solution] = []
        path = EMPTY_PATH
        status = Status.FOUND
        first = True
        while True:
            if not first or self._searches > 0:
                self._rekey()
            first = False
            eps, mark, target = self._epsilon, self._pass, sp.index(self._start)

            def step(limit: int, eps: float = eps, mark: int = mark, target: int = target) -> int:
                return int(
                    k.improve_path(
                        sp.free, sp.offsets, sp.costs, sp.side_a, sp.side_b, sp.wp, sp.hkind,
                        sp.goal, target, eps, mark, self._g, self._rhs, self._bp,
                        self._closed, self._incons_flag, self._incons, self._k1, self._k2,
                        self._items, self._pos, c, self._seen, self._mode,
                        STRAIGHT_SIDES, STEP_DX, STEP_DY, limit,
                    )
                )  # fmt: skip

            code = run_in_slices(step, c, capped, deadline)
            if code == BUDGET:
                if not solutions:
                    status = Status.BUDGET_EXHAUSTED
                break
            if not np.isfinite(self._g[target]):
                status = Status.NO_PATH
                break
            n = int(k.trace(self._bp, target, sp.goal, self._trace))
            if n < 0 and eps <= self._params.final_epsilon:
                raise PlannerFault(self._planner, "the back-pointer chain does not reach the goal")
            if n < 0:
                # After cell changes an inflated pass can end with a back-pointer loop
                # through cells still waiting in INCONS (seen on 256x256 unknown
                # terrain); its bound holds for g(start) but has no path to show, so
                # the pass publishes nothing and the next, less inflated one goes on.
                self._epsilon = max(
                    eps - self._params.epsilon_decrement, self._params.final_epsilon
                )
                continue
            flat = self._trace[:n]
            self._on_path = set(flat.tolist())
            path = np.stack([flat % sp.wp - 1, flat // sp.wp - 1], axis=1)
            d = np.abs(np.diff(path, axis=0))
            diag = int(np.count_nonzero(d[:, 0] & d[:, 1]))
            solutions.append(
                Solution(
                    epsilon=eps,
                    cost=float(len(d) - diag) + SQRT2 * diag,
                    elapsed_ms=(time.perf_counter_ns() - t0) / 1e6,
                    expansions=int(c[k.EXPANSIONS]) - before,
                )
            )
            if eps <= self._params.final_epsilon:
                break
            if (deadline is not None and time.perf_counter_ns() >= deadline) or (
                budget.cancelled is not None and budget.cancelled()
            ):
                break
            self._epsilon = max(eps - self._params.epsilon_decrement, self._params.final_epsilon)
        replans = self._searches
        self._searches += 1
        extras: dict[str, float] = {"passes": float(len(solutions))}
        if solutions:
            extras["bound"] = solutions[-1].epsilon
            extras["epsilon"] = solutions[-1].epsilon
        return PlanResult(
            status=status,
            path=path if status is Status.FOUND else EMPTY_PATH,
            expansions=int(c[k.EXPANSIONS]) - before,
            generated=int(c[k.GENERATED]),
            peak_open=int(c[k.PEAK_OPEN]),
            replans=replans,
            solutions=tuple(solutions) if status is Status.FOUND else (),
            extras=extras,
        )


class ADStarPlanner(Planner):
    """AD*: anytime and incremental, the planner that joins ARA* and D* Lite.

    A backward search from the goal with ARA*'s inflated keys and D* Lite's repair:
    :meth:`plan` runs passes from ``initial_epsilon`` down to ``final_epsilon`` and
    reports each pass's path as a :class:`~gridpilot.plugins.contract.Solution`
    (cost at most epsilon times the optimum); a session (:meth:`open_session`)
    takes cell changes and a moved start and improves its path again from the
    kept state. ``extras['bound']`` is the epsilon of the returned path.

    Parameters
    ----------
    initial_epsilon
        Weight of the first pass (2.5, as ARA*'s default).
    epsilon_decrement
        Epsilon falls by this much between passes.
    final_epsilon
        Weight of the last pass; 1.0 makes the last solution optimal.
    """

    name: ClassVar[str] = "adstar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.ANYTIME
    description: ClassVar[str] = (
        "AD*: anytime dynamic A*, falling epsilon, replans after cell changes and start moves"
    )
    capabilities: ClassVar[Capabilities] = Capabilities(
        execution=Execution.THREAD, session=SessionKind.MOVING_START
    )

    class Params(PlannerParams):
        initial_epsilon: float = pydantic.Field(
            2.5, ge=1.0, le=1000.0, description="weight of the first pass",
            json_schema_extra=role(ParamRole.WEIGHT),
        )  # fmt: skip
        epsilon_decrement: float = pydantic.Field(
            0.5, gt=0.0, le=1000.0, description="epsilon falls by this much between passes"
        )
        final_epsilon: float = pydantic.Field(
            1.0, ge=1.0, le=1000.0, description="weight of the last pass; 1.0 ends optimal",
            json_schema_extra=role(ParamRole.FINAL_EPSILON),
        )  # fmt: skip

        @pydantic.model_validator(mode="after")
        def _final_not_above_initial(self) -> Self:
            if self.final_epsilon > self.initial_epsilon:
                raise ValueError("final_epsilon must not exceed initial_epsilon")
            return self

    def open_session(self, problem: Problem, params: Params) -> ADStarSession:
        """A session whose first ``replan()`` is the initial search (``replans == 0``)."""
        return ADStarSession(problem, params, planner=self.name)

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        session = ADStarSession(problem, params, planner=self.name)
        return session.replan(budget=budget, deadline_ns=deadline)

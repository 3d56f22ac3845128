"""One planner kept on one problem while cells change and the start moves.

Every planner can replan behind a :class:`Replanner`, in the way its declared
``capabilities.session`` allows (never probed):

* ``MOVING_START`` (D*, D* Lite): one session for the whole life; every replan
  repairs the kept search (``reused_state`` true).
* ``FIXED_START`` (LPA*): the session repairs after cell changes; a moved start is
  outside what its search can reuse, so the session is re-rooted (a new session
  from the new start, ``reused_state`` false): honest, not hidden.
* ``NONE`` (A*, JPS, ARA*, real-time planners): a fresh ``plan()`` on the changed
  grid every time (``reused_state`` false).

The replanner keeps its own copy of the true grid and checks every path against it
with the harness (:func:`~gridpilot.plugins.harness.validate_path`), so a session
that drifted from the grid is a :class:`PlannerFault`, never a wrong answer. A
session that raised while replanning is left in an unknown state: the replanner is
then *lost* (:attr:`Replanner.lost`) and refuses further replans.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import (
    Budget,
    CellChange,
    Planner,
    PlannerSession,
    PlanResult,
    Problem,
)
from gridpilot.plugins.errors import (
    BlockedEndpointError,
    EndpointChangeError,
    InputError,
    OutOfBoundsError,
    PlannerFault,
)
from gridpilot.plugins.grid import Cell
from gridpilot.plugins.harness import validate_path

__all__ = ["Replan", "Replanner"]

_NO_LIMITS = Budget()  # frozen, so one shared default is safe


@dataclass(frozen=True, slots=True)
class Replan:
    """One (re)plan: the checked result, its recomputed cost and how it was obtained.

    Attributes
    ----------
    problem
        The problem the result answers (grid after the changes, current start).
    result
        The planner's result; its path was checked legal on ``problem``.
    path_cost
        Recomputed from the path; NaN without one.
    solving_time_ms
        Wall time of the planner's call (the session repair or the fresh plan).
    reused_state
        ``True`` when a kept search was repaired, ``False`` when planned from scratch.
    """

    problem: Problem
    result: PlanResult
    path_cost: float
    solving_time_ms: float
    reused_state: bool


class Replanner:
    """Keeps ``planner`` on ``problem`` across :meth:`replan` calls.

    Parameters
    ----------
    planner
        Any planner; its ``capabilities.session`` decides how it replans.
    problem
        The initial problem, checked here.
    params
        A validated ``planner.Params`` instance.
    """

    def __init__(self, planner: Planner, problem: Problem, params: Any) -> None:
        problem.check()
        self.planner = planner
        self.params = params
        self.kind = planner.capabilities.session
        self._problem = problem
        self._session: PlannerSession | None = None
        self.replans = 0
        self.lost = False

    @property
    def problem(self) -> Problem:
        """The problem as it stands after the changes and moves applied so far."""
        return self._problem

    def check(self, changes: Sequence[CellChange], start: Cell | None) -> Problem:
        """The problem after ``changes`` and ``start``; typed errors, nothing applied.

        The same checks hold for every kind of planner: a changed cell or the start
        outside the grid, a change on the (new) start or the goal, a blocked start.
        """
        grid = self._problem.grid
        new_start = self._problem.start if start is None else (int(start[0]), int(start[1]))
        if not grid.in_bounds(new_start):
            raise OutOfBoundsError("start", new_start, grid.width, grid.height)
        cells: dict[Cell, bool] = {}
        for change in changes:
            cell = (int(change.cell[0]), int(change.cell[1]))
            if not grid.in_bounds(cell):
                raise OutOfBoundsError("changed cell", cell, grid.width, grid.height)
            for which, endpoint in (("start", new_start), ("goal", self._problem.goal)):
                if cell == endpoint:
                    raise EndpointChangeError(which, cell)
            cells[cell] = bool(change.blocked)
        changed = grid.with_cells(cells) if cells else grid
        if not changed.is_free(new_start):
            raise BlockedEndpointError("start", new_start)
        p = self._problem
        return Problem(changed, new_start, p.goal, p.movement, p.heuristic)

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = _NO_LIMITS,
    ) -> Replan:
        """Apply ``changes`` and a moved ``start``, then plan; the first call is the
        initial plan. Input errors leave everything as it was."""
        if self.lost:
            raise PlannerFault(self.planner.name, "this session was lost by an earlier failure")
        problem = self.check(changes, start)
        moved = problem.start != self._problem.start
        t0 = time.perf_counter_ns()
        try:
            result, reused = self._run(problem, list(changes), moved, budget)
        except InputError:
            raise
        except PlannerFault:
            self.lost = True
            raise
        except Exception as exc:
            # A plugin's own exception: its search state is unknown from here on. Its
            # message may hold anything (paths, secrets): the reply names the type only.
            self.lost = True
            raise PlannerFault(self.planner.name, f"replan raised {type(exc).__name__}") from exc
        ms = (time.perf_counter_ns() - t0) / 1e6
        try:
            cost = validate_path(problem, result, planner=self.planner.name)
        except PlannerFault:
            self.lost = True
            raise
        self._problem = problem
        self.replans += 1
        return Replan(problem, result, cost, ms, reused)

    def _run(
        self, problem: Problem, changes: list[CellChange], moved: bool, budget: Budget
    ) -> tuple[PlanResult, bool]:
        if self.kind is SessionKind.NONE:
            return self.planner.plan(problem, self.params, budget), False
        if self._session is None or (moved and self.kind is SessionKind.FIXED_START):
            # A first session, or LPA* re-rooted at the moved start: a search from scratch.
            self._session = self.planner.open_session(problem, self.params)
            return self._session.replan((), None, budget), False
        return self._session.replan(changes, problem.start if moved else None, budget), True

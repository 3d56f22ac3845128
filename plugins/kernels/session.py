"""The one session base: search state kept between replans, over a private grid copy.

A session (:class:`~gridpilot.plugins.contract.PlannerSession`) owns a
:class:`SearchSpace` copied from its first problem and a family's search arrays.
:meth:`SearchSession.replan` is written once here: check the whole request before
applying any of it, move the start, apply the cell changes, continue the family's
sliced search from the state the last call left (also after one that ran out of
budget), and shape the result. A family supplies only what differs, in four hooks:
:meth:`~SearchSession._move_start`, :meth:`~SearchSession._apply_changes`,
:meth:`~SearchSession._step` and :meth:`~SearchSession._path`. D*, LPA* and
D* Lite are built on it; sessions of other families are meant to be too.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, CellChange, PlanResult, Problem
from gridpilot.plugins.grid import Cell, Grid
from gridpilot.plugins.kernels.changes import check_replan, current_grid
from gridpilot.plugins.kernels.slicing import new_counters, run_in_slices, search_result
from gridpilot.plugins.kernels.space import SearchSpace

__all__ = ["SearchSession"]

_NO_LIMITS = Budget()


class SearchSession:
    """Base of incremental sessions: ``replan(changes, start, budget) -> PlanResult``.

    Parameters
    ----------
    problem
        The initial problem; checked before anything is allocated.
    planner
        The planner's name, for error messages.
    fixed_start
        ``None`` if the start may move, else the reason it may not (the session's
        search is rooted at the start): a moved start then raises
        :class:`~gridpilot.plugins.errors.UnsupportedChangeError` with it.
    own_counters
        Counter slots the family's kernels keep after the shared ones.

    Notes
    -----
    What a replan reuses is the family's arrays, kept on the subclass; this base
    keeps the space (``_space``, whose ``free`` the changes edit), the start, the
    counters and the number of searches so far (``_searches``): the first
    :meth:`replan` is the initial search and reports ``replans == 0``, each later
    one ``replans`` = the searches before it, with its own expansions.
    """

    #: Counter slots reset before each search; D* keeps ``touched`` (slot 3) for the
    #: whole session, since its states stay reached once reached.
    PER_SEARCH_COUNTERS: ClassVar[int] = 4

    def __init__(
        self, problem: Problem, *, planner: str, fixed_start: str | None, own_counters: int = 0
    ) -> None:
        problem.check()
        self._planner = planner
        self._fixed_start = fixed_start
        self._movement = problem.movement
        self._heuristic = problem.heuristic
        self._space = SearchSpace.from_problem(problem)
        self._start = problem.start
        self._goal = problem.goal
        self._grid: Grid | None = problem.grid
        self._counters = new_counters(own_counters)
        self._searches = 0

    @property
    def problem(self) -> Problem:
        """The problem as it stands after the changes and start moves applied so far."""
        if self._grid is None:
            self._grid = current_grid(self._space)
        return Problem(self._grid, self._start, self._goal, self._movement, self._heuristic)

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = _NO_LIMITS,
        *,
        deadline_ns: int | None = None,
    ) -> PlanResult:
        """Move the start, apply ``changes``, and continue the search.

        Raises
        ------
        OutOfBoundsError
            A changed cell or the new start lies outside the grid.
        UnsupportedChangeError
            The start moved in a session whose start is fixed.
        EndpointChangeError
            A change falls on the (new) start or on the goal.
        BlockedEndpointError
            The new start is on a blocked cell.

        Nothing is applied unless every check passes. ``deadline_ns`` (absolute
        ``perf_counter_ns``) replaces the budget's time limit counted from here: a
        planner's ``plan()`` passes the one it took on entry, before the session
        allocated its arrays.
        """
        fixed = None if self._fixed_start is None else (self._planner, self._fixed_start)
        new_start = check_replan(
            self._space, changes, start, current_start=self._start, goal=self._goal,
            fixed_start=fixed,
        )  # fmt: skip
        space = self._space
        deadline = budget.deadline_ns() if deadline_ns is None else deadline_ns
        self._counters[: self.PER_SEARCH_COUNTERS] = 0
        if new_start != self._start:
            self._move_start(space.index(self._start), space.index(new_start))
            self._start = new_start
        if changes:
            # One kernel call for the whole batch: a call from Python with the search
            # arrays costs about 5 us of dispatch, more than repairing one cell.
            flat = np.fromiter(
                (space.index((int(c.cell[0]), int(c.cell[1]))) for c in changes),
                dtype=np.int64, count=len(changes),
            )  # fmt: skip
            blocked = np.fromiter(
                (bool(c.blocked) for c in changes), dtype=np.uint8, count=len(changes)
            )
            if self._apply_changes(flat, blocked):
                self._grid = None
        code = run_in_slices(self._step, self._counters, budget, deadline)
        replans = self._searches
        self._searches += 1
        return search_result(code, self._counters, self._path, replans=replans)

    # -- what a family supplies ------------------------------------------------------

    def _move_start(self, old: int, new: int) -> None:
        """The start moves from flat index ``old`` to ``new`` (before the changes)."""
        raise NotImplementedError

    def _apply_changes(self, flat: NDArray[np.int64], blocked: NDArray[np.uint8]) -> bool:
        """Set each flat index ``flat[i]`` blocked (``blocked[i]``) or free, in order;
        ``True`` if the grid changed."""
        raise NotImplementedError

    def _step(self, limit: int) -> int:
        """Continue the search by at most ``limit`` expansions; a driver code."""
        raise NotImplementedError

    def _path(self) -> NDArray[np.int64]:
        """The ``(k, 2)`` path from the start to the goal after a search that found one."""
        raise NotImplementedError

"""How each kind of planner drives the agent, chosen from its declarations alone.

* ``SessionKind.MOVING_START`` (D*, D* Lite, AD*): one session for the whole
  episode. Like the one-shot baseline, it replans when an observation invalidates
  the rest of its path; changes that do not are kept and handed over with the next
  ``replan(changes, start)``, so the planner repairs its search once for all of
  them. (Unknown terrain only ever blocks cells, so a path no change touched stays
  optimal in the belief; in a changing world a freed cell off the path may offer a
  shorter one, which the one-shot baseline ignores too: ``replan_every_move`` asks
  every planner for a fresh decision at every move.)
* ``SessionKind.FIXED_START`` (LPA*): the search is rooted at the start, which cannot
  move. While the agent has not moved since the session opened, the kept changes go
  to ``replan(changes)``; once it has, a new session is opened from the agent's cell
  (LPA*'s documented re-rooting), which is a search from scratch and is counted so.
* :class:`~gridpilot.plugins.kernels.realtime_agent.SteppingPlanner` (LRTA*, RTAA*):
  one lookahead at a time with the learned h kept; the agent follows the returned
  moves while they stay legal in its belief.
* everything else (A*, JPS, Dijkstra, ARA*, any plugin): ``plan()`` from scratch on
  the belief when an observation invalidates the remaining path (or at every move,
  with ``replan_every_move``).

Each driver times only its planner's calls (with the loop's clock); building the
belief's grid for a one-shot planner is the loop's work, not the planner's.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import Budget, CellChange, Planner, PlannerSession, Problem, Status
from gridpilot.plugins.dynamic.world import Belief
from gridpilot.plugins.grid import Cell, Heuristic, Movement
from gridpilot.plugins.kernels.realtime_agent import RealtimeAgent, SteppingPlanner

__all__ = ["Decision", "Driver", "driver_for", "path_broken"]


@dataclass(frozen=True, slots=True)
class Decision:
    """A driver's answer at one step: where to go next, and the planning it took."""

    status: Status  #: FOUND (``path`` starts at the agent), NO_PATH or BUDGET_EXHAUSTED
    path: tuple[Cell, ...]  #: the agent's planned cells from its own on (empty unless FOUND)
    replanned: bool
    planning_ns: int
    expansions: int


def path_broken(path: Sequence[Cell], changes: Sequence[CellChange], movement: Movement) -> bool:
    """Whether a newly blocked cell makes a move of ``path`` illegal.

    A move reads its target cell and, without corner cutting, the two side cells of
    a diagonal; freed cells never break a path.
    """
    blocked = {c.cell for c in changes if c.blocked}
    if not blocked:
        return False
    if any(cell in blocked for cell in path):
        return True
    if movement is not Movement.OCTILE:
        return False
    for (x0, y0), (x1, y1) in itertools.pairwise(path):
        if x0 != x1 and y0 != y1 and ((x1, y0) in blocked or (x0, y1) in blocked):
            return True
    return False


class Driver:
    """Base of the drivers: ``decide`` is called once a step, after sensing."""

    def __init__(
        self, planner: Planner, params: Any, goal: Cell, movement: Movement, heuristic: Heuristic
    ) -> None:
        self.planner, self.params, self.goal = planner, params, goal
        self.movement, self.heuristic = movement, heuristic
        self.path: tuple[Cell, ...] = ()
        #: The clock planning is timed with (``perf_counter_ns`` unless the loop says).
        self.clock: Callable[[], int] = time.perf_counter_ns

    def _problem(self, belief: Belief, agent: Cell) -> Problem:
        return Problem(belief.grid(), agent, self.goal, self.movement, self.heuristic)

    def _follow(self, agent: Cell) -> Decision:
        # Keep going along the plan: drop the cells already passed.
        i = self.path.index(agent)
        self.path = self.path[i:]
        return Decision(Status.FOUND, self.path, False, 0, 0)

    def _fresh(self, status: Status, path: Sequence[Cell], ns: int, expansions: int) -> Decision:
        self.path = tuple(path) if status is Status.FOUND else ()
        return Decision(status, self.path, True, ns, expansions)

    def decide(
        self, belief: Belief, agent: Cell, changes: Sequence[CellChange], budget: Budget,
        *, every_move: bool,
    ) -> Decision:  # fmt: skip
        raise NotImplementedError


def _cells(result_path: Any) -> list[Cell]:
    return [(x, y) for x, y in result_path.tolist()]


class OneShotDriver(Driver):
    """Plan from scratch when the path breaks (or every move)."""

    def decide(
        self, belief: Belief, agent: Cell, changes: Sequence[CellChange], budget: Budget,
        *, every_move: bool,
    ) -> Decision:  # fmt: skip
        if self.path and agent in self.path and not every_move:
            rest = self.path[self.path.index(agent) :]
            if not path_broken(rest, changes, self.movement):
                return self._follow(agent)
        problem = self._problem(belief, agent)
        t0 = self.clock()
        result = self.planner.plan(problem, self.params, budget)
        ns = self.clock() - t0
        return self._fresh(result.status, _cells(result.path), ns, result.expansions)


class SessionDriver(Driver):
    """An incremental session; a fixed-start one is re-rooted when the agent moved."""

    def __init__(self, *args: Any, fixed_start: bool) -> None:
        super().__init__(*args)
        self._fixed = fixed_start
        self._session: PlannerSession | None = None
        self._root: Cell | None = None
        #: Belief changes seen since the last replan that did not break the path, in
        #: the order seen (a cell may change more than once).
        self._kept: list[CellChange] = []

    def decide(
        self, belief: Belief, agent: Cell, changes: Sequence[CellChange], budget: Budget,
        *, every_move: bool,
    ) -> Decision:  # fmt: skip
        if self._session is not None and self.path and agent in self.path and not every_move:
            rest = self.path[self.path.index(agent) :]
            if not path_broken(rest, changes, self.movement):
                self._kept.extend(changes)
                return self._follow(agent)
        pending = [*self._kept, *changes]
        self._kept.clear()
        t0 = self.clock()
        if self._session is None or (self._fixed and agent != self._root):
            # A new session is built on the belief as it stands: nothing is pending.
            self._session = self.planner.open_session(self._problem(belief, agent), self.params)
            self._root = agent
            result = self._session.replan(budget=budget)
        elif self._fixed:
            result = self._session.replan(pending, budget=budget)
        else:
            result = self._session.replan(pending, agent, budget)
        ns = self.clock() - t0
        return self._fresh(result.status, _cells(result.path), ns, result.expansions)


class SteppingDriver(Driver):
    """A real-time agent: one lookahead when its moves run out or break."""

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self._agent: RealtimeAgent | None = None

    def decide(
        self, belief: Belief, agent: Cell, changes: Sequence[CellChange], budget: Budget,
        *, every_move: bool,
    ) -> Decision:  # fmt: skip
        assert isinstance(self.planner, SteppingPlanner)
        t0 = self.clock()
        if self._agent is None:
            self._agent = self.planner.open_agent(self._problem(belief, agent), self.params)
        else:
            self._agent.update(changes)
            rest = self.path[self.path.index(agent) :] if agent in self.path else ()
            if len(rest) > 1 and not path_broken(rest, changes, self.movement):
                self.path = rest
                return Decision(Status.FOUND, rest, False, self.clock() - t0, 0)
        step = self._agent.lookahead(agent)
        ns = self.clock() - t0
        if step.no_path:
            return self._fresh(Status.NO_PATH, (), ns, step.expansions)
        return self._fresh(Status.FOUND, [agent, *step.moves], ns, step.expansions)


def driver_for(
    planner: Planner, params: Any, goal: Cell, movement: Movement, heuristic: Heuristic
) -> Driver:
    """The driver the planner's declarations call for (see the module docstring)."""
    args = (planner, params, goal, movement, heuristic)
    session = planner.capabilities.session
    if session is SessionKind.MOVING_START:
        return SessionDriver(*args, fixed_start=False)
    if session is SessionKind.FIXED_START:
        return SessionDriver(*args, fixed_start=True)
    if isinstance(planner, SteppingPlanner):
        return SteppingDriver(*args)
    return OneShotDriver(*args)

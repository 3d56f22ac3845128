"""Real-time search one lookahead at a time, for an agent whose map changes as it moves.

:class:`RealtimeAgent` keeps the learned h, the working arrays and the
unreachability floods of :mod:`gridpilot.plugins.kernels.realtime` between calls:
each :meth:`RealtimeAgent.lookahead` runs one iteration of the same kernel from the
agent's current cell and returns the moves to the best open state; the caller moves
the agent along them (or fewer, when an observation invalidates them) and tells the
agent of cell changes with :meth:`RealtimeAgent.update`.

The learned h stays admissible while cells only become blocked (costs only rise).
A freed cell can leave learned values above the new distances; real-time search
stays complete with any finite h (it keeps raising it), only the admissibility
that bounds its path cost is lost, so a freed cell also resets h to the heuristic.
The floods prove unreachability in the map as it stands: they restart from the
agent (and the goal) after any change, since marks made on an older map may cross
a cell that is blocked now.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.capabilities import ParamRole, param_roles
from gridpilot.plugins.contract import CellChange, Planner, Problem
from gridpilot.plugins.grid import Cell
from gridpilot.plugins.kernels import realtime as rt
from gridpilot.plugins.kernels.slicing import EXPANSIONS, new_counters
from gridpilot.plugins.kernels.space import (
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    SearchSpace,
    movement_mode,
)

__all__ = ["LookaheadStep", "RealtimeAgent", "SteppingPlanner"]


class LookaheadStep:
    """One lookahead's outcome: the moves to take, or a proof that there is no path."""

    __slots__ = ("expansions", "moves", "no_path")

    def __init__(self, moves: list[Cell], expansions: int, no_path: bool) -> None:
        self.moves = moves  #: cells to enter, in order (empty when no_path)
        self.expansions = expansions
        self.no_path = no_path


class RealtimeAgent:
    """LSS-LRTA* or RTAA* stepping from a moving agent, learned h kept across calls.

    Parameters
    ----------
    problem
        The map as the agent believes it, its cell and the goal; checked here.
    rule
        :data:`~gridpilot.plugins.kernels.realtime.LEARN_DIJKSTRA` or
        :data:`~gridpilot.plugins.kernels.realtime.LEARN_RTAA`.
    lookahead
        Most expansions per lookahead.
    """

    def __init__(self, problem: Problem, *, rule: int, lookahead: int) -> None:
        if lookahead < 1:
            raise ValueError("lookahead must be at least 1")
        problem.check()
        self._space = space = SearchSpace.from_problem(problem)
        self._mode = movement_mode(space)
        self._rule, self._lookahead = rule, lookahead
        n = space.size
        cap = min(n, 8 * lookahead + 1)
        self._h = np.zeros(n, dtype=np.float64)
        self._g = np.empty(n, dtype=np.float64)
        self._parent = np.empty(n, dtype=np.int32)
        self._state = np.zeros(n, dtype=np.uint8)
        self._pos = np.empty(n, dtype=np.int32)
        self._k1 = np.empty(cap, dtype=np.float64)
        self._k2 = np.empty(cap, dtype=np.float64)
        self._items = np.empty(cap, dtype=np.int32)
        self._touched = np.empty(cap, dtype=np.int32)
        self._closed = np.empty(min(n, lookahead), dtype=np.int32)
        self._saved = np.empty(min(n, lookahead), dtype=np.float64)
        self._trajectory = np.empty(min(lookahead, n) + 2, dtype=np.int64)
        self._counters = new_counters(3)  # shared slots, then AGENT, TRAJ_LEN, ITER_EXPANSIONS
        self._mark = np.zeros(n, dtype=np.uint8)
        self._queue = np.empty(n, dtype=np.int32)
        self._flood = np.zeros(6, dtype=np.int64)
        self._no_log = np.empty(0, dtype=np.int32)  # its h lives as long as the agent
        self._flood_from = -1  # the flood restarts from the agent after a change
        self.expansions = 0

    @property
    def learned_h(self) -> NDArray[np.float64]:
        """The live flat array of learned h (0.0 = not yet seen), as in the kernel."""
        return self._h

    def update(self, changes: Sequence[CellChange]) -> None:
        """Tell the agent of cells that changed in its map."""
        freed = False
        for change in changes:
            self._space.set_blocked(change.cell, change.blocked)
            freed |= not change.blocked
        if changes:
            self._flood_from = -1
        if freed:
            self._h[:] = 0.0

    def _restart_flood(self, agent: int) -> None:
        goal, n = self._space.goal, self._space.size
        self._mark[:] = 0
        self._flood[:] = 0
        if agent != goal:
            self._mark[agent] = rt._FROM_START
            self._mark[goal] = rt._FROM_GOAL
            self._queue[0] = agent
            self._queue[n - 1] = goal
            self._flood[rt.F_TAIL_S] = self._flood[rt.F_TAIL_G] = 1
        self._flood_from = agent

    def lookahead(self, cell: Cell) -> LookaheadStep:
        """One lookahead from ``cell`` (free, not the goal): learn h, return the moves."""
        space = self._space
        agent = space.index(cell)
        if self._flood_from < 0:
            self._restart_flood(agent)
        c = self._counters
        c[rt.AGENT] = agent
        c[rt.TRAJ_LEN] = 0
        before = int(c[EXPANSIONS])
        code = rt._iterate(
            space.free, space.offsets, space.costs, space.side_a, space.side_b,
            space.wp, space.goal, space.hkind, self._rule, self._lookahead,
            self._h, self._g, self._parent, self._state, self._k1, self._k2, self._items,
            self._pos, self._touched, self._closed, self._saved, self._trajectory, c,
            self._mark, self._queue, self._flood, max(1, self._lookahead // 4),
            self._mode, STRAIGHT_SIDES, STEP_DX, STEP_DY, self._no_log,
        )  # fmt: skip
        expansions = int(c[EXPANSIONS]) - before
        self.expansions += expansions
        if code == rt._NO_PATH:
            return LookaheadStep([], expansions, no_path=True)
        flat = self._trajectory[: int(c[rt.TRAJ_LEN])]
        moves = [space.cell(int(p)) for p in flat]
        return LookaheadStep(moves, expansions, no_path=False)


class SteppingPlanner(Planner[rt.LookaheadParams]):
    """Base of real-time planners that step an agent natively (a declaration the
    navigation loop reads): :meth:`open_agent` keeps the learned h across moves."""

    #: Learning rule of :func:`~gridpilot.plugins.kernels.realtime.realtime_search`.
    rule: ClassVar[int]

    def open_agent(self, problem: Problem, params: Any) -> RealtimeAgent:
        """An agent at ``problem.start`` with this planner's rule and ``params``' lookahead."""
        lookahead = getattr(params, param_roles(type(params))[ParamRole.LOOKAHEAD])
        return RealtimeAgent(problem, rule=self.rule, lookahead=int(lookahead))

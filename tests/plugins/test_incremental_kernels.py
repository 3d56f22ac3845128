"""The shared incremental machinery: which vertices a toggled cell affects, a
session's lazily initialised state reading as g = rhs = inf wherever it was never
written, and the queue invariant the expansion loop relies on."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from incremental_support import MOVES, assert_matches_oracle, run_session_case, session_cases
from numpy.typing import NDArray

from gridpilot.plugins.contract import (
    Budget,
    CellChange,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Status,
)
from gridpilot.plugins.grid import Cell, Grid, Movement
from gridpilot.plugins.kernels.changes import affected_vertices, max_affected_vertices
from gridpilot.plugins.kernels.incremental import IncrementalSession
from gridpilot.plugins.kernels.space import COST_EPS, SearchSpace, heuristic


def out_edges(blocked: NDArray[np.bool_], movement: Movement) -> dict[Cell, set[Cell]]:
    """Each cell's legal moves, by the movement rule written out directly."""
    h, w = blocked.shape

    def free(x: int, y: int) -> bool:
        return 0 <= x < w and 0 <= y < h and not blocked[y, x]

    edges: dict[Cell, set[Cell]] = {}
    for y in range(h):
        for x in range(w):
            targets = set()
            if free(x, y):
                for dx, dy in MOVES[movement]:
                    if not free(x + dx, y + dy):
                        continue
                    cut = not (free(x + dx, y) and free(x, y + dy))
                    if dx and dy and movement is Movement.OCTILE and cut:
                        continue
                    targets.add((x + dx, y + dy))
            edges[(x, y)] = targets
    return edges


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    movement=st.sampled_from(list(Movement)),
    density=st.sampled_from([0.0, 0.2, 0.5]),
)
def test_affected_vertices_cover_every_changed_edge(
    seed: int, movement: Movement, density: float
) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((6, 7)) < density
    space = SearchSpace.from_problem(Problem(Grid(blocked), (0, 0), (0, 0), movement))
    before = out_edges(blocked, movement)
    scratch = np.empty(max_affected_vertices(space.offsets), dtype=np.int64)
    for y in range(6):
        for x in range(7):
            toggled = blocked.copy()
            toggled[y, x] = not toggled[y, x]
            after = out_edges(toggled, movement)
            changed = {c for c in before if before[c] != after[c]}
            n = affected_vertices(
                space.offsets, space.side_a, space.side_b, space.index((x, y)), scratch
            )
            listed = {space.cell(int(p)) for p in scratch[:n]}
            assert len(listed) == n  # each vertex once
            assert changed <= listed
            # and nothing far away: the list is exactly the cell and its neighbourhood
            assert all(max(abs(a - x), abs(b - y)) <= 1 for a, b in listed)


@pytest.mark.parametrize("movement", list(Movement), ids=str)
def test_side_neighbours_lose_their_diagonal(movement: Movement) -> None:
    # Blocking the centre of a free 3x3 forbids (1, 0) -> (2, 1) only without corner cutting.
    blocked = np.zeros((3, 3), dtype=bool)
    before = out_edges(blocked, movement)
    blocked[1, 1] = True
    after = out_edges(blocked, movement)
    lost = before[(1, 0)] - after[(1, 0)]
    expected = {(1, 1)}
    if movement is Movement.OCTILE:
        expected |= {(0, 1), (2, 1)}
    assert lost == expected


class _PoisonedSessions(Planner):
    """Opens plain engine sessions whose never-initialised slots hold garbage.

    The session allocates g, rhs and the heap's pos with ``np.empty``; large arrays
    come back as zeroed pages, which would hide a kernel reading a cell it never
    initialised. Here every such slot holds a value that, if read, gives a wrong cost
    (a negative g or rhs) or corrupts the heap (a slot index), so the oracle check in
    ``run_session_case`` fails unless every read is guarded.
    """

    name = "poisoned"
    backward = True

    def open_session(self, problem: Problem, params: PlannerParams) -> IncrementalSession:
        session = IncrementalSession(problem, planner=self.name, backward=self.backward)
        unset = session._stamp == 0
        session._g[unset] = -1.0
        session._rhs[unset] = -2.0
        session._pos[unset] = 1  # slot 0 (pos is slot + 1)
        return session

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        raise NotImplementedError  # only sessions are exercised here


class _PoisonedForward(_PoisonedSessions):
    backward = False


@settings(max_examples=40, deadline=None)
@given(case=session_cases(), backward=st.booleans())
def test_never_initialised_cells_read_as_infinite(
    case: tuple[Problem, list[tuple[str, list[Cell]]]], backward: bool
) -> None:
    problem, ops = case
    planner = _PoisonedSessions() if backward else _PoisonedForward()
    run_session_case(planner, problem, ops, moves=backward)


def assert_queue_invariant(session: IncrementalSession) -> None:
    """The queue holds exactly the inconsistent cells, as a heap, with fresh keys.

    ``k2`` is ``min(g, rhs)`` bit for bit and, while ``km == 0``, ``k1`` is exactly
    ``min(g, rhs) + h(s, target)``: the reason compute_shortest_path may skip its
    stale-key test then. After start moves a queued ``k1`` may be stale, but only
    low (a lower bound of the fresh key, up to rounding).
    """
    space = session._space
    size = int(session._heap_size[0])
    items = session._items[:size].astype(np.int64)
    init = session._stamp != 0
    g = np.where(init, session._g, np.inf)
    rhs = np.where(init, session._rhs, np.inf)
    # Inconsistent: g and rhs differ by more than COST_EPS (equal costs summed along
    # different routes are equal: see plugins.kernels.space.COST_EPS).
    with np.errstate(invalid="ignore"):  # inf - inf
        differ = (g != rhs) & ~(np.abs(g - rhs) <= COST_EPS)
    assert sorted(items.tolist()) == np.flatnonzero(differ).tolist()
    assert np.array_equal(session._pos[items], np.arange(1, size + 1))  # slot + 1
    k1, k2 = session._k1[:size], session._k2[:size]
    m = np.minimum(g[items], rhs[items])
    assert np.array_equal(k2, m)
    target = session._target()
    h = np.array([heuristic(int(s), target, space.wp, space.hkind) for s in items])
    fresh = m + h + session.km
    if session.km == 0.0:
        assert np.array_equal(k1, fresh)
    else:
        assert np.all(k1 <= fresh + 1e-9 * (1.0 + fresh))
    for i in range(1, size):
        up = (i - 1) // 2
        assert (k1[up], k2[up]) <= (k1[i], k2[i])


_NO_LIMITS = Budget()


class _CheckedSession(IncrementalSession):
    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = _NO_LIMITS,
        *,
        deadline_ns: int | None = None,
    ) -> PlanResult:
        result = super().replan(changes, start, budget, deadline_ns=deadline_ns)
        assert_queue_invariant(self)
        return result


class _CheckedSessions(_PoisonedSessions):
    name = "checked"

    def open_session(self, problem: Problem, params: PlannerParams) -> IncrementalSession:
        session = _CheckedSession(problem, planner=self.name, backward=self.backward)
        assert_queue_invariant(session)
        return session


class _CheckedForward(_CheckedSessions):
    backward = False


@settings(max_examples=40, deadline=None)
@given(case=session_cases(), backward=st.booleans())
def test_queue_keys_are_fresh_until_the_start_moves(
    case: tuple[Problem, list[tuple[str, list[Cell]]]], backward: bool
) -> None:
    problem, ops = case
    planner = _CheckedSessions() if backward else _CheckedForward()
    run_session_case(planner, problem, ops, moves=backward)


_ONE = Budget(max_expansions=1)


def _replan_stepwise(
    session: IncrementalSession, changes: list[CellChange], start: Cell | None
) -> PlanResult:
    """One replan, paused after every expansion to check the queue invariant."""
    result = session.replan(changes, start=start, budget=_ONE)
    assert_queue_invariant(session)
    while result.status is Status.BUDGET_EXHAUSTED:
        result = session.replan(budget=_ONE)
        assert_queue_invariant(session)
    return result


def _run_stepwise(problem: Problem, ops: list[tuple[str, list[Cell]]], backward: bool) -> None:
    # Like run_session_case (the same operations, each replan checked against the
    # oracle), but every expansion is a slice of its own.
    session = IncrementalSession(problem, planner="stepwise", backward=backward)
    result = _replan_stepwise(session, [], None)
    assert_matches_oracle(session.problem, result, "stepwise")
    blocked = problem.grid.blocked.copy()
    start = problem.start
    for kind, cells in ops:
        new_start = None
        changes = []
        if kind == "move" and backward and result.status is Status.FOUND and len(result.path) > 1:
            new_start = (int(result.path[1][0]), int(result.path[1][1]))
        elif kind == "jump" and backward and not blocked[cells[0][1], cells[0][0]]:
            new_start = cells[0]
        elif kind == "change":
            for c in dict.fromkeys(cells):
                if c not in (start, problem.goal):
                    changes.append(CellChange(c, not bool(blocked[c[1], c[0]])))
                    blocked[c[1], c[0]] = not blocked[c[1], c[0]]
        start = start if new_start is None else new_start
        result = _replan_stepwise(session, changes, new_start)
        assert_matches_oracle(session.problem, result, "stepwise")


@pytest.mark.parametrize("backward", [True, False], ids=["dstar_lite", "lpastar"])
def test_a_lowered_cell_that_becomes_consistent_leaves_the_queue(backward: bool) -> None:
    # 4-connected, (0, 1) blocked: g(1, 1) = 2 through (1, 0). Blocking (1, 0) and
    # freeing (0, 1) in one replan raises rhs(1, 1) (under-consistent, queued with
    # g = 2); then (0, 1) is expanded and lowers rhs(1, 1) to exactly g(1, 1): the
    # cell is consistent again and must leave the queue, not wait there to be popped.
    # D* Lite searches from the goal, so there the goal is (0, 0).
    blocked = np.zeros((6, 6), dtype=bool)
    blocked[1, 0] = True
    ends = ((5, 5), (0, 0)) if backward else ((0, 0), (5, 5))
    problem = Problem(Grid(blocked), ends[0], ends[1], Movement.FOUR)
    _run_stepwise(problem, [("change", [(1, 0), (0, 1)])], backward)


@settings(max_examples=30, deadline=None)
@given(case=session_cases(max_side=10), backward=st.booleans())
def test_queue_invariant_holds_after_every_expansion(
    case: tuple[Problem, list[tuple[str, list[Cell]]]], backward: bool
) -> None:
    problem, ops = case
    _run_stepwise(problem, ops, backward)

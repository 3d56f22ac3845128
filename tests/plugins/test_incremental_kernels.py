"""The shared incremental machinery: which vertices a toggled cell affects, and a
session's lazily initialised state reading as g = rhs = inf wherever it was never
written."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from incremental_support import MOVES, run_session_case, session_cases
from numpy.typing import NDArray

from plugins.contract import Budget, Planner, PlanResult, Problem
from plugins.grid import Cell, Grid, Movement
from plugins.kernels.changes import affected_vertices, max_affected_vertices
from plugins.kernels.incremental import IncrementalSession
from plugins.kernels.space import SearchSpace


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

    def open_session(self, problem: Problem, params: Planner.Params) -> IncrementalSession:
        session = IncrementalSession(problem, planner=self.name, backward=self.backward)
        unset = session._stamp == 0
        session._g[unset] = -1.0
        session._rhs[unset] = -2.0
        session._pos[unset] = 0
        return session

    def plan(self, problem: Problem, params: Planner.Params, budget: Budget) -> PlanResult:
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

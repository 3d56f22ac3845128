"""The drivers' replanning policy: an incremental session is asked to replan when an
observation breaks its path, like the one-shot baseline, and the changes it was
not asked about are handed over with the next replan, none lost."""

from __future__ import annotations

import numpy as np
import pytest

from gridpilot.plugins.contract import Budget, CellChange
from gridpilot.plugins.dynamic.drivers import driver_for
from gridpilot.plugins.dynamic.world import Belief
from gridpilot.plugins.grid import Heuristic, Movement
from gridpilot.plugins.registry import default_registry

REGISTRY = default_registry()


def _blocked(belief: Belief, cells: list[tuple[int, int]]) -> list[CellChange]:
    changes = [CellChange(c, True) for c in cells]
    return belief.tell(changes)


@pytest.mark.parametrize("name", ["dstar_lite", "dstar", "adstar", "lpastar"])
def test_changes_off_the_path_wait_for_the_next_replan(name: str) -> None:
    planner = REGISTRY.get(name)
    driver = driver_for(planner, planner.parse_params({}), (9, 2), Movement.OCTILE,
                        Heuristic.OCTILE)  # fmt: skip
    belief = Belief(10, 5)
    first = driver.decide(belief, (0, 2), [], Budget(), every_move=False)
    assert first.replanned and first.path[0] == (0, 2) and first.path[-1] == (9, 2)
    off = [c for c in [(5, 4), (6, 4)] if c not in first.path]
    assert len(off) == 2
    kept = _blocked(belief, off)
    agent = first.path[1]
    follow = driver.decide(belief, agent, kept, Budget(), every_move=False)
    assert not follow.replanned and follow.planning_ns == 0 and follow.path[0] == agent
    on = follow.path[3]  # two cells ahead: the path breaks
    broken = _blocked(belief, [on])
    again = driver.decide(belief, agent, broken, Budget(), every_move=False)
    assert again.replanned and on not in again.path
    # The session (or LPA*'s new one) was told every change, the kept ones included.
    session = driver._session  # type: ignore[attr-defined]
    assert session is not None
    grid = session.problem.grid.blocked
    for x, y in [*off, on]:
        assert grid[y, x], (x, y)
    assert np.array_equal(grid, belief.blocked)

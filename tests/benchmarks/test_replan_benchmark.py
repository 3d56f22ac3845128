"""The replanning benchmark's building blocks (the full run is ``python -m benchmarks.replan``)."""

from __future__ import annotations

from benchmarks.replan import _random_instance, _replan_case, incremental_planners, local_change
from plugins.contract import Budget, Problem
from plugins.grid import Grid
from plugins.kernels.flood import reachable


def test_discovers_the_incremental_planners() -> None:
    names = {p.name for p in incremental_planners()}
    assert {"dstar_lite", "lpastar"} <= names
    assert "astar" not in names


def test_local_change_blocks_the_path_across_its_direction() -> None:
    problem = Problem(Grid.empty(20, 20), (0, 10), (19, 10))
    planner = next(p for p in incremental_planners() if p.name == "lpastar")
    path = planner.plan(problem, planner.Params(), Budget()).path
    changes = local_change(problem, path, len(path) // 2)
    cells = {c.cell for c in changes}
    assert all(c.blocked for c in changes)
    assert tuple(int(v) for v in path[len(path) // 2]) in cells
    assert len(cells) == 3
    assert len({x for x, _ in cells}) == 1  # a short wall across a horizontal path
    assert problem.start not in cells and problem.goal not in cells


def test_replan_case_rows_are_checked_against_scratch() -> None:
    inst = _random_instance(48, 0.2, seed=4)
    assert reachable(inst.problem)
    for planner in incremental_planners():
        row = _replan_case(planner, inst, "near goal", 1)
        assert row.replan_expansions <= row.scratch_expansions
        assert row.scratch_expansions > 0

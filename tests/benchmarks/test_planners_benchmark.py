"""The planner benchmark's instances and tables (behaviour only; speed lives in the script)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from gridpilot.benchmarks.planners import (
    SG_TOLERANCE,
    check_targets,
    main,
    movingai_instances,
    random_instances,
    run_setting,
)
from gridpilot.plugins.grid import Heuristic
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.plugins.registry import load_registry


def test_random_instances_meet_the_setting() -> None:
    instances = random_instances(60, 0.25, 40.0, 3, seed=5)
    assert len(instances) == 3
    for inst in instances:
        p = inst.problem()
        assert (
            abs(math.hypot(p.goal[0] - p.start[0], p.goal[1] - p.start[1]) - 40.0) <= SG_TOLERANCE
        )
        assert p.heuristic is Heuristic.EUCLIDEAN
        assert abs(p.grid.density - 0.25) < 0.05
        assert reachable(p) and (inst.optimal_cost or 0.0) >= 40.0 - SG_TOLERANCE
    again = random_instances(60, 0.25, 40.0, 3, seed=5)
    assert [i.start for i in again] == [i.start for i in instances]


def test_run_setting_measures_side_by_side() -> None:
    registry = load_registry()
    planners = [registry.get("astar"), registry.get("jps")]
    rows = run_setting(random_instances(50, 0.2, 30.0, 2, seed=1), planners, repeats=1)
    by_name = {r.planner: r for r in rows}
    assert by_name["astar"].vs_astar == [1.0, 1.0]
    assert by_name["jps"].found == 2 and by_name["jps"].ratios == pytest.approx([1.0, 1.0])
    lines = check_targets({"random-100": rows}, None)
    assert any("not installed" in line for line in lines)


@pytest.mark.movingai
def test_movingai_instances_are_long(movingai: Path) -> None:
    instances = movingai_instances(movingai, ("dao/arena.map",), 3)
    assert len(instances) == 3
    assert all(i.optimal_cost is not None and i.optimal_cost > 30 for i in instances)


def test_main_prints_tables(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--instances", "1", "--repeats", "1", "--skip-movingai", "--planners", "astar", "jps"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "Euclidean heuristic" in out and "Targets:" in out and "jps" in out

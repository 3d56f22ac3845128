"""Every planner completes unknown-terrain and changing-terrain episodes on each
MovingAI sample map up to 512x512 (one scenario of length about 100 per map), checked
move by move. The 1024x1024 map takes two minutes here (18 episodes and the oracle's
replays); the dynamic benchmark runs it."""

from __future__ import annotations

from pathlib import Path

import pytest
from testkit.movingai import movingai_maps
from validator import check_episode

from gridpilot.benchmarks import oracle
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.dynamic import EpisodeSpec, run_episode
from gridpilot.plugins.formats import read_movingai_map, read_scenarios
from gridpilot.plugins.registry import default_registry

REGISTRY = default_registry()
MAPS = [p for p in movingai_maps() if p.stem != "TheFrozenSea"]


@pytest.mark.parametrize("name", [p.stem for p in MAPS] or ["none"])
def test_every_planner_on_movingai_map(movingai: Path, name: str) -> None:
    path = next(p for p in MAPS if p.stem == name)
    grid = read_movingai_map(path)
    scenarios = read_scenarios(path.with_name(path.name + ".scen"), grid)
    scenario = min(scenarios, key=lambda s: abs(s.optimal_length - 100))
    problem = Problem(grid, scenario.start, scenario.goal)
    best = oracle.cost(grid.blocked, scenario.start, scenario.goal)
    assert abs(best - scenario.optimal_length) < 0.01  # the oracle agrees with the file
    for kind in ("unknown", "changes"):
        spec = EpisodeSpec(kind=kind, sensor_radius=3, wait_moves=5,
                           changes={"cells": 1, "every": 5})  # fmt: skip
        for planner in REGISTRY.names():
            reply = run_episode(REGISTRY.get(planner), problem, spec).to_json()
            check_episode(reply, grid.blocked, scenario.start, scenario.goal,
                          changing=kind == "changes", best=best)  # fmt: skip
            assert reply["status"] != "budget_exhausted", (planner, kind)
            if kind == "unknown":
                assert reply["status"] == "reached", planner
                assert abs(reply["metrics"]["optimal_cost"] - scenario.optimal_length) < 0.01

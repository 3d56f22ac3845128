"""``POST /v1/maps/{id}/plans``: each result's figures are the harness's for its own
query, the reply says how each was obtained, and memory comes without a second run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from service_helpers import InProcess, scenarios_for, upload_map_file

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.formats import read_movingai_map
from gridpilot.plugins.harness import ACCOUNTED, measure, plan_once
from gridpilot.plugins.registry import load_registry

pytest_plugins = ["service_fixtures"]


def test_batch_results_are_the_harness_figures_of_each_query(
    client: InProcess, movingai: Path
) -> None:
    map_path = next(p for p in sorted(movingai.rglob("*.map")) if "maze" not in p.name)
    stored = upload_map_file(client, map_path)
    grid = read_movingai_map(map_path)
    scens = scenarios_for(map_path, 40)
    queries = [{"start": {"x": s.start[0], "y": s.start[1]},
                "goal": {"x": s.goal[0], "y": s.goal[1]}} for s in scens]  # fmt: skip
    for name in ("astar", "jps"):
        reply = client.post(
            f"/v1/maps/{stored['id']}/plans", json={"queries": queries, "planner": name}
        )
        assert reply.status_code == 200, reply.text
        body = reply.json()
        assert body["measured"]["memory_kb"] == ACCOUNTED  # no second run
        assert "batch kernel" in body["measured"]["solving_time_ms"]
        planner = load_registry().get(name)
        for sc, result in zip(scens, body["results"], strict=True):
            problem = Problem(grid, sc.start, sc.goal)
            m = measure(planner, problem, None, Budget(), warmup=False, memory=False).metrics
            assert result["status"] == "found"
            assert result["metrics"]["expansions"] == m.expansions
            assert result["metrics"]["generated"] == m.generated
            assert result["metrics"]["path_cost"] == m.path_cost
            assert sc.agrees(result["metrics"]["path_cost"])
            single = plan_once(planner, problem, planner.Params())
            assert result["metrics"]["memory_kb"] == single.metrics["memory_kb"]
            assert np.array_equal(np.array(result["path"]), single.path)

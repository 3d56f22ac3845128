"""``gridpilot plan --batch FILE``: many queries on one map, as
``POST /v1/maps/{id}/plans`` answers them (:func:`gridpilot.selector.planning.plan_batch`).

FILE is JSON: ``{"queries": [{"start": {"x": 0, "y": 0}, "goal": {"x": 5, "y": 3}}, ...]}``
(a bare list of queries works too). The planner, priority, selector and limits come
from the command line. Prints one line a query, or ``{"results": [...]}`` with ``--json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["run_batch"]


def _queries(path: str) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    from gridpilot.plugins.errors import InputError

    try:
        data: Any = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"batch file {path!r} does not exist") from None
    except ValueError as exc:
        raise InputError(f"batch file {path!r} is not JSON: {exc}") from None
    items = data.get("queries") if isinstance(data, dict) else data
    if not isinstance(items, list):
        raise InputError(f'batch file {path!r} needs {{"queries": [...]}} or a list of queries')
    out = []
    for i, q in enumerate(items):
        try:
            out.append(((int(q["start"]["x"]), int(q["start"]["y"])),
                        (int(q["goal"]["x"]), int(q["goal"]["y"]))))  # fmt: skip
        except (KeyError, TypeError, ValueError):
            raise InputError(
                f'batch query {i} needs "start" and "goal", each {{"x": int, "y": int}}'
            ) from None
    return out


def run_batch(args: argparse.Namespace, selector: Any) -> int:
    """Run the batch of ``args.batch`` on ``args.map`` (exit code 0, or 1 if a query failed)."""
    from gridpilot.plugins.contract import Budget
    from gridpilot.plugins.errors import GridpilotError
    from gridpilot.plugins.formats import load_grid_file
    from gridpilot.plugins.grid import Heuristic, Movement
    from gridpilot.plugins.registry import default_registry
    from gridpilot.selector.planning import plan_batch

    grid = load_grid_file(args.map, max_cells=args.max_cells)
    queries = _queries(args.batch)
    params = dict(args.param or ())
    reports = plan_batch(
        default_registry(),
        grid,
        queries,
        planner=None if args.priority else (args.planner or "astar"),
        priority=args.priority,
        params=params or None,
        budget=Budget(time_limit_ms=args.time_limit_ms, max_expansions=args.max_expansions),
        selector=selector,
        movement=Movement(args.movement),
        heuristic=Heuristic(args.heuristic),
    )
    results: list[dict[str, Any]] = []
    for (start, goal), report in zip(queries, reports, strict=True):
        if isinstance(report, GridpilotError):
            results.append({"status": "error", "error": str(report)})
            if not args.json:
                print(f"{start} -> {goal}  error: {report}")
            continue
        body = report.to_json()
        del body["selection"], body["measured"]
        results.append(body)
        if not args.json:
            cost = body["metrics"]["path_cost"]
            print(f"{start} -> {goal}  {report.planner}  {report.status}  "
                  f"cost {'-' if cost is None else f'{cost:.4f}'}  "
                  f"{body['metrics']['solving_time_ms']:.3f} ms")  # fmt: skip
    if args.json:
        print(json.dumps({"results": results}, allow_nan=False))
    return 1 if any(r["status"] == "error" for r in results) else 0

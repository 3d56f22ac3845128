"""``gridpilot navigate``: run one navigation episode on a map and report it.

The agent walks from ``--start`` to ``--goal`` on the map (the truth): with
``--unknown`` it starts knowing nothing and senses within ``--sensor-radius``; with
``--changes K/M``, K cells near its path toggle every M moves; with ``--events FILE``
scripted ``MOVE X Y blocked|free`` events change the map. ``--json`` prints the
navigation reply (``status``, ``planner``, ``selection``, ``trajectory``, ``moves``,
``metrics``); otherwise a short summary. Exit code 0 when the goal was reached,
1 otherwise (the episode ran; the goal was not reached), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from gridpilot.plugins.grid import DEFAULT_MAX_CELLS, Heuristic, Movement
from gridpilot.service.cli import render
from gridpilot.service.cli.planning import parse_cell, parse_param

__all__ = ["parse_changes", "register"]


def parse_changes(text: str) -> tuple[int, int]:
    """``"K/M"`` to ``(cells, every)``."""
    cells, sep, every = text.partition("/")
    try:
        if not sep:
            raise ValueError
        k, m = int(cells), int(every)
        if k < 1 or m < 1:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected K/M (K cells toggled every M moves, positive integers, e.g. 5/5), "
            f"got {text!r}"
        ) from None
    return k, m


def _summary(reply: dict[str, Any]) -> str:
    m = reply["metrics"]
    opt = m["optimal_cost"]
    ratio = m["cost_ratio"]
    lines = [
        f"{reply['status']}  planner {reply['planner']}  moves {m['moves']}",
        f"traversed cost {m['traversed_cost']:.3f}  optimal "
        + ("-" if opt is None else f"{opt:.3f}")
        + ("" if ratio is None else f"  ratio {ratio:.3f}"),
        f"planning total {m['total_planning_ms']:.3f} ms  max move "
        f"{m['max_move_planning_ms']:.3f} ms  p95 move {m['p95_move_planning_ms']:.3f} ms",
        f"replans {m['replans']}  expansions {m['expansions']}",
    ]
    return "\n".join(lines)


def _cmd_navigate(args: argparse.Namespace) -> int:
    from gridpilot.plugins.contract import Budget, Problem
    from gridpilot.plugins.dynamic import EpisodeKind, EpisodeSpec, parse_events
    from gridpilot.plugins.errors import InputError
    from gridpilot.plugins.formats import load_grid_file
    from gridpilot.plugins.registry import default_registry
    from gridpilot.selector.navigation import navigate_problem

    kinds = sum([args.unknown, args.changes is not None, args.events is not None])
    if kinds > 1:
        raise InputError("choose at most one of --unknown, --changes and --events")
    if args.render == "ascii" and args.json:
        raise InputError("--render ascii prints the map; with --json give --render FILE.png")
    grid = load_grid_file(args.map, max_cells=args.max_cells)
    spec: dict[str, Any] = {
        "sensor_radius": args.sensor_radius,
        "sensor": args.sensor,
        "seed": args.seed,
        "max_moves": args.max_moves,
        "wait_moves": args.wait_moves,
        "replan_every_move": args.replan_every_move,
    }
    if args.changes is not None:
        spec["kind"] = EpisodeKind.CHANGES
        spec["changes"] = {"cells": args.changes[0], "every": args.changes[1]}
    elif args.events is not None:
        path = Path(args.events)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot read events file {path}: {exc.strerror}") from None
        spec["kind"] = EpisodeKind.EVENTS
        spec["events"] = parse_events(text, source=path.name)
    elif args.unknown:
        spec["kind"] = EpisodeKind.UNKNOWN
    else:
        # A known map that never changes: the agent plans once and walks.
        spec["kind"] = EpisodeKind.EVENTS
    problem = Problem(
        grid, args.start, args.goal, Movement(args.movement), Heuristic(args.heuristic)
    )
    report = navigate_problem(
        default_registry(),
        problem,
        EpisodeSpec.model_validate(spec),
        planner=args.planner,
        priority=args.priority,
        params=dict(args.param or ()),
        budget=Budget(time_limit_ms=args.time_limit_ms),
        memory=args.memory,
    )
    reply = report.to_json()
    if args.json:
        print(json.dumps(reply, indent=2, allow_nan=False))
    else:
        print(_summary(reply))
    trajectory = {f"{reply['planner']} trajectory": reply["trajectory"]}
    render.emit(args.render, grid, trajectory, args.start, args.goal)
    return 0 if reply["status"] == "reached" else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "navigate",
        help="run a navigation episode (unknown or changing terrain)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--map", required=True, help="map file (MovingAI .map or text rows)")
    p.add_argument("--start", required=True, type=parse_cell, metavar="X,Y")
    p.add_argument("--goal", required=True, type=parse_cell, metavar="X,Y")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--planner", metavar="NAME", help="planner to drive the agent")
    who.add_argument(
        "--priority",
        choices=["reaction_time", "total_planning_time", "path_cost"],
        help="let the dynamic selector choose",
    )
    p.add_argument("--unknown", action="store_true", help="the agent starts knowing nothing")
    p.add_argument("--sensor-radius", type=int, default=3, metavar="R", help="default 3")
    p.add_argument("--sensor", choices=["chebyshev", "line_of_sight"], default="chebyshev")
    p.add_argument("--changes", type=parse_changes, metavar="K/M",
                   help="K cells near the path toggle every M moves")  # fmt: skip
    p.add_argument("--events", metavar="FILE", help="scripted 'MOVE X Y blocked|free' lines")
    p.add_argument("--seed", type=int, default=0, help="seed of the change process")
    p.add_argument("--max-moves", type=int, default=10_000, metavar="N")
    p.add_argument("--wait-moves", type=int, default=0, metavar="N",
                   help="moves to wait for a blocked goal to reopen before giving up")  # fmt: skip
    p.add_argument("--replan-every-move", action="store_true",
                   help="one-shot planners plan from scratch at every move")  # fmt: skip
    p.add_argument("--movement", choices=[m.value for m in Movement], default=Movement.OCTILE)
    p.add_argument("--heuristic", choices=[h.value for h in Heuristic], default=Heuristic.OCTILE)
    p.add_argument("--param", action="append", type=parse_param, metavar="KEY=VALUE")
    p.add_argument("--time-limit-ms", type=float, metavar="T", help="for the whole episode")
    p.add_argument("--memory", action="store_true", help="measure peak memory (a second run)")
    p.add_argument("--max-cells", type=int, default=DEFAULT_MAX_CELLS, metavar="N")
    p.add_argument("--json", action="store_true", help="print the navigation reply as JSON")
    render.add_render_option(p)
    p.set_defaults(handler=_cmd_navigate)

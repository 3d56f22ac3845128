"""Planning commands: ``gridpilot planners``, ``gridpilot plan`` and ``gridpilot scen``.

* ``planners`` lists every installed planner (and every broken plugin with its error).
* ``plan`` runs one planner on one map through the measuring harness.
* ``scen`` checks a planner against a MovingAI ``.scen`` file's optimal lengths
  (:mod:`gridpilot.benchmarks.scen` does the checking) and exits non-zero on any
  disagreement.

Bad input raises a typed :class:`~gridpilot.plugins.errors.GridpilotError`, which the console
script turns into one line on stderr and exit code 2; malformed arguments are
rejected by argparse with a message naming the argument (also exit code 2).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gridpilot.plugins.errors import InputError
from gridpilot.plugins.grid import DEFAULT_MAX_CELLS, Heuristic, Movement
from gridpilot.service.cli import render

if TYPE_CHECKING:
    from gridpilot.plugins.contract import Planner
    from gridpilot.plugins.grid import Grid

__all__ = ["parse_cell", "parse_param", "register"]


# --- argument types (argparse turns ArgumentTypeError into a clear usage error) ---


def parse_cell(text: str) -> tuple[int, int]:
    """``"X,Y"`` to ``(x, y)``."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = (int(p.strip()) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a cell as X,Y (two integers, e.g. 3,4), got {text!r}"
        ) from None
    return x, y


def parse_param(text: str) -> tuple[str, Any]:
    """``KEY=VALUE``; the value is read as JSON where it parses (``3``, ``2.5``,
    ``true``, ``[1, 2]``), else kept as a string, and the planner's model decides."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        value: Any = json.loads(raw)
    except ValueError:
        value = raw
    return key, value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


# --- shared helpers ---


def _planner(name: str) -> Planner:
    from gridpilot.plugins.errors import PluginLoadError
    from gridpilot.plugins.registry import default_registry

    registry = default_registry()
    # Names are lower-case ids; a person typing ``JPS`` or ``AStar`` means the same planner.
    if name not in registry.planners and name.lower() in registry.planners:
        name = name.lower()
    for broken in registry.broken:
        if broken.name == name and name not in registry.planners:
            first = broken.error.splitlines()[0] if broken.error else "unknown error"
            raise PluginLoadError(f"planner {name!r} is installed but failed to load: {first}")
    return registry.get(name)


def _params(planner: Planner, pairs: Sequence[tuple[str, Any]] | None) -> Any:
    raw: dict[str, Any] = {}
    for key, value in pairs or ():
        raw[key] = value
    return planner.parse_params(raw)


def _budget(args: argparse.Namespace) -> Any:
    from gridpilot.plugins.contract import Budget

    return Budget(time_limit_ms=args.time_limit_ms, max_expansions=args.max_expansions)


def _fmt(value: float | None, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _add_planner_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--param",
        action="append",
        type=parse_param,
        metavar="KEY=VALUE",
        help="planner parameter (repeatable); VALUE is read as JSON where it parses",
    )
    p.add_argument(
        "--time-limit-ms", type=_positive_float, metavar="T", help="time limit per plan"
    )
    p.add_argument(
        "--max-expansions", type=_positive_int, metavar="N", help="expansion limit per plan"
    )
    p.add_argument(
        "--max-cells",
        type=_positive_int,
        default=DEFAULT_MAX_CELLS,
        metavar="N",
        help=f"refuse grids with more cells (default {DEFAULT_MAX_CELLS})",
    )


# --- gridpilot planners ---


def _cmd_planners(args: argparse.Namespace) -> int:
    from gridpilot.plugins.registry import load_registry

    registry = load_registry()
    planners = [info.describe() for info in registry]
    broken = [b.describe() for b in registry.broken]
    if args.json:
        _print_json({"planners": planners, "broken": broken})
        return 0
    for d in planners:
        print(f"{d['name']}  {d['version']}  [{d['family']}]  from {d['distribution']} "
              f"{d['distribution_version']}")  # fmt: skip
        if d["description"]:
            print(f"    {d['description']}")
        caps = d["capabilities"]
        roles = ", ".join(f"{r} = {f}" for r, f in d["param_roles"].items()) or "none"
        print(f"    movements: {', '.join(caps['movements'])}; "
              f"heuristics: {', '.join(caps['heuristics'])}")  # fmt: skip
        print(f"    sessions: {caps['session']}; runs in: {caps['execution']}; "
              f"param roles: {roles}")  # fmt: skip
        defaults = d["params_defaults"]
        props = d["params_schema"].get("properties", {})
        if not props:
            print("    params: none")
        for key, prop in props.items():
            kind = prop.get("type", "any")
            print(f"    --param {key}={json.dumps(defaults.get(key))}  ({kind})"
                  + (f"  {prop['description']}" if prop.get("description") else ""))  # fmt: skip
    if not planners:
        print("no planners installed")
    for b in broken:
        print(f"BROKEN {b['name']}  ({b['entry_point']}, from {b['distribution']} "
              f"{b['distribution_version']})")  # fmt: skip
        for line in b["error"].splitlines():
            print(f"    {line}")
    return 0


# --- gridpilot plan ---


def _cmd_plan(args: argparse.Namespace) -> int:
    from gridpilot.plugins.contract import Problem
    from gridpilot.plugins.formats import load_grid_file
    from gridpilot.plugins.harness import measure
    from gridpilot.service.compile_note import announce_compile

    announce_compile()
    if args.batch is not None:
        return _batch(args)
    missing = [f"--{k}" for k in ("start", "goal") if getattr(args, k) is None]
    if missing:  # required unless --batch: argparse's own message and exit code
        args.parser.error(f"the following arguments are required: {', '.join(missing)}")
    grid = load_grid_file(args.map, max_cells=args.max_cells)
    problem = Problem(
        grid, args.start, args.goal, Movement(args.movement), Heuristic(args.heuristic)
    )
    problem.check()
    decision = _decide(args, problem)
    names = [decision.planner] if decision is not None else (args.planner or "astar").split(",")
    if args.render == "ascii" and args.json:
        raise InputError("--render ascii prints the map; with --json give --render FILE.png")
    paths, replies = {}, []
    for name in names:  # several planners: one block (one JSON object) each, then the render
        planner = _planner(name.strip())
        params = _params(planner, args.param)
        m = measure(
            planner, problem, params, _budget(args), repeats=args.repeats, memory=args.memory
        )
        paths[planner.name] = m.result.path
        replies.append(_report_plan(args, grid, decision, planner, params, m))
    if args.json:
        _print_json(replies[0] if len(replies) == 1 else {"plans": replies})
    render.emit(args.render, grid, paths, args.start, args.goal)
    return 0


def _report_plan(
    args: argparse.Namespace, grid: Grid, decision: Any, planner: Planner, params: Any, m: Any
) -> dict[str, Any] | None:
    """The JSON reply with ``--json``, else print the text report."""
    from gridpilot.selector.planning import selection_json

    metrics = m.metrics.as_dict()
    path = [[int(x), int(y)] for x, y in m.result.path]
    if args.json:
        return {
            "status": str(m.metrics.status),
            "planner": planner.name,
            "params": params.model_dump(mode="json"),
            "map": {"width": grid.width, "height": grid.height, "density": grid.density},
            "start": list(args.start),
            "goal": list(args.goal),
            "movement": args.movement,
            "heuristic": args.heuristic,
            "path": path,
            "metrics": metrics,
            "selection": selection_json(decision),
        }
    if decision is not None:
        print(f"selected    {decision.planner} for {decision.priority} by {decision.selector}")
        print(f"rule        {decision.rule}")
        if decision.alternatives:
            print(f"instead of  {', '.join(decision.alternatives)}")
    print(f"planner     {planner.name} {planner.version} ({planner.family})")
    print(f"map         {args.map} ({grid.width}x{grid.height}, density {grid.density:.3f})")
    print(f"query       {args.start} -> {args.goal}, {args.movement}, {args.heuristic} heuristic")
    print(f"status      {m.metrics.status}")
    print(f"path_cost   {_fmt(m.metrics.path_cost, 6)}  ({m.metrics.path_length} cells)")
    t = m.metrics
    print(f"time        {t.solving_time_ms:.3f} ms median over {t.repeats} "
          f"(min {t.solving_time_ms_min:.3f}, max {t.solving_time_ms_max:.3f})")  # fmt: skip
    print(f"memory      {_fmt(m.metrics.memory_kb, 1)} KB")
    print(f"expansions  {m.metrics.expansions}  generated {m.metrics.generated}  "
          f"peak open {m.metrics.peak_open}")  # fmt: skip
    if path and len(path) <= 40:
        print("path        " + " ".join(f"({x},{y})" for x, y in path))
    return None


def _selector(args: argparse.Namespace) -> Any:
    """``--selector paper``: the paper's rule; else the active calibration in ``--db``,
    else the shipped default calibration, as the service does."""
    from gridpilot.benchmarks.calibration_store import active_selector
    from gridpilot.selector.planning import selector_named

    return selector_named("paper") if args.selector == "paper" else active_selector(url=args.db)


def _decide(args: argparse.Namespace, problem: Any) -> Any:
    """The selector's decision for ``--priority`` (``None`` when a planner is named)."""
    if args.priority is None:
        return None
    from gridpilot.selector import Priority

    return _selector(args).select(problem, Priority(args.priority))


def _batch(args: argparse.Namespace) -> int:
    from gridpilot.service.cli.batch import run_batch

    return run_batch(args, _selector(args) if args.priority else None)


# --- gridpilot scen ---


def _cmd_scen(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.scen import check_scenarios, load_scen_pair
    from gridpilot.plugins.errors import GridFormatError
    from gridpilot.plugins.scen2 import is_scen2
    from gridpilot.service.compile_note import announce_compile

    planner = _planner(args.planner)
    params = _params(planner, args.param)
    announce_compile()
    if is_scen2(args.map):  # version 2: the file names its patches; no map argument
        from gridpilot.service.cli.scen2 import run_scen2

        return run_scen2(args, planner, params, _budget(args))
    if args.scen is None:
        raise GridFormatError("give the map and its .scen file (or one version 2 .scen file)")
    grid, scenarios = load_scen_pair(args.map, args.scen, max_cells=args.max_cells)

    def show(row: dict[str, Any]) -> None:
        if not args.json and (not args.quiet or row["outcome"] == "disagree"):
            _print_row(row)

    check = check_scenarios(
        planner, params, _budget(args), grid, scenarios, limit=args.limit,
        memory=args.memory, on_row=show,
    )  # fmt: skip
    summary = {"map": Path(args.map).name, "scen": Path(args.scen).name, **check.summary()}
    if args.json:
        _print_json({"summary": summary, "scenarios": check.rows})
    else:
        print(
            f"{planner.name} on {summary['map']}: {summary['run']} of {len(scenarios)} "
            f"scenarios, {summary['agree']} agree, {summary['disagree']} disagree, "
            f"{summary['skipped']} skipped; median {_fmt(check.median_time_ms)} ms"
        )
    return 1 if summary["disagree"] else 0


def _print_row(row: dict[str, Any]) -> None:
    where = f"line {row['line']:>5}  bucket {row['bucket']:>3}  {tuple(row['start'])} -> "
    where += f"{tuple(row['goal'])}"
    if row["outcome"] == "skipped":
        print(f"{where}  SKIPPED ({row['reason']})")
        return
    verdict = "ok" if row["outcome"] == "agree" else "DISAGREE"
    extra = f"  {row['reason']}" if "reason" in row else ""
    time_ms = f"{row['time_ms']:.3f} ms" if "time_ms" in row else "-"
    print(
        f"{where}  optimal {row['optimal']:.5f}  cost {_fmt(row['cost'], 5)}  "
        f"{row['status']}  {time_ms}  {verdict}{extra}"
    )


# --- registration ---


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``planners``, ``plan`` and ``scen``."""
    p = subparsers.add_parser("planners", help="list installed planners and broken plugins")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_cmd_planners)

    p = subparsers.add_parser("plan", help="run one planner on one map and measure it")
    p.add_argument("--map", required=True, metavar="FILE", help="MovingAI .map or text rows")
    p.add_argument("--start", type=parse_cell, metavar="X,Y")
    p.add_argument("--goal", type=parse_cell, metavar="X,Y")
    p.add_argument(
        "--batch",
        metavar="FILE",
        help='JSON {"queries": [{"start": {"x","y"}, "goal": {"x","y"}}, ...]}: plan each',
    )
    p.add_argument(
        "--selector",
        choices=("default", "paper"),
        default="default",
        help="with --priority: default (active calibration, else the shipped one) or paper "
        "(the paper's Algorithm 1)",
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument("--planner", default=None, metavar="NAME[,NAME...]", help="default: astar")
    which.add_argument(
        "--priority",
        choices=("path_cost", "memory", "solving_time"),
        default=None,
        help="let the selector pick the planner (see --selector)",
    )
    p.add_argument(
        "--db",
        metavar="URL",
        default=None,
        help="database holding the calibrations, for --priority (default: GRIDPILOT_DATABASE_URL"
        " or ./gridpilot.sqlite3)",
    )
    p.add_argument(
        "--heuristic", choices=[h.value for h in Heuristic], default=Heuristic.OCTILE.value
    )
    p.add_argument(
        "--movement", choices=[m.value for m in Movement], default=Movement.OCTILE.value
    )
    p.add_argument("--repeats", type=_positive_int, default=1, metavar="N", help="timed runs")
    p.add_argument(
        "--no-memory",
        dest="memory",
        action="store_false",
        help="skip the separate memory-measuring run",
    )
    _add_planner_options(p)
    render.add_render_option(p)
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object ({"plans": [...]} for several planners)',
    )
    p.set_defaults(handler=_cmd_plan, parser=p)

    p = subparsers.add_parser(
        "scen", help="check a planner against a MovingAI .scen file's optimal lengths"
    )
    p.add_argument("map", metavar="MAP", help="the MovingAI .map file, or a version 2 .scen")
    p.add_argument("scen", metavar="SCEN", nargs="?", help="its .map.scen file (version 1)")
    p.add_argument("--planner", default="astar", metavar="NAME", help="default: astar")
    p.add_argument(
        "--limit",
        type=_positive_int,
        metavar="N",
        help="run at most N scenarios, spread evenly over the file's buckets",
    )
    p.add_argument("--memory", action="store_true", help="also measure memory_kb per scenario")
    p.add_argument("--quiet", action="store_true", help="print only disagreements and the summary")
    _add_planner_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_cmd_scen)

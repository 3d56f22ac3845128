"""``python -m gridpilot.benchmarks.dynamic``: run, query, summarise and fit.

* ``run --preset dynamic-unknown|dynamic-changes [--reduced] [--planner NAME ...]``
  runs the sweep into the database (``--database URL``, default
  ``GRIDPILOT_DATABASE_URL`` or the SQLite file), resuming where it stopped;
* ``query [--preset P] [--planner NAME] [--json]`` prints the stored episode rows;
* ``summary`` prints the per-planner tables and the targets (AD*'s first solution
  and the replan floor are measured then);
* ``report --out DIR`` writes the figures and the README of ``docs/dynamic/``;
* ``fit`` prints the dynamic selector fitted from the stored rows.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main"]


def _session(url: str | None) -> Any:
    from gridpilot.benchmarks.db import default_database_url, make_engine, make_session_factory
    from gridpilot.benchmarks.db.migrate import upgrade

    engine = make_engine(url or default_database_url())
    upgrade(engine)
    return make_session_factory(engine)()


def _movingai() -> Path | None:
    import os

    root = os.environ.get("GRIDPILOT_MOVINGAI_DIR")
    return Path(root) if root else None


def _rows(args: argparse.Namespace) -> list[dict[str, Any]]:
    from gridpilot.benchmarks.db.episodes import list_episodes

    with _session(args.database) as session:
        return list_episodes(
            session,
            preset=getattr(args, "preset", None),
            planner=getattr(args, "planner_filter", None),
        )


def _cmd_run(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.db.episodes import done_episode_keys, insert_episode
    from gridpilot.benchmarks.dynamic.presets import cases
    from gridpilot.benchmarks.dynamic.sweep import run_sweep
    from gridpilot.plugins.registry import default_registry

    registry = default_registry()
    planners = args.planner or registry.names()
    chosen = cases(args.preset, movingai=_movingai(), reduced=args.reduced)
    with _session(args.database) as session:
        done = done_episode_keys(session, preset=args.preset)

        def sink(row: dict[str, Any]) -> None:
            insert_episode(session, values=row)
            session.commit()

        made = run_sweep(args.preset, chosen, planners, registry, sink=sink, done=done)
    print(f"{args.preset}: {made} episodes run, {len(done)} already stored")
    return 0


def _cmd_query(args: argparse.Namespace) -> int:
    rows = _rows(args)
    if args.json:
        print(json.dumps(rows, indent=1, default=str))
        return 0
    for r in rows:
        print(
            f"{r['preset']}  {r['group']}  {r['setting']}  {r['planner']}  {r['status']}  "
            f"total {r['total_planning_ms']:.2f} ms  max {r['max_move_planning_ms']:.3f} ms  "
            f"ratio {r['cost_ratio']}"
        )
    return 0


def _print_table(table: list[dict[str, Any]], by: Sequence[str]) -> None:
    head = [
        "planner",
        *by,
        "reached",
        "total_ms",
        "max_move_ms",
        "worst_max_ms",
        "later_max_ms",
        "cost/opt",
    ]
    print("  ".join(f"{h:>12}" for h in head))
    from gridpilot.benchmarks.dynamic.summary import table_cells

    for t in table:
        print("  ".join(f"{c:>12}" for c in table_cells(t, by)))


def _cmd_summary(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.dynamic.report import measure_extras
    from gridpilot.benchmarks.dynamic.summary import claims, setting_table, targets

    rows = _rows(args)
    unknown = [r for r in rows if r["setting"]["kind"] == "unknown"]
    changes = [r for r in rows if r["setting"]["kind"] == "changes"]
    if unknown:
        print("unknown terrain, by sensor radius (CPU ms; medians, worst = max over episodes)")
        _print_table(setting_table(unknown, ["radius"]), ["radius"])
    if changes:
        print("\nchanging terrain, by cells toggled every 5 moves")
        _print_table(setting_table(changes, ["k"]), ["k"])
    extras = measure_extras(_movingai())
    print("\ntargets (unknown terrain, random 256² d=0.25 and the 512² maps, r = 1, 3, 7)")
    for t in [*targets(unknown, extras["floor_ms"]), extras["adstar"]]:
        print(f"  [{'met' if t['met'] else 'NOT met'}] {t['target']}: {t['measured']}")
    print(f"  floor: one replan call with nothing to repair costs {extras['floor']}")
    print(f"  clock noise: {extras['noise']}")
    print("\nclaims")
    for c in claims(rows):
        print(f"  [{'holds' if c['holds'] else 'does NOT hold'}] {c['claim']}: {c['measured']}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.dynamic.report import write_report

    write_report(_rows(args), Path(args.out), movingai=_movingai())
    print(f"report written to {args.out}")
    return 0


def _cmd_fit(args: argparse.Namespace) -> int:
    from gridpilot.selector.dynamic import fit_dynamic

    # Unknown terrain only: its truth is the same for every planner, while the random
    # toggles of a changing world follow each agent's own path (reaching is not
    # comparable there).
    rows = [
        {**r, "instance": r["case_key"]} for r in _rows(args) if r["setting"]["kind"] == "unknown"
    ]
    rule = fit_dynamic(rows, source=args.source)
    for priority, ranked in rule.ranking.items():
        meds = rule.medians[priority]
        print(f"{priority}: " + ", ".join(f"{p} ({meds[p]:.4g})" for p in ranked))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.benchmarks.dynamic",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--database", metavar="URL", help="default: GRIDPILOT_DATABASE_URL")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run")
    p.add_argument("--preset", required=True, choices=["dynamic-unknown", "dynamic-changes"])
    p.add_argument("--reduced", action="store_true")
    p.add_argument("--planner", action="append", metavar="NAME")
    p.set_defaults(handler=_cmd_run)
    p = sub.add_parser("query")
    p.add_argument("--preset")
    p.add_argument("--planner", dest="planner_filter", metavar="NAME")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler=_cmd_query)
    p = sub.add_parser("summary")
    p.set_defaults(handler=_cmd_summary)
    p = sub.add_parser("report")
    p.add_argument("--out", default="docs/dynamic")
    p.set_defaults(handler=_cmd_report)
    p = sub.add_parser("fit")
    p.add_argument("--source", default="dynamic sweep")
    p.set_defaults(handler=_cmd_fit)
    args = parser.parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())

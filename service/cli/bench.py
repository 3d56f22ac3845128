"""Benchmark commands: ``gridpilot bench presets|run|sweeps|results|report``.

Every command that touches the database takes ``--db URL`` (default: the
``GRIDPILOT_DATABASE_URL`` setting, else a SQLite file in the working directory).
``bench run --preset paper`` runs the paper's five presets, one sweep each.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

__all__ = ["register"]


def _add_db(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--db",
        metavar="URL",
        default=None,
        help="database URL (default: GRIDPILOT_DATABASE_URL or ./gridpilot.sqlite3)",
    )


def _csv_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _sweep_ids(text: str) -> list[int] | None:
    if text == "all":
        return None
    try:
        return [int(t) for t in _csv_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected sweep ids like 3 or 1,2,5 or 'all', got {text!r}"
        ) from None


def register(subparsers: Any) -> None:
    bench = subparsers.add_parser("bench", help="run benchmark sweeps and query their results")
    sub = bench.add_subparsers(dest="bench_command", metavar="SUBCOMMAND", required=True)

    p = sub.add_parser("presets", help="list the sweep presets with their parameters")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--ms-per-call",
        type=float,
        default=1.0,
        help="assumed plan() time for the estimate (default 1 ms)",
    )
    p.add_argument("--workers", type=int, default=2, help="workers for the estimate (default 2)")
    p.add_argument(
        "--show", metavar="NAME", help="print this preset as a TOML preset file (--preset-file)"
    )
    # Every bench command takes --db; listing presets reads no database, so it is unused.
    _add_db(p)
    p.set_defaults(handler=_presets)

    p = sub.add_parser("run", help="run (or resume) a sweep")
    p.add_argument(
        "--preset", help="preset name, several comma-separated, or 'paper' for all five"
    )
    p.add_argument(
        "--preset-file",
        metavar="FILE",
        help="a sweep described in TOML (see bench presets --show)",
    )
    p.add_argument(
        "--maps",
        metavar="DIR",
        help="benchmark every map file in DIR (.map with its .map.scen, else random pairs)",
    )
    p.add_argument(
        "--per-map", type=int, default=10, metavar="N", help="instances per map (default 10)"
    )
    p.add_argument(
        "--planners", type=_csv_list, help="comma-separated planner names (default: the preset's)"
    )
    p.add_argument("--instances", type=int, help="instances per setting (default: the preset's)")
    p.add_argument("--repeats", type=int, help="timed repeats per run (default: the preset's)")
    p.add_argument("--workers", type=int, help="worker processes (default: CPU count)")
    p.add_argument("--executor", choices=("local", "dask"), default="local")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler (default: a LocalCluster)"
    )
    p.add_argument("--resume", type=int, metavar="SWEEP_ID", help="continue this sweep")
    p.add_argument(
        "--new", action="store_true", help="start a new sweep even if an unfinished one matches"
    )
    p.add_argument(
        "--report", metavar="DIR", type=Path, help="write the report of the sweeps run here"
    )
    _add_db(p)
    p.set_defaults(handler=_run)

    p = sub.add_parser("sweeps", help="list sweeps")
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    _add_db(p)
    p.set_defaults(handler=_sweeps)

    p = sub.add_parser("results", help="query results, optionally grouped")
    p.add_argument("--sweep", type=_sweep_ids, default=None, help="sweep ids (default: all)")
    p.add_argument(
        "--where",
        action="append",
        default=[],
        metavar="FILTER",
        help="column=value, column<=number, planner=astar|dijkstra; repeatable",
    )
    p.add_argument("--group-by", type=_csv_list, default=None, metavar="COLUMNS")
    p.add_argument("--metric", default="solving_time_ms", help="metric to aggregate (grouped)")
    p.add_argument("--limit", type=int, default=None, help="at most this many rows")
    p.add_argument("--offset", type=int, default=0)
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    _add_db(p)
    p.set_defaults(handler=_results)

    p = sub.add_parser(
        "leaderboard", help="per map or setting, the planners ranked by a metric, pick marked"
    )
    p.add_argument("--sweep", type=int, required=True, metavar="ID", help="the sweep")
    p.add_argument(
        "--metric",
        choices=("solving_time_ms", "memory_kb", "path_cost"),
        default="solving_time_ms",
    )
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    _add_db(p)
    p.set_defaults(handler=_leaderboard)

    p = sub.add_parser(
        "report", help="figures, Table-1-style table and the paper's claims checked"
    )
    p.add_argument(
        "--sweep", type=_sweep_ids, default=None, help="sweep ids, or 'all' (default: all)"
    )
    p.add_argument(
        "--out", type=Path, default=Path("report"), help="output folder (default ./report)"
    )
    _add_db(p)
    p.set_defaults(handler=_report)


def _presets(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.presets import PAPER_PRESETS, estimate_seconds, presets

    items = presets()
    if args.show is not None:
        from gridpilot.benchmarks.preset_files import preset_to_toml
        from gridpilot.benchmarks.presets import get_preset

        sys.stdout.write(preset_to_toml(get_preset(args.show)))  # UnknownPresetError: main()
        return 0
    if args.json:
        print(json.dumps({n: p.describe() for n, p in items.items()}, indent=2))
        return 0
    for name, p in items.items():
        est = estimate_seconds([name], ms_per_call=args.ms_per_call, workers=args.workers)
        print(f"{name}: {p.description}")
        print(f"  varied: {p.varied}; settings: {', '.join(s.label for s in p.settings)}")
        print(
            f"  instances: {p.count_instances()} ({p.instances_per_setting} per setting), "
            f"repeats {p.repeats}, heuristic {p.heuristic}, time limit {p.time_limit_ms:g} ms"
        )
        print(
            f"  planners: {', '.join(p.planners)}"
            + (f" (+ {', '.join(p.references)} if installed)" if p.references else "")
        )
        if p.planner_settings:
            print(
                "  planner settings: "
                + "; ".join(f"{k} {dict(v)}" for k, v in p.planner_settings.items())
            )
        print(
            f"  estimate: {est / 60:.1f} min at {args.ms_per_call:g} ms per plan() call, "
            f"{args.workers} workers"
        )
        print(f"  rationale: {p.rationale}")
    total = estimate_seconds(PAPER_PRESETS, ms_per_call=args.ms_per_call, workers=args.workers)
    print(
        f"\nfull paper experiment (`--preset paper`, six paper planners): {total / 60:.1f} min "
        f"estimated at {args.ms_per_call:g} ms per call on {args.workers} workers"
    )
    return 0


def _run(args: argparse.Namespace) -> int:
    import logging

    from gridpilot.benchmarks.db.base import make_engine, make_session_factory
    from gridpilot.benchmarks.db.migrate import upgrade
    from gridpilot.benchmarks.presets import presets
    from gridpilot.benchmarks.runner import SweepRequest, make_executor, run_preset, run_sweep
    from gridpilot.plugins.errors import did_you_mean

    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    logging.getLogger("alembic").setLevel(logging.WARNING)
    sources = (args.preset, args.preset_file, args.maps, args.resume)
    if sum(x is not None for x in sources) != 1:
        print(
            "gridpilot: error: bench run needs one of --preset NAME, --preset-file FILE, "
            "--maps DIR or --resume SWEEP_ID",
            file=sys.stderr,
        )
        return 2
    if args.preset:
        choices = [*presets(), "paper"]
        unknown = [n for n in args.preset.split(",") if n.strip() not in choices]
        if unknown:
            print(
                f"gridpilot: error: unknown preset {unknown[0]!r}"
                f"{did_you_mean(unknown[0], choices)}; choose from {', '.join(choices)}",
                file=sys.stderr,
            )
            return 2
    executor = make_executor(args.executor, workers=args.workers, scheduler=args.scheduler)
    spec = None
    if args.preset_file is not None:
        from gridpilot.benchmarks.preset_files import preset_to_dict, read_preset_file

        spec = preset_to_dict(read_preset_file(args.preset_file))
    request = SweepRequest(
        preset_spec=spec,
        maps=args.maps,
        per_map=args.per_map,
        planners=_planner_names(args.planners),
        instances=args.instances,
        repeats=args.repeats,
        resume=args.resume,
        new=args.new,
    )
    engine = make_engine(args.db)
    try:
        upgrade(engine)
        if args.preset is None:
            # A resumed sweep that does not exist: SweepNotFoundError, reported by main().
            summaries = [run_sweep(request, engine=engine, executor=executor)]
        else:
            summaries = run_preset(args.preset, request, engine=engine, executor=executor)
        _print_summaries(summaries)
        if args.report is not None:
            from gridpilot.benchmarks.report import write_report

            with make_session_factory(engine)() as session:
                out = write_report(session, [s.sweep_id for s in summaries], args.report)
            print(f"report written to {out['out']}")
    finally:
        engine.dispose()
    return 0


def _planner_names(names: list[str] | None) -> list[str] | None:
    # Planner ids are lower case; ``JPS`` means ``jps``.
    if names is None:
        return None
    from gridpilot.plugins.registry import default_registry

    installed = default_registry().planners
    return [n.lower() if n not in installed and n.lower() in installed else n for n in names]


def _print_summaries(summaries: list[Any]) -> None:
    for s in summaries:
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(s.statuses.items())) or "nothing new"
        print(
            f"sweep {s.sweep_id} ({s.preset}): {s.planned} runs planned, "
            f"{s.already_done} already done, "
            f"{s.written} written ({statuses}) in {s.seconds:.1f} s"
        )
        for f in s.failures:
            print(f"  instance not made: {f['setting']} seed {f['seed']}: {f['reason']}")
    if len(summaries) > 1:
        total = sum(s.seconds for s in summaries)
        print(f"{len(summaries)} sweeps in {total:.0f} s ({total / 60:.1f} min)")


def _emit(rows: list[dict[str, Any]], fmt: str) -> None:
    if fmt == "json":
        print(json.dumps(rows, indent=2, default=str))
        return
    if not rows:
        print("(no rows)")
        return
    cols = list(rows[0])

    def cell(v: Any) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v).replace("\n", " ")[:60]

    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r[c] is None else r[c] for c in cols])
        sys.stdout.write(buf.getvalue())
        return
    table = [[cell(r[c]) for c in cols] for r in rows]
    widths = [max(len(c), *(len(t[i]) for t in table)) for i, c in enumerate(cols)]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)))
    for t in table:
        print("  ".join(v.ljust(w) for v, w in zip(t, widths, strict=True)))


def _with_session(url: str | None) -> Any:
    from contextlib import contextmanager

    from gridpilot.benchmarks.db.base import make_engine, make_session_factory
    from gridpilot.benchmarks.db.migrate import upgrade

    @contextmanager
    def cm() -> Any:
        engine = make_engine(url)
        try:
            upgrade(engine)
            with make_session_factory(engine)() as session:
                yield session
        finally:
            engine.dispose()

    return cm()


def _sweeps(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.queries import list_sweeps

    with _with_session(args.db) as session:
        rows = list_sweeps(session)
    for r in rows:
        r["planners"] = ",".join(r["planners"])
    _emit(rows, args.format)
    return 0


def _results(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.queries import QueryError, grouped_results, parse_filter, result_rows

    try:
        filters = [parse_filter(w) for w in args.where]
        with _with_session(args.db) as session:
            if args.group_by:
                rows = grouped_results(
                    session,
                    group_by=args.group_by,
                    metric=args.metric,
                    sweeps=args.sweep,
                    filters=filters,
                    offset=args.offset,
                    limit=args.limit,
                )
            else:
                rows = result_rows(
                    session,
                    sweeps=args.sweep,
                    filters=filters,
                    offset=args.offset,
                    limit=args.limit,
                )
    except QueryError as exc:
        print(f"gridpilot: error: {exc}", file=sys.stderr)
        return 2
    _emit(rows, args.format)
    return 0


def _report(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.queries import list_sweeps
    from gridpilot.benchmarks.report import write_report

    with _with_session(args.db) as session:
        # By default every sweep with results: an empty one has nothing to draw.
        every = [s["id"] for s in list_sweeps(session) if s["done"]]
        ids = args.sweep if args.sweep is not None else every
        if not ids:
            print("gridpilot: error: no sweeps in this database", file=sys.stderr)
            return 2
        out = write_report(session, ids, args.out)  # SweepNotFoundError: reported by main()
    held = sum(1 for c in out["claims"] if c["holds"] is True)
    failed = sum(1 for c in out["claims"] if c["holds"] is False)
    print(f"{len(out['figures'])} figure files, table.md, claims.md and README.md in {out['out']}")
    print(
        f"paper claims: {held} hold, {failed} do not, "
        f"{len(out['claims']) - held - failed} not checked"
    )
    return 0


def _leaderboard(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.report import aggregate, leaderboard

    with _with_session(args.db) as session:
        try:
            agg = aggregate(session, args.sweep)
        except LookupError as exc:
            print(f"gridpilot: error: {exc}", file=sys.stderr)
            return 2
    rows = leaderboard(agg, args.metric)
    if args.format == "table":
        for r in rows:
            r["pick"] = "*" if r["pick"] else ""
    _emit(rows, args.format)
    return 0

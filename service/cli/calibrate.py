"""Selector calibration commands: ``gridpilot calibrate`` and ``gridpilot calibrations``.

``calibrate`` fits a selector (``threshold``: the paper's rule with its distance
re-fitted; ``tree``: a cost-sensitive decision tree over every feature) from the
results of benchmark sweeps, stores it with its provenance and, with ``--activate``,
makes it the one the service uses for priority requests. ``--evaluate`` prints the
cross-validated scores of the paper rule, the threshold and the tree side by side;
``--report FILE`` writes the paper's Table 1 layout with the new selector's picks.
"""

from __future__ import annotations

import argparse
import json
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["register"]


def _sweep_ids(text: str) -> list[int] | None:
    if text == "all":
        return None
    try:
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected sweep ids like 3 or 1,2,5 or 'all', got {text!r}"
        ) from None


def _add_db(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--db",
        metavar="URL",
        default=None,
        help="database URL (default: GRIDPILOT_DATABASE_URL or ./gridpilot.sqlite3)",
    )


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "calibrate", help="fit the planner selector from benchmark sweeps and store it"
    )
    p.add_argument(
        "--sweeps",
        type=_sweep_ids,
        default=None,
        metavar="IDS",
        help="sweep ids to fit from, e.g. 1,2,5 (default: all sweeps)",
    )
    p.add_argument("--method", choices=("threshold", "tree"), default="threshold")
    p.add_argument("--activate", action="store_true", help="make it the active calibration")
    p.add_argument(
        "--evaluate",
        action="store_true",
        help="cross-validate paper, threshold and tree by instance group and print the table",
    )
    p.add_argument("--folds", type=int, default=5, help="cross-validation folds (default 5)")
    p.add_argument(
        "--report",
        type=Path,
        default=None,
        metavar="FILE",
        help="write a Markdown report: the evaluation and the Table 1 layout with the picks",
    )
    p.add_argument("--note", default=None, help="free text stored with the calibration")
    p.add_argument("--json", action="store_true", help="print the stored calibration as JSON")
    _add_db(p)
    p.set_defaults(handler=_calibrate)

    p = subparsers.add_parser("calibrations", help="list stored selector calibrations")
    p.add_argument("--json", action="store_true", help="print JSON")
    _add_db(p)
    p.set_defaults(handler=_calibrations)


@contextmanager
def _session(url: str | None) -> Any:
    from gridpilot.benchmarks.db.base import make_engine, make_session_factory
    from gridpilot.benchmarks.db.migrate import upgrade

    engine = make_engine(url)
    try:
        upgrade(engine)
        with make_session_factory(engine).begin() as session:
            yield session
    finally:
        engine.dispose()


def _installed() -> dict[str, str]:
    from gridpilot.plugins.registry import default_registry

    return {info.name: str(info.planner.version) for info in default_registry()}


def _calibrate(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.calibration_store import (
        calibrate,
        calibration_summary,
        instance_labels,
        load_observations,
    )
    from gridpilot.selector.calibrated import CalibratedSelector
    from gridpilot.selector.evaluation import Scores, render_scores
    from gridpilot.selector.paper import Priority
    from gridpilot.selector.report import table1_markdown

    with _session(args.db) as session:
        # No results or too few groups: a CalibrationInputError, reported by main().
        fitted = calibrate(
            session,
            sweep_ids=args.sweeps,
            method=args.method,
            evaluate=args.evaluate or args.report is not None,
            activate=args.activate,
            folds=args.folds,
            note=args.note,
        )
        summary = calibration_summary(fitted.record, installed=_installed())
        table1 = None
        if args.report is not None:
            observations = load_observations(session, sweep_ids=args.sweeps)
            selector = CalibratedSelector(fitted.model, f"calibration:{fitted.record.id}")
            labels = instance_labels(session, instance_ids=[o.instance_id for o in observations])
            table1 = table1_markdown(observations, selector, extra=labels)
    scores = [
        Scores(
            **{
                **s,
                "priority": Priority(s["priority"]),
                "sbs": tuple(s["sbs"]),
            }
        )
        for s in fitted.scores
    ]
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        state = "active" if summary["active"] else "inactive"
        print(
            f"calibration {summary['id']} ({summary['method']}, {state}) fitted on "
            f"{fitted.observations} results from sweeps {summary['sweeps']}"
        )
        for priority, rule in fitted.model.rules.items():
            print(f"  {priority}: {_describe(rule)}")
        if scores:
            print()
            print(render_scores(scores, fmt="text"))
    if args.report is not None:
        assert table1 is not None
        md = render_scores(scores) if scores else None
        parts = [f"# Calibration {summary['id']} ({summary['method']})", ""]
        if md:
            parts += ["## Held-out evaluation (cross-validated by instance group)", "", md, ""]
        parts += ["## Picks in the paper's Table 1 layout", "", table1, ""]
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text("\n".join(parts), encoding="utf-8")
        print(f"report written to {args.report}")
    return 0


def _describe(rule: Any) -> str:
    from gridpilot.selector.calibrated import Leaf, Split, ThresholdRule

    if isinstance(rule, ThresholdRule):
        if not rule.thresholds:
            return f"always {rule.planners[0]}"
        bounds = ", ".join(f"{t:.3f}" for t in rule.thresholds)
        return f"{rule.feature} cut at {bounds} -> {' | '.join(rule.planners)}"

    def walk(node: Split | Leaf) -> str:
        if isinstance(node, Leaf):
            return node.planner
        return f"({node.feature} < {node.threshold:.3f} ? {walk(node.left)} : {walk(node.right)})"

    return walk(rule.root)


def _calibrations(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.calibration_store import calibration_summary, list_calibrations

    installed = _installed()
    with _session(args.db) as session:
        rows = [calibration_summary(r, installed=installed) for r in list_calibrations(session)]
    if args.json:
        print(json.dumps(rows, indent=2, sort_keys=True))
        return 0
    if not rows:
        print("no calibrations stored; the selector uses the paper's rule")
        return 0
    for r in rows:
        flags = []
        if r["active"]:
            flags.append("ACTIVE")
        if r["stale"]:
            flags.append("STALE: " + ", ".join(sorted(r["stale_planners"])))
        print(
            f"{r['id']:>4}  {r['method']:<9}  sweeps {','.join(map(str, r['sweeps'])):<12}  "
            f"{r['created_at']}  {' '.join(flags)}"
        )
    return 0

"""``gridpilot scen FILE.scen`` for version-2 (dynamic-track) scenario files.

The ``scen`` command hands a file whose first line is ``version 2`` here: the file
names its own patch file and the map starts free, so no map argument is taken.
Exit code 1 on any disagreement, as for version-1 files.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["run_scen2"]


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"


def run_scen2(args: argparse.Namespace, planner: Any, params: Any, budget: Any) -> int:
    """Replay ``args.map`` (the scenario) with ``planner``; prints rows and the summary."""
    from gridpilot.benchmarks.scen2_replay import replay
    from gridpilot.plugins.errors import GridFormatError, GridTooLargeError
    from gridpilot.plugins.scen2 import read_scen2

    if args.scen is not None:
        raise GridFormatError(
            f"{Path(args.map).name} is a version 2 scenario: it names its own patch file "
            "and its map starts free; give only the .scen file"
        )
    scenario = read_scen2(args.map)
    cells = scenario.width * scenario.height
    if cells > args.max_cells:
        raise GridTooLargeError(cells, args.max_cells)
    result = replay(scenario, planner, params, budget)
    summary = {
        "planner": planner.name,
        "scen": Path(args.map).name,
        "version": "2",
        **result.summary(),
    }
    if args.json:
        out = {"summary": summary, "queries": result.queries, "pastes": result.pastes}
        print(json.dumps(out, indent=2, allow_nan=False))
        return 1 if summary["disagree"] else 0
    for row in result.queries:
        if args.quiet and row["outcome"] == "agree":
            continue
        cost = "-" if row["cost"] is None else f"{row['cost']:.5f}"
        ref = "-1" if row["reference"] is None else f"{row['reference']:.5f}"
        verdict = "ok" if row["outcome"] == "agree" else "DISAGREE"
        reused = "  reused" if row.get("reused_state") else ""
        print(
            f"line {row['line']:>5}  {tuple(row['start'])} -> {tuple(row['goal'])}  "
            f"reference {ref}  cost {cost}  {row['status']}  {_ms(row['query_ms'])} ms"
            f"{reused}  {verdict}"
        )
    print(
        f"{planner.name} on {summary['scen']}: {summary['run']} queries, {summary['agree']} "
        f"agree, {summary['disagree']} disagree; {summary['pastes']} patches "
        f"({summary['changed_cells']} cells changed, {summary['told_session']} told to a "
        f"session); query median {_ms(summary['median_query_ms'])} ms, max "
        f"{_ms(summary['max_query_ms'])} ms; absorb median {_ms(summary['median_absorb_ms'])} "
        f"ms, max {_ms(summary['max_absorb_ms'])} ms; first 20 units median "
        f"{_ms(summary['median_first20_ms'])} ms; longest step {_ms(summary['max_step_ms'])} ms; "
        f"{summary['reused_state']} queries reused a session"
    )
    return 1 if summary["disagree"] else 0

"""Fit the calibration that ships as ``selector/default_calibration.json``.

Input: a benchmark database holding the paper presets and ``movingai`` swept with
every built-in (the shipped file used ``gridpilot bench run --preset
paper-grid-size,paper-distance,paper-density,paper-walls,paper-wall-length,movingai
--instances 3 --repeats 3``: the repository commits figures, not result rows).
A tree is fitted on every planner for ``path_cost`` and ``memory``; for
``solving_time`` the real-time family (declared on the planner class) is left out
of the candidates, because its answer is an executed trajectory, several times the
optimal cost, and on maps unlike the training data (the MovingAI maze) its time
is several times the fastest planner's (``scripts/check_default_selector.py``).

``--real-time-within RATIO`` fits ``solving_time`` with the real-time family, each
of its runs counted as a failure where the trajectory costs more than RATIO times
the instance's best planned path: the experiment behind keeping them out
(``scripts/measure_realtime_trap.py`` shows where the rule it learns goes wrong).
It prints the ``solving_time`` rule; write it elsewhere with ``--out``.

Run: ``python scripts/fit_default_calibration.py --db URL [--out FILE]
[--real-time-within RATIO]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from datetime import UTC, datetime
from pathlib import Path

from gridpilot.benchmarks.calibration_store import load_observations
from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.plugins.contract import Family
from gridpilot.plugins.registry import load_registry
from gridpilot.selector import Priority
from gridpilot.selector.calibrated import CalibrationModel
from gridpilot.selector.fitting import fit, fit_tree
from gridpilot.selector.rows import Observation


def _capped(
    observations: list[Observation], real_time: set[str], ratio: float
) -> list[Observation]:
    # The real-time runs whose trajectory costs more than ratio x the best planned
    # path on the instance count as failures (worst, see selector.rows).
    best: dict[str, float] = {}
    for o in observations:
        if o.planner not in real_time and o.status == "found" and o.path_cost is not None:
            best[o.instance_id] = min(best.get(o.instance_id, math.inf), o.path_cost)
    out = []
    for o in observations:
        limit = ratio * best.get(o.instance_id, math.inf)
        if o.planner in real_time and o.status == "found" and (o.path_cost or 0.0) > limit:
            o = dataclasses.replace(o, status="fault")
        out.append(o)
    over = sum(1 for a, b in zip(observations, out, strict=True) if a is not b)
    print(f"real-time runs over {ratio}x the best path: {over} of "
          f"{sum(o.planner in real_time for o in observations)}")  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--db", required=True)
    parser.add_argument("--out", type=Path, default=Path("selector/default_calibration.json"))
    parser.add_argument("--real-time-within", type=float, metavar="RATIO")
    args = parser.parse_args()
    with make_session_factory(make_engine(args.db))() as session:
        observations = load_observations(session)
    registry = load_registry()
    real_time = {i.name for i in registry if i.planner.family is Family.REAL_TIME}
    everyone = fit(observations, "tree")
    # A leaf needs ten instances (three settings at three instances each): with fewer,
    # an 8-instance A* leaf won the training fit and lost on every MovingAI map.
    if args.real_time_within is None:
        timed = [o for o in observations if o.planner not in real_time]
    else:
        timed = _capped(observations, real_time, args.real_time_within)
    planned = fit_tree(timed, min_leaf=10)
    rules = dict(everyone.rules)
    rules[Priority.SOLVING_TIME] = planned.rules[Priority.SOLVING_TIME]
    model = CalibrationModel(
        method="tree",
        rules=rules,
        planner_versions=everyone.planner_versions,
        feature_names=everyone.feature_names,
        params=everyone.params,
    )
    out = {
        "provenance": {
            "method": "tree; solving_time fitted without the real-time family",
            "fitted_on": "paper presets and movingai, 3 instances a setting, 3 repeats",
            "results": len(observations),
            "created": datetime.now(UTC).date().isoformat(),
            "evaluation": "gridpilot calibrate --evaluate on the same data; "
            "scripts/check_default_selector.py on the MovingAI sample maps",
        },
        "model": model.to_json(),
    }
    if args.real_time_within is not None:
        out["provenance"]["method"] = (
            f"tree; solving_time with the real-time family counted within "
            f"{args.real_time_within}x of the best path (an experiment, not the shipped one)"
        )
        print(json.dumps(out["model"]["rules"]["solving_time"]))
    args.out.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.out}: {len(observations)} results")


if __name__ == "__main__":
    main()

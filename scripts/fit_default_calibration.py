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

Run: ``python scripts/fit_default_calibration.py --db URL [--out FILE]``.
"""

from __future__ import annotations

import argparse
import json
from datetime import UTC, datetime
from pathlib import Path

from gridpilot.benchmarks.calibration_store import load_observations
from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.plugins.contract import Family
from gridpilot.plugins.registry import load_registry
from gridpilot.selector import Priority
from gridpilot.selector.calibrated import CalibrationModel
from gridpilot.selector.fitting import fit, fit_tree


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--db", required=True)
    parser.add_argument("--out", type=Path, default=Path("selector/default_calibration.json"))
    args = parser.parse_args()
    with make_session_factory(make_engine(args.db))() as session:
        observations = load_observations(session)
    registry = load_registry()
    real_time = {i.name for i in registry if i.planner.family is Family.REAL_TIME}
    everyone = fit(observations, "tree")
    # A leaf needs ten instances (three settings at three instances each): with fewer,
    # an 8-instance A* leaf won the training fit and lost on every MovingAI map.
    planned = fit_tree([o for o in observations if o.planner not in real_time], min_leaf=10)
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
    args.out.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.out}: {len(observations)} results")


if __name__ == "__main__":
    main()

"""Does a planner's one-shot time depend on what ran before it? (a script, not a test)

A plan that allocates map-sized arrays per call is timed by how the allocator was
left: once big blocks were freed, glibc serves later big allocations from heap
pages already faulted in. For each planner this times ``measure`` (median of three
repeats after a warm-up, 2 s limit) on ``--scenarios`` scenarios of one MovingAI
map (spread over the buckets) in two conditions, each in a new process:

* ``alone``: the planner only;
* ``after X``: on each scenario the ``measure`` of X first, the first of the
  ``--before`` planners that is not the planner timed.

Each condition runs ``--rounds`` times; the table gives the median over rounds of
each scenario's figure, and a digest of the paths and expansions (the same in both
conditions: only the time may differ). With ``--src LABEL=DIR`` (repeatable) every
condition runs once per source tree (``PYTHONPATH=DIR``), to compare two branches.

Run: ``python scripts/measure_allocator_state.py --map random512-10-0.map
[--planners lrtastar rtaastar] [--before dstar_lite lpastar] [--src main=../main/src ...]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
from typing import Any

LIMIT = 2000.0  # ms


def _child(map_path: str, name: str, before: str, scenarios: int) -> None:
    # One condition in this process: prints the per-scenario medians and a digest.
    from gridpilot.plugins.contract import Budget, Problem
    from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
    from gridpilot.plugins.harness import measure
    from gridpilot.plugins.registry import load_registry

    grid = read_movingai_map(map_path)
    rows = spread_over_buckets(read_scenarios(map_path + ".scen", grid), scenarios)
    registry = load_registry()
    planner = registry.get(name)
    other = registry.get(before) if before != "-" else None
    budget = Budget(time_limit_ms=LIMIT)
    times, digest = [], hashlib.sha1()
    for s in rows:
        problem = Problem(grid, s.start, s.goal)
        if other is not None:
            measure(other, problem, None, budget, repeats=3, memory=False)
        m = measure(planner, problem, None, budget, repeats=3, memory=False)
        times.append(m.metrics.solving_time_ms)
        digest.update(m.result.path.tobytes())
        digest.update(f"{m.result.status} {m.result.expansions}".encode())
    print(json.dumps({"ms": times, "digest": digest.hexdigest()[:8]}))


def _run(
    src: str | None, args: argparse.Namespace, name: str, before: str | None
) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = src
    cmd = [sys.executable, __file__, "--child", "--map", args.map, "--planners", name,
           "--scenarios", str(args.scenarios)]  # fmt: skip
    cmd += ["--before", before or "-"]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", required=True, help="a MovingAI .map (its .scen beside it)")
    parser.add_argument("--planners", nargs="+", default=["lrtastar", "rtaastar"])
    parser.add_argument("--before", nargs="+", default=["dstar_lite", "lpastar"])
    parser.add_argument("--scenarios", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--src", action="append", default=[], metavar="LABEL=DIR")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(args.map, args.planners[0], args.before[0], args.scenarios)
        return
    trees = [tuple(s.split("=", 1)) for s in args.src] or [("", None)]
    print(f"{'code':<8} {'planner':<10} {'condition':<18} "
          + " ".join(f"{'s' + str(i + 1):>6}" for i in range(args.scenarios))
          + "  digest")  # fmt: skip
    for name in args.planners:
        before = next(b for b in args.before if b != name)
        for label, src in trees:
            for condition, first in (("alone", None), (f"after {before}", before)):
                runs = [_run(src, args, name, first) for _ in range(args.rounds)]
                medians = [statistics.median(r["ms"][i] for r in runs)
                           for i in range(args.scenarios)]  # fmt: skip
                digests = sorted({r["digest"] for r in runs})
                print(f"{label:<8} {name:<10} {condition:<18} "
                      + " ".join(f"{t:6.2f}" for t in medians)
                      + "  " + ",".join(digests))  # fmt: skip


if __name__ == "__main__":
    main()

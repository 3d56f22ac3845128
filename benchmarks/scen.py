"""Checking a planner against a MovingAI ``.scen`` file's optimal lengths.

:func:`load_scen_pair` reads a map and its scenario file, naming the file at fault
(a missing file, the two given in the wrong order, a row outside the map);
:func:`check_scenarios` runs the planner once per chosen scenario through the
measuring harness's batch path and says, row by row, whether its path cost agrees with the
file's length. Rows whose start or goal is not passable (the legacy Warcraft III
rows for other kinds of unit) are skipped, not failed. ``gridpilot scen`` is a thin
printer over these two.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.errors import GridFormatError, GridpilotError, PlannerFault
from gridpilot.plugins.formats import Scenario, load_grid_file, parse_scenarios
from gridpilot.plugins.formats import spread_over_buckets as _spread
from gridpilot.plugins.grid import DEFAULT_MAX_CELLS, Grid
from gridpilot.plugins.harness import PlanOutcome, memory_peak_kb, plan_many

__all__ = ["OUTCOMES", "ScenCheck", "check_scenarios", "load_scen_pair"]

#: A row's outcome: the cost matches, it does not (or the run failed), or not run.
OUTCOMES = ("agree", "disagree", "skipped")


def _first_word(path: Path) -> str:
    try:
        with path.open(encoding="ascii", errors="replace") as f:
            return f.readline().strip().split(" ", 1)[0]
    except (FileNotFoundError, IsADirectoryError):
        return ""


def load_scen_pair(
    map_path: str | Path, scen_path: str | Path, *, max_cells: int | None = DEFAULT_MAX_CELLS
) -> tuple[Grid, list[Scenario]]:
    """The map's grid and its scenarios, every row checked to lie on the map.

    Raises
    ------
    GridFormatError
        A file is missing or malformed, the two files are swapped, or a row's start
        or goal lies outside the map; the message names the file.
    """
    map_path, scen_path = Path(map_path), Path(scen_path)
    if _first_word(map_path) == "version":
        raise GridFormatError(
            f"map file {str(map_path)!r} is a scenario file (it starts with 'version'); "
            "give the .map file first and its .map.scen file second"
        )
    if _first_word(scen_path) in {"type", "height", "width"}:
        raise GridFormatError(
            f"scenario file {str(scen_path)!r} is a map file (it starts with a map header); "
            "give the .map file first and its .map.scen file second"
        )
    grid = load_grid_file(map_path, max_cells=max_cells)
    try:
        text = scen_path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise GridFormatError(f"scenario file {str(scen_path)!r} does not exist") from None
    except (IsADirectoryError, UnicodeDecodeError):
        raise GridFormatError(f"scenario file {str(scen_path)!r} is not a text file") from None
    try:
        scenarios = parse_scenarios(text, width=grid.width, height=grid.height)
    except GridFormatError as exc:
        raise GridFormatError(f"{exc} (in scenario file {str(scen_path)!r})") from None
    for sc in scenarios:
        for which, cell in (("start", sc.start), ("goal", sc.goal)):
            if not grid.in_bounds(cell):
                raise GridFormatError(
                    f"scenario {which} {cell} is outside the {grid.width}x{grid.height} map "
                    f"(in scenario file {str(scen_path)!r})",
                    line=sc.line,
                )
    return grid, scenarios


@dataclass(frozen=True, slots=True)
class ScenCheck:
    """The rows run (dicts with ``outcome``, see :data:`OUTCOMES`) and their counts."""

    planner: str
    in_file: int
    rows: list[dict[str, Any]] = field(default_factory=list)

    def count(self, outcome: str) -> int:
        return sum(r["outcome"] == outcome for r in self.rows)

    @property
    def median_time_ms(self) -> float | None:
        times = [r["time_ms"] for r in self.rows if "time_ms" in r]
        return statistics.median(times) if times else None

    def summary(self) -> dict[str, Any]:
        """Counts and times, as ``gridpilot scen --json`` prints them."""
        times = [r["time_ms"] for r in self.rows if "time_ms" in r]
        return {
            "planner": self.planner,
            "scenarios_in_file": self.in_file,
            "run": len(self.rows),
            **{k: self.count(k) for k in OUTCOMES},
            "median_time_ms": self.median_time_ms,
            "total_time_ms": sum(times),
        }


def _head(grid: Grid, sc: Scenario) -> dict[str, Any]:
    row: dict[str, Any] = {
        "line": sc.line,
        "bucket": sc.bucket,
        "start": list(sc.start),
        "goal": list(sc.goal),
        "optimal": sc.optimal_length,
    }
    blocked = [w for w, c in (("start", sc.start), ("goal", sc.goal)) if not grid.is_free(c)]
    if blocked:
        row.update(outcome="skipped", reason=f"{' and '.join(blocked)} not passable")
    return row


def _fill(
    row: dict[str, Any],
    sc: Scenario,
    answer: PlanOutcome | GridpilotError,
    memory_kb: float | None,
    memory: bool,
) -> None:
    if isinstance(answer, PlannerFault):
        row.update(outcome="disagree", status="fault", cost=None, reason=str(answer))
        return
    if isinstance(answer, GridpilotError):
        row.update(outcome="disagree", status="error", cost=None, reason=str(answer))
        return
    m = answer.metrics
    cost = m["path_cost"]
    ok = answer.status is Status.FOUND and cost is not None and sc.agrees(cost)
    row.update(
        outcome="agree" if ok else "disagree",
        status=str(answer.status),
        cost=cost,
        time_ms=m["solving_time_ms"],
        expansions=m["expansions"],
    )
    if memory:
        row["memory_kb"] = memory_kb


#: Scenarios per batch: rows are reported (``on_row``) a batch at a time.
BATCH = 256


def check_scenarios(
    planner: Planner,
    params: Any,
    budget: Budget,
    grid: Grid,
    scenarios: list[Scenario],
    *,
    limit: int | None = None,
    memory: bool = False,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> ScenCheck:
    """Run ``planner`` on at most ``limit`` scenarios, spread evenly over the buckets.

    The scenarios run in batches through :func:`~gridpilot.plugins.harness.plan_many`
    (the path of the service's batch queries): each once, each checked and measured
    by the harness. With ``memory``, ``memory_kb`` is the planner's own accounting
    where it keeps one, else a tracemalloc run of its own per scenario. ``on_row``
    sees each row as soon as its batch is done (for progress output).
    """
    chosen = _spread(scenarios, limit)
    # One uncounted warm-up (JIT load, caches), then one timed run per scenario:
    # re-warming for every row would double the work for nothing.
    for sc in chosen:
        if grid.is_free(sc.start) and grid.is_free(sc.goal):
            planner.plan(Problem(grid, sc.start, sc.goal), params, budget)
            break
    check = ScenCheck(planner.name, len(scenarios))
    for at in range(0, len(chosen), BATCH):
        part = chosen[at : at + BATCH]
        rows = [_head(grid, sc) for sc in part]
        runnable = [i for i, row in enumerate(rows) if "outcome" not in row]
        problems = [Problem(grid, part[i].start, part[i].goal) for i in runnable]
        answers = plan_many(planner, problems, params, budget)
        for i, problem, answer in zip(runnable, problems, answers, strict=True):
            memory_kb = None
            if memory and isinstance(answer, PlanOutcome):
                memory_kb = answer.metrics["memory_kb"]
                if memory_kb is None and answer.status is not Status.BUDGET_EXHAUSTED:
                    memory_kb = memory_peak_kb(planner, problem, params, budget)
            _fill(rows[i], part[i], answer, memory_kb, memory)
        for row in rows:
            check.rows.append(row)
            if on_row is not None:
                on_row(row)
    return check

"""``gridpilot planners``, ``plan`` and ``scen``, run in-process through ``service.cli.main``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

import pydantic
import pytest

import gridpilot.plugins.registry as registry_module
from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.contract import Budget, Family, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.registry import BrokenPlugin, PlannerInfo, Registry
from gridpilot.service.cli import main

SQRT2 = 2**0.5


class TunedPlanner(Planner):
    """A* behind a planner that has parameters to get wrong; counts its calls."""

    name: ClassVar[str] = "tuned"
    family: ClassVar[Family] = Family.OPTIMAL
    version: ClassVar[str] = "0.1"
    calls: ClassVar[int] = 0

    class Params(PlannerParams):
        weight: float = pydantic.Field(1.0, ge=1.0, le=10.0, description="heuristic weight")
        label: str = "x"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        TunedPlanner.calls += 1
        return AStarPlanner().plan(problem, AStarPlanner.Params(), budget)


@pytest.fixture
def tuned_registry(monkeypatch: pytest.MonkeyPatch) -> Registry:
    real = registry_module.load_registry()
    infos = dict(real.planners)
    infos["tuned"] = PlannerInfo("tuned", TunedPlanner(), "tests", "0", "tests:TunedPlanner")
    broken = BrokenPlugin("wreck", "wreck-dist", "9.9", "wreck:Nope", "import failed: boom")
    registry = Registry(infos, (broken,))
    monkeypatch.setattr(registry_module, "default_registry", lambda: registry)
    monkeypatch.setattr(registry_module, "load_registry", lambda **kw: registry)
    TunedPlanner.calls = 0
    return registry


@pytest.fixture
def rows_map(tmp_path: Path) -> Path:
    path = tmp_path / "room.txt"
    path.write_text("....\n.#..\n....\n")
    return path


@pytest.fixture
def walled_map(tmp_path: Path) -> Path:
    path = tmp_path / "walled.map"
    path.write_text("type octile\nheight 3\nwidth 4\nmap\n..@.\n..@.\n..T.\n")
    return path


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --- planners ---


def test_planners_json_lists_builtins_with_params(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "planners", "--json")
    assert code == 0
    data = json.loads(out)
    by_name = {p["name"]: p for p in data["planners"]}
    assert {"astar", "dijkstra"} <= set(by_name)
    astar = by_name["astar"]
    assert astar["family"] == "optimal" and astar["distribution"] == "gridpilot"
    assert astar["version"] and astar["params_defaults"] == {}
    assert isinstance(data["broken"], list)


def test_planners_text_shows_params_and_broken_plugins(
    capsys: pytest.CaptureFixture[str], tuned_registry: Registry
) -> None:
    code, out, _ = run(capsys, "planners")
    assert code == 0
    assert "tuned  0.1  [optimal]" in out
    assert "--param weight=1.0  (number)  heuristic weight" in out
    assert "BROKEN wreck" in out and "import failed: boom" in out
    data = json.loads(run(capsys, "planners", "--json")[1])
    assert data["broken"][0]["error"] == "import failed: boom"


# --- plan ---


def test_plan_json(capsys: pytest.CaptureFixture[str], rows_map: Path) -> None:
    code, out, _ = run(capsys, "plan", "--map", str(rows_map), "--start", "0,1",
                       "--goal", "3,1", "--repeats", "3", "--json")  # fmt: skip
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "found" and data["planner"] == "astar"
    assert data["path"][0] == [0, 1] and data["path"][-1] == [3, 1]
    metrics = data["metrics"]
    assert metrics["path_cost"] == pytest.approx(3 + SQRT2)
    assert metrics["path_length"] == len(data["path"]) == 5
    assert metrics["repeats"] == 3 and metrics["expansions"] > 0
    assert metrics["solving_time_ms"] > 0 and metrics["memory_kb"] > 0


@pytest.mark.parametrize(
    ("options", "cost"),
    [([], 3 + SQRT2), (["--movement", "4-connected"], 5.0),
     (["--movement", "8-connected-corner-cutting", "--heuristic", "euclidean"], 1 + 2 * SQRT2)],
    ids=["default", "4-connected", "corner-cutting"],
)  # fmt: skip
def test_plan_options(
    capsys: pytest.CaptureFixture[str], rows_map: Path, options: list[str], cost: float
) -> None:
    code, out, _ = run(capsys, "plan", "--map", str(rows_map), "--start", "0,0",
                       "--goal", "3,2", "--planner", "dijkstra", "--json", *options)  # fmt: skip
    assert code == 0
    assert json.loads(out)["metrics"]["path_cost"] == pytest.approx(cost)


def test_plan_text_summary(capsys: pytest.CaptureFixture[str], rows_map: Path) -> None:
    code, out, _ = run(capsys, "plan", "--map", str(rows_map), "--start", "0,0", "--goal", "3,2")
    assert code == 0
    assert "status      found" in out and "path_cost   4.414214" in out
    assert "expansions" in out and "(0,0)" in out


def test_plan_no_path_is_a_result_not_an_error(
    capsys: pytest.CaptureFixture[str], walled_map: Path
) -> None:
    code, out, _ = run(capsys, "plan", "--map", str(walled_map), "--start", "0,0",
                       "--goal", "3,0", "--json")  # fmt: skip
    data = json.loads(out)
    assert code == 0 and data["status"] == "no_path" and data["path"] == []
    assert data["metrics"]["path_cost"] is None


def test_plan_params_reach_the_planner(
    capsys: pytest.CaptureFixture[str], rows_map: Path, tuned_registry: Registry
) -> None:
    code, out, _ = run(capsys, "plan", "--map", str(rows_map), "--start", "0,0", "--goal",
                       "3,2", "--planner", "tuned", "--param", "weight=2.5", "--param",
                       "label=two words", "--json", "--no-memory")  # fmt: skip
    data = json.loads(out)
    assert code == 0 and data["params"] == {"weight": 2.5, "label": "two words"}
    assert TunedPlanner.calls == 2  # warm-up and one timed run; no memory run


# --- the bad-input catalogue: exit 2, the typed error's message, no traceback ---


def bad(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    ("make_args", "fragments"),
    [
        (lambda t, m: ["--map", bad(t, "r.txt", "...\n..\n"), "--start", "0,0", "--goal", "1,0"],
         ["line 2, column 3", "row has 2 cells"]),
        (lambda t, m: ["--map", bad(t, "u.txt", "...\n.x.\n"), "--start", "0,0", "--goal", "1,0"],
         ["line 2, column 2", "unknown cell character 'x'"]),
        (lambda t, m: ["--map", bad(t, "h.map", "type octile\nheight 3\nwidth 2\nmap\n..\n..\n"),
                       "--start", "0,0", "--goal", "1,0"],
         ["header says height 3 but the map has 2 rows"]),
        (lambda t, m: ["--map", bad(t, "k.map", "type octile\nhieght 2\nwidth 2\nmap\n..\n..\n"),
                       "--start", "0,0", "--goal", "1,0"],
         ["line 2, column 1", "unexpected header line 'hieght 2'"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "4,1"],
         ["goal (4, 1) is outside the 4x3 grid", "x must be in 0..3"]),
        (lambda t, m: ["--map", m, "--start", "1,1", "--goal", "0,0"],
         ["start (1, 1) is on a blocked cell"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--planner", "nope"],
         ["unknown planner 'nope'", "installed planners: ", "astar", "dijkstra"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--planner", "tuned",
                       "--param", "weight=heavy"],
         ["bad parameters for planner 'tuned'", "weight: Input should be a valid number"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--planner", "tuned",
                       "--param", "weight=0.5"],
         ["weight: Input should be greater than or equal to 1"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--planner", "tuned",
                       "--param", "speed=3"],
         ["speed: Extra inputs are not permitted"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--max-cells", "11"],
         ["grid has 12 cells, over the limit of 11"]),
        (lambda t, m: ["--map", m + ".missing", "--start", "0,0", "--goal", "1,0"],
         ["does not exist"]),
        (lambda t, m: ["--map", m, "--start", "0,0", "--goal", "1,0", "--planner", "wreck"],
         ["planner 'wreck' is installed but failed to load: import failed: boom"]),
    ],
    ids=["ragged-rows", "unknown-char", "header-height", "header-keyword", "out-of-bounds",
         "blocked", "unknown-planner", "param-wrong-type", "param-out-of-range",
         "param-unknown", "over-cell-limit", "missing-file", "broken-planner"],
)  # fmt: skip
def test_bad_input_exits_2_with_the_message(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    rows_map: Path,
    tuned_registry: Registry,
    make_args: Any,
    fragments: list[str],
) -> None:
    code, out, err = run(capsys, "plan", *make_args(tmp_path, str(rows_map)))
    assert code == 2
    assert err.startswith("gridpilot: error: ") and err.count("\n") == 1
    for fragment in fragments:
        assert fragment in err
    assert "Traceback" not in err + out


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--start", "3", "--goal", "1,0"], "argument --start: expected a cell as X,Y"),
        (["--start", "a,b", "--goal", "1,0"], "got 'a,b'"),
        (["--start", "0,0", "--goal", "1,0,2"], "argument --goal"),
        (["--start", "0,0", "--goal", "1,0", "--param", "weight"], "expected KEY=VALUE"),
        (["--start", "0,0", "--goal", "1,0", "--repeats", "0"], "expected a positive integer"),
        (["--start", "0,0", "--goal", "1,0", "--heuristic", "manhattan"], "invalid choice"),
        (["--start", "0,0", "--goal", "1,0", "--time-limit-ms", "-1"], "positive number"),
        (["--goal", "1,0"], "the following arguments are required: --start"),
    ],
    ids=["start-one-number", "start-letters", "goal-three", "param-no-equals", "repeats-0",
         "heuristic", "time-limit", "start-missing"],
)  # fmt: skip
def test_malformed_arguments_exit_2_with_usage(
    capsys: pytest.CaptureFixture[str], rows_map: Path, argv: list[str], fragment: str
) -> None:
    with pytest.raises(SystemExit) as info:
        main(["plan", "--map", str(rows_map), *argv])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert fragment in err and "usage: gridpilot plan" in err and "Traceback" not in err


# --- scen on small hand-made files ---


SCEN_MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n..T.\n@..W\n"


def write_scen(tmp_path: Path, rows: list[str], version: str = "1") -> tuple[str, str]:
    map_path = tmp_path / "s.map"
    map_path.write_text(SCEN_MAP)
    sep = "\t" if version == "1" else " "
    lines = [f"version {version}"] + [sep.join(["0", "s.map", "4", "3", *r.split()]) for r in rows]
    scen_path = tmp_path / "s.map.scen"
    scen_path.write_text("\n".join(lines) + "\n")
    return str(map_path), str(scen_path)


def test_scen_counts_agree_disagree_and_skipped(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, s = write_scen(tmp_path, [
        "0 0 3 0 3",        # agree
        "0 0 3 1 4",        # agree: the trees at (2, 1) forbid the diagonal into (3, 1)
        "0 0 0 1 1.5",      # disagree: the optimum is 1
        "3 2 0 0 5",        # skipped: start on water
        "2 1 0 0 2",        # skipped: start on trees
    ])  # fmt: skip
    code, out, _ = run(capsys, "scen", m, s, "--planner", "astar")
    assert code == 1
    assert "5 of 5 scenarios, 2 agree, 1 disagree, 2 skipped" in out
    assert "DISAGREE" in out and out.count("SKIPPED (start not passable)") == 2
    code, out, _ = run(capsys, "scen", m, s, "--json", "--memory")
    data = json.loads(out)
    assert code == 1
    assert [r["outcome"] for r in data["scenarios"]] == [
        "agree", "agree", "disagree", "skipped", "skipped"
    ]  # fmt: skip
    assert data["summary"]["agree"] == 2 and data["summary"]["median_time_ms"] > 0
    assert data["scenarios"][2]["cost"] == pytest.approx(1.0)
    assert data["scenarios"][0]["memory_kb"] > 0


def test_scen_all_agree_exits_0_and_honours_version_1_0_rounding(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, s = write_scen(tmp_path, ["0 0 3 1 4.00", "0 0 1 1 1.41"], version="1.0")
    code, out, _ = run(capsys, "scen", m, s, "--planner", "dijkstra", "--quiet")
    assert code == 0 and "2 agree, 0 disagree, 0 skipped" in out
    assert "line" not in out  # --quiet prints only disagreements and the summary


def test_scen_warms_up_once_then_runs_each_scenario_once(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, tuned_registry: Registry
) -> None:
    m, s = write_scen(tmp_path, ["0 0 3 0 3", "0 0 1 0 1", "0 0 2 0 2", "3 2 0 0 5"])
    code, _, _ = run(capsys, "scen", m, s, "--planner", "tuned")
    assert code == 0
    assert TunedPlanner.calls == 1 + 3  # one warm-up; the skipped row never runs


def test_scen_limit_spreads_over_the_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, s = write_scen(tmp_path, [f"0 0 {x} 0 {x}" for x in range(4)] * 5)
    data = json.loads(run(capsys, "scen", m, s, "--limit", "4", "--json")[1])
    assert data["summary"]["run"] == 4 and data["summary"]["scenarios_in_file"] == 20
    assert [r["line"] for r in data["scenarios"]] == [2, 7, 12, 17]


@pytest.mark.parametrize(
    ("rows", "fragment"),
    [(["0 0 4 0 4"], "line 2: scenario goal (4, 0) is outside the 4x3 map"),
     (["0 0 3"], "line 2: scenario row has 7 fields")],
    ids=["out-of-bounds", "short-row"],
)  # fmt: skip
def test_scen_bad_files_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, rows: list[str], fragment: str
) -> None:
    m, s = write_scen(tmp_path, rows)
    code, out, err = run(capsys, "scen", m, s)
    assert code == 2 and fragment in err and "Traceback" not in err + out


def test_scen_missing_scenario_file_exits_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, s = write_scen(tmp_path, ["0 0 1 0 1"])
    code, _, err = run(capsys, "scen", m, s + ".nope")
    assert code == 2 and "does not exist" in err


# --- scen on the MovingAI sample: every map, both planners, a spread of scenarios ---

SCENARIOS_PER_MAP = 30


def _maps() -> list[Path]:
    from testkit.movingai import movingai_maps

    return movingai_maps()


@pytest.mark.movingai
@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
@pytest.mark.parametrize("map_path", _maps() or [None], ids=lambda p: p.stem if p else "absent")
def test_scen_agrees_with_movingai(
    capsys: pytest.CaptureFixture[str], movingai: Path, map_path: Path | None, planner: str
) -> None:
    assert map_path is not None
    scen = map_path.with_name(map_path.name + ".scen")
    code, out, _ = run(capsys, "scen", str(map_path), str(scen), "--planner", planner,
                       "--limit", str(SCENARIOS_PER_MAP), "--json")  # fmt: skip
    data = json.loads(out)
    summary = data["summary"]
    bad = [r for r in data["scenarios"] if r["outcome"] == "disagree"]
    assert code == 0 and not bad, bad[:3]
    assert summary["run"] == min(SCENARIOS_PER_MAP, summary["scenarios_in_file"])
    assert summary["agree"] + summary["skipped"] == summary["run"]
    # Skips are only for rows whose endpoints are not passable ground.
    assert all(r["reason"].endswith("not passable") for r in data["scenarios"]
               if r["outcome"] == "skipped")  # fmt: skip
    # The sample spans the file: its buckets reach the file's last ones.
    buckets = [r["bucket"] for r in data["scenarios"]]
    assert max(buckets) - min(buckets) >= min(10, summary["scenarios_in_file"] // 20)


def test_scen_with_the_files_swapped_names_the_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, s = write_scen(tmp_path, ["0 0 3 0 3"])
    code, out, err = run(capsys, "scen", s, m)
    assert code == 2 and "Traceback" not in err + out
    assert f"map file {str(s)!r} is a scenario file" in err


def test_plan_suggests_the_planner_meant_and_ignores_case(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    m, _ = write_scen(tmp_path, ["0 0 3 0 3"])
    code, _, err = run(capsys, "plan", "--map", m, "--start", "0,0", "--goal", "3,0",
                       "--planner", "a_star")  # fmt: skip
    assert code == 2 and "did you mean 'astar'?" in err
    code, out, _ = run(capsys, "plan", "--map", m, "--start", "0,0", "--goal", "3,0",
                       "--planner", "JPS", "--no-memory")  # fmt: skip
    assert code == 0 and "planner     jps" in out


def test_plan_from_a_wall_names_the_nearest_free_cell(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    grid = tmp_path / "g.txt"
    grid.write_text("..#.\n..#.\n....\n")
    code, _, err = run(capsys, "plan", "--map", str(grid), "--start", "2,0", "--goal", "0,0")
    assert code == 2 and "start (2, 0) is on a blocked cell" in err
    assert "the nearest free cell is (1, 0)" in err

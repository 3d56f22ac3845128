"""Version-2 scenarios: map patches, the reader and writer, and the replay."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from testkit.scen2 import random_scenario

from gridpilot.benchmarks.scen2_replay import _Replayer, replay
from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import Budget, CellChange, Family
from gridpilot.plugins.errors import GridFormatError, PatchOutOfBoundsError
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.patches import Patch, apply_patches, parse_patch_rows
from gridpilot.plugins.registry import default_registry
from gridpilot.plugins.scen2 import (
    Paste,
    Query,
    is_scen2,
    parse_patch_file,
    read_scen2,
    write_scen2,
)

OPTIMAL = sorted(
    info.name
    for info in default_registry()
    if info.planner.family in (Family.OPTIMAL, Family.INCREMENTAL)
)
SESSIONS = sorted(
    info.name
    for info in default_registry()
    if info.planner.capabilities.session is not SessionKind.NONE
)


def test_patch_replaces_every_cell_and_reports_the_changes() -> None:
    grid = Grid.from_array(np.array([[0, 1, 0], [0, 0, 0]]))
    patch = Patch(1, 0, parse_patch_rows(["..", "@T"]))
    patched = apply_patches(grid, [patch])
    assert patched.grid.to_rows() == ["...", ".##"]
    assert patched.changes == (
        CellChange((1, 0), False),
        CellChange((1, 1), True),
        CellChange((2, 1), True),
    )
    assert apply_patches(patched.grid, [patch]).changes == ()  # same cells: no change
    assert grid.to_rows() == [".#.", "..."]  # grids are immutable


def test_patch_outside_the_map_is_refused() -> None:
    with pytest.raises(PatchOutOfBoundsError, match="does not fit the 3x2 map"):
        apply_patches(Grid.empty(3, 2), [Patch(2, 0, parse_patch_rows(["..", ".."]))])


def test_patch_rows_name_line_and_column() -> None:
    with pytest.raises(GridFormatError, match="line 2, column 3"):
        parse_patch_rows(["...", "..x"])


def test_written_scenarios_read_back(tmp_path: Path) -> None:
    scenario = random_scenario(3)
    path = tmp_path / "a.scen"
    write_scen2(path, scenario)
    assert is_scen2(path)
    back = read_scen2(path)
    assert (back.width, back.height, back.cost_models) == (24, 18, ("octile", "cardinal"))
    assert back.patches.keys() == scenario.patches.keys()
    for pid, cells in scenario.patches.items():
        assert np.array_equal(back.patches[pid], cells)
    assert len(back.commands) == len(scenario.commands)
    for mine, theirs in zip(scenario.commands, back.commands, strict=True):
        assert type(mine) is type(theirs)
        if isinstance(mine, Paste):
            assert mine == theirs
        else:
            assert isinstance(theirs, Query)
            assert (mine.start, mine.goal) == (theirs.start, theirs.goal)
            for a, b in zip(mine.costs, theirs.costs, strict=True):
                assert (a is None and b is None) or (a is not None and b == pytest.approx(a))


_GOOD = "version 2\nheight 3\nwidth 4\ncost 1 octile\npatch p.patch\ncommands\n"
_PATCH = "type patch\npatches 1\npatch 0\nheight 1\nwidth 2\nmap\n@@\n"


@pytest.mark.parametrize(
    ("scen", "message"),
    [
        pytest.param("version 1\n", "line 1: .*expected 'version 2'", id="version"),
        pytest.param(_GOOD.replace("cost 1 octile", "cost 2 octile"), "line 4", id="cost-k"),
        pytest.param(_GOOD.replace("octile", "manhattan"), "no 'octile'", id="no-octile"),
        pytest.param(_GOOD + "P 0 0 3 0\n", "line 7: .*does not fit", id="paste-outside"),
        pytest.param(_GOOD + "P 0 7 0 0\n", "line 7: patch 7 is not in", id="unknown-patch"),
        pytest.param(_GOOD + "Q 0 0 0 3 2\n", "line 7: .*6 fields", id="query-fields"),
        pytest.param(_GOOD + "Q 0 0 0 4 2 1.5\n", "line 7: query goal", id="query-outside"),
        pytest.param(_GOOD + "Q 0 0 0 3 x 1.5\n", "line 7: GY must be", id="query-int"),
        pytest.param(_GOOD + "Q 0 0 0 3 2 -2\n", "line 7: a cost is", id="query-cost"),
        pytest.param(_GOOD + "X 1\n", "line 7: unknown command", id="command"),
        pytest.param(_GOOD.replace("width 4\n", ""), "line 3: expected a 'width'", id="header"),
    ],
)
def test_reader_errors_name_the_line(tmp_path: Path, scen: str, message: str) -> None:
    (tmp_path / "p.patch").write_text(_PATCH)
    (tmp_path / "s.scen").write_text(scen)
    with pytest.raises(GridFormatError, match=message):
        read_scen2(tmp_path / "s.scen")


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        pytest.param("type map\n", "line 1: a patch file starts", id="type"),
        pytest.param(_PATCH.replace("@@", "@"), "line 7, column 2", id="narrow"),
        pytest.param(_PATCH.replace("@@", "@x"), "line 7, column 2: unknown cell", id="char"),
        pytest.param(_PATCH.replace("height 1", "height 2"), "line 8: patch 0 needs 2", id="rows"),
        pytest.param(_PATCH + "..\n", "line 8: .*1 patches; more", id="extra"),
    ],
)
def test_patch_file_errors_name_the_line(patch: str, message: str) -> None:
    with pytest.raises(GridFormatError, match=message):
        parse_patch_file(patch)


def test_missing_patch_file_is_named(tmp_path: Path) -> None:
    (tmp_path / "s.scen").write_text(_GOOD)
    with pytest.raises(GridFormatError, match=r"patch file .*p\.patch.* does not exist"):
        read_scen2(tmp_path / "s.scen")


@pytest.mark.parametrize("planner", OPTIMAL)
@pytest.mark.parametrize("seed", range(6))
def test_optimal_planners_agree_with_every_reference(planner: str, seed: int) -> None:
    scenario = random_scenario(seed)
    chosen = default_registry().get(planner)
    result = replay(scenario, chosen, chosen.Params(), Budget())
    summary = result.summary()
    assert summary["run"] == sum(isinstance(c, Query) for c in scenario.commands)
    bad = [r for r in result.queries if r["outcome"] != "agree"]
    assert summary["disagree"] == 0, bad
    assert summary["agree"] == summary["run"]


@pytest.mark.parametrize("planner", SESSIONS)
def test_session_planners_are_told_of_patches(planner: str) -> None:
    chosen = default_registry().get(planner)
    told = reused = 0
    for seed in range(6):
        summary = replay(random_scenario(seed), chosen, chosen.Params(), Budget()).summary()
        told += summary["told_session"]
        reused += summary["reused_state"]
    assert told > 0 and reused > 0


def test_one_shot_planners_start_over() -> None:
    chosen = default_registry().get("astar")
    result = replay(random_scenario(1), chosen, chosen.Params(), Budget())
    assert not any(r["told_session"] for r in result.pastes)
    assert not any(r["reused_state"] for r in result.queries)


def test_a_wrong_reference_is_a_disagreement() -> None:
    scenario = random_scenario(2)
    commands = list(scenario.commands)
    i = next(i for i, c in enumerate(commands) if isinstance(c, Query) and c.costs[0])
    q = commands[i]
    assert isinstance(q, Query) and q.costs[0] is not None
    commands[i] = Query(
        q.line, q.snapshot, q.start, q.goal, (q.costs[0] + 1.0, None), q.tolerances
    )
    wrong = type(scenario)(
        scenario.width, scenario.height, scenario.cost_models, scenario.patch_file,
        scenario.patches, tuple(commands),
    )  # fmt: skip
    chosen = default_registry().get("astar")
    assert replay(wrong, chosen, chosen.Params(), Budget()).summary()["disagree"] == 1


@pytest.mark.parametrize("planner", ["astar", "dstar_lite", "lpastar"])
def test_doors_on_a_base_map(planner: str) -> None:
    rng = np.random.default_rng(7)
    base = Grid(rng.random((20, 30)) < 0.25)
    scenario = random_scenario(11, base=base, runs=5)
    first = scenario.commands[0]
    assert isinstance(first, Paste) and np.array_equal(scenario.patches[first.patch], base.blocked)
    chosen = default_registry().get(planner)
    summary = replay(scenario, chosen, chosen.Params(), Budget()).summary()
    assert summary["disagree"] == 0 and summary["run"] > 0


@pytest.mark.parametrize("seed", range(3))
def test_a_one_shot_planners_batches_are_its_query_by_query_answers(seed: int) -> None:
    # replay() batches the queries between pastes for a planner without sessions;
    # each row must be what the query-by-query path gives, times aside.
    scenario = random_scenario(seed)
    chosen = default_registry().get("astar")
    batched = replay(scenario, chosen, chosen.Params(), Budget())
    one_by_one = _Replayer(scenario, chosen, chosen.Params(), Budget())
    for command in scenario.commands:
        if isinstance(command, Paste):
            one_by_one.paste(command)
        else:
            one_by_one.query(command)
    timeless = ("query_ms", "first20_ms")

    def rows(out: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if k not in timeless} for r in out]

    assert rows(batched.queries) == rows(one_by_one.out.queries)

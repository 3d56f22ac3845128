"""The replanning benchmark's building blocks.

The full run is ``python -m gridpilot.benchmarks.replan``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gridpilot.benchmarks.oracle import distances
from gridpilot.benchmarks.replan import (
    ACROSS,
    BESIDE,
    CUT_OFF,
    MID,
    MOVE_SENSE,
    NEAR_ROOT,
    NEAR_TARGET,
    NO_CELLS,
    WINDOWS,
    DistanceMaps,
    GridCase,
    SiteResult,
    SiteSpec,
    Skip,
    band_cells,
    change_cells,
    grid_cases,
    heuristic_map,
    incremental_planners,
    main,
    placement_label,
    reexpanded_cells,
    relevant_cells,
    run_site,
    sample_sites,
    settled_cells,
    summary_rows,
    target_lines,
    verdict,
)
from gridpilot.plugins.contract import Budget, CellChange, Planner, PlannerParams, Problem
from gridpilot.plugins.formats import grid_from_rows, read_movingai_map, read_scenarios
from gridpilot.plugins.grid import SQRT2, Grid, Heuristic
from gridpilot.plugins.harness import path_cost
from gridpilot.plugins.registry import load_registry

ROOT_IS_GOAL = {"dstar": True, "dstar_lite": True, "lpastar": False}


def _planner(name: str) -> Planner:
    return next(p for p in incremental_planners() if p.name == name)


def test_discovers_the_incremental_planners() -> None:
    names = {p.name for p in incremental_planners()}
    assert {"dstar", "dstar_lite", "lpastar"} <= names
    assert "astar" not in names


# -- changes ----------------------------------------------------------------------------


def test_across_change_is_a_wall_through_the_path() -> None:
    problem = Problem(Grid.empty(20, 20), (0, 10), (19, 10))
    path = _planner("lpastar").plan(problem, PlannerParams(), Budget()).path
    i = len(path) // 2
    cells = change_cells(problem, path, i, ACROSS)
    assert (int(path[i][0]), int(path[i][1])) in cells
    assert len(set(cells)) == 3
    assert len({x for x, _ in cells}) == 1  # a short wall across a horizontal path
    assert problem.start not in cells and problem.goal not in cells


def test_beside_change_leaves_the_path_legal_and_optimal() -> None:
    # A path with diagonal moves: the side cells of those moves must stay free.
    rows = [
        "..........",
        "..........",
        "...####...",
        "..........",
        "..........",
    ]
    grid = grid_from_rows(rows)
    problem = Problem(grid, (0, 4), (9, 0))
    path = _planner("lpastar").plan(problem, PlannerParams(), Budget()).path
    old = path_cost(problem, path)
    on_path = {(int(x), int(y)) for x, y in path}
    for i in range(1, len(path) - 1):
        for side in (1, -1):
            cells = change_cells(problem, path, i, BESIDE, side)
            assert cells, f"no beside cell at {i}"
            assert not set(cells) & on_path
            for x, y in cells:  # next to the path, one step from a path cell
                assert min(max(abs(x - px), abs(y - py)) for px, py in on_path) == 1
            changed = Problem(
                grid.with_cells(dict.fromkeys(cells, True)), problem.start, problem.goal
            )
            assert path_cost(changed, path) == pytest.approx(old)  # still legal, same cost
            d = distances(changed.grid.blocked, problem.start)
            assert d[problem.goal[1], problem.goal[0]] == pytest.approx(old)


def test_unknown_change_kind_is_refused() -> None:
    problem = Problem(Grid.empty(5, 5), (0, 0), (4, 4))
    path = np.array([(i, i) for i in range(5)], dtype=np.int64)
    with pytest.raises(ValueError, match="kind"):
        change_cells(problem, path, 2, "sideways")


# -- the floor --------------------------------------------------------------------------

# Root (0, 0), target (4, 0); blocking (2, 0) sends the top row's path down and back
# up. By hand (octile moves, no corner cutting; r = sqrt 2):
#   top row    d_old 0 1 2 3 4 5        d_new 0 1 inf 3+r 2+2r 3+2r
#   bottom row d_old 1 r 1+r 2+r 3+r 4+r  (unchanged: it never used (2, 0))
# (3, 0) is reached from (3, 1) only (the diagonal (2, 1)->(3, 0) passes (2, 0));
# (4, 0) diagonally from (3, 1); (5, 0) from (4, 0) or diagonally from (4, 1).
# Changed: the top row from x = 2 on. C_old = 4, C_new = 2 + 2r. Keys min(d_old,
# d_new) + h: (2, 0) 2 + 2 and (3, 0) 3 + 1 are <= C_new: relevant; (4, 0) is the
# target (never counted); (5, 0) has 5 + 1 > C_new. Settled before the change (old
# key [d + h; d] below [4; 4]): the top row x = 0..3 (keys tie at 4 with d < 4).
# Neither relevant cell keeps a new key d_new + h <= C_new ((3, 0): 3 + r + 1), so
# none is expanded twice. The band: the optimum rose from 4 to 2 + 2r, and the bottom
# cells (1, 1), (2, 1), (3, 1) have keys r + (2 + r), (1 + r) + (1 + r), (2 + r) + r,
# all exactly 2 + 2r (a tie won on d < C_new) and above C_old = 4: never reached, now
# needed. (0, 1) has 1 + (3 + r) > C_new. Floor: 2 + 3 = 5; the 2-pass floor is 5 too.
HAND_ROWS = ["......", "......"]


def _cells(mask: np.ndarray) -> set[tuple[int, int]]:
    return {(int(x), int(y)) for y, x in zip(*np.nonzero(mask), strict=True)}


def test_floor_counts_the_hand_made_grid() -> None:
    grid = grid_from_rows(HAND_ROWS)
    root, target, wall = (0, 0), (4, 0), (2, 0)
    d_old = distances(grid.blocked, root)
    d_new = distances(grid.with_cells({wall: True}).blocked, root)
    c_new = float(d_new[target[1], target[0]])
    assert c_new == pytest.approx(2 + 2 * SQRT2)
    assert _cells(~np.isclose(d_old, d_new)) == {(2, 0), (3, 0), (4, 0), (5, 0)}
    h = heuristic_map(grid.blocked.shape, target, Heuristic.OCTILE)
    assert h[0].tolist() == [4, 3, 2, 1, 0, 1]
    settled = settled_cells(d_old, h, 4.0, target)
    assert _cells(settled) == {(0, 0), (1, 0), (2, 0), (3, 0)}
    assert _cells(relevant_cells(d_old, d_new, h, c_new, target)) == {(2, 0), (3, 0)}
    assert _cells(relevant_cells(d_old, d_new, h, c_new, target, settled)) == {(2, 0), (3, 0)}
    assert not reexpanded_cells(d_old, d_new, h, c_new, target, settled).any()
    assert _cells(band_cells(d_old, d_new, h, c_new, h, 4.0)) == {(1, 1), (2, 1), (3, 1)}
    # DistanceMaps (block_cells plus a cut-off Dijkstra) gives the same counts.
    maps = DistanceMaps(grid)
    cut = maps.new(root, [wall], limit=c_new + 2.0)
    assert int(relevant_cells(maps.old(root), cut, h, c_new, target, settled).sum()) == 2


def test_unsettled_raised_cells_are_not_counted() -> None:
    # The same change, but a previous search that settled nothing but the root: a
    # raised cell past its new key ((3, 0): d_new + h = 4 + r > C_new) then holds no
    # stale g and drops out; (2, 0), now blocked, too. Lowered or on-path cells
    # would stay (none here).
    grid = grid_from_rows(HAND_ROWS)
    target = (4, 0)
    d_old = distances(grid.blocked, (0, 0))
    d_new = distances(grid.with_cells({(2, 0): True}).blocked, (0, 0))
    h = heuristic_map(grid.blocked.shape, target, Heuristic.OCTILE)
    c_new = float(d_new[0, 4])
    nothing = np.zeros_like(grid.blocked)
    assert not relevant_cells(d_old, d_new, h, c_new, target, nothing).any()


# A corridor that narrows to one row: blocking (2, 0) forces (0,0) -> (1,1) -> (2,1)
# -> (3,1) -> (3,0) -> ... -> (6,0) (the diagonal (2,1) -> (3,0) passes (2, 0), the
# one (3,1) -> (4,0) passes the blocked (4, 1)), so by hand, with r = sqrt 2:
#   top row d_old 0 1 2 3 4 5 6        d_new 0 1 inf 3+r 4+r 5+r 6+r
# C_old = 6, C_new = 6 + r. Changed: x = 2..6; keys x + (6 - x) = 6 <= C_new, so
# x = 2..5 are relevant (6 is the target). All of them were settled (old keys tie at
# 6 with d < 6). The raised x = 3..5 lie on the new optimal path (d_new + h = C_new,
# a tie the second key component breaks in their favour): expanded twice. The band:
# the bottom row x = 0..3, keys 1 + (5 + r) = C_new (a tie) and (x - 1 + r) +
# (6 - x - 1 + r) = 4 + 2r for x >= 1, all in (C_old, C_new]. LPA* and D* Lite need
# at least 4 + 4 + 3 = 11 expansions.
NARROW_ROWS = [".......", "....###"]


def test_two_pass_floor_on_a_narrowing_corridor() -> None:
    grid = grid_from_rows(NARROW_ROWS)
    root, target, wall = (0, 0), (6, 0), (2, 0)
    d_old = distances(grid.blocked, root)
    d_new = distances(grid.with_cells({wall: True}).blocked, root)
    assert d_new[0].tolist() == pytest.approx([0, 1, math.inf, *(k + SQRT2 for k in (3, 4, 5, 6))])
    c_new = float(d_new[0, 6])
    h = heuristic_map(grid.blocked.shape, target, Heuristic.OCTILE)
    settled = settled_cells(d_old, h, 6.0, target)
    relevant = relevant_cells(d_old, d_new, h, c_new, target, settled)
    twice = reexpanded_cells(d_old, d_new, h, c_new, target, settled)
    assert _cells(relevant) == {(2, 0), (3, 0), (4, 0), (5, 0)}
    assert _cells(twice) == {(3, 0), (4, 0), (5, 0)}
    band = band_cells(d_old, d_new, h, c_new, h, 6.0)
    assert _cells(band) == {(0, 1), (1, 1), (2, 1), (3, 1)}


@pytest.mark.parametrize("name", ["lpastar", "dstar_lite"])
def test_floors_are_lower_bounds_on_the_hand_made_grids(name: str) -> None:
    # (grid, target, 2-pass floor counted by hand above); the root is (0, 0)
    for rows, target, floor in ((HAND_ROWS, (4, 0), 5), (NARROW_ROWS, (6, 0), 11)):
        planner = _planner(name)
        # D* Lite is rooted at the goal: swap the ends so the root stays (0, 0).
        start, goal = ((0, 0), target) if name == "lpastar" else (target, (0, 0))
        session = planner.open_session(
            Problem(grid_from_rows(rows), start, goal), planner.Params()
        )
        session.replan()
        replanned = session.replan([CellChange((2, 0), True)])
        assert replanned.expansions >= floor


@pytest.mark.parametrize("name", ["lpastar", "dstar_lite"])
def test_floors_hold_on_random_grids(name: str) -> None:
    # The measured counterpart of the argument: at no site, placement or change kind
    # (move+sense included) do LPA* or D* Lite expand fewer cells than either floor.
    astar = load_registry().get("astar")
    root_is_goal = ROOT_IS_GOAL[name]
    placements = [NEAR_TARGET, MID, NEAR_ROOT] + ([MOVE_SENSE] if root_is_goal else [])
    measured = 0
    for seed in range(6):
        case = _small_case(seed, size=28)
        maps = DistanceMaps(case.problems[0].grid)
        for site in sample_sites(seed, case.label, 1, 2, placements):
            for kind in (ACROSS, BESIDE):
                r = run_site(
                    _planner(name), case, site, kind,
                    root_is_goal=root_is_goal, oracle=maps, astar=astar,
                )  # fmt: skip
                if isinstance(r, Skip):
                    continue
                measured += 1
                assert r.replan_expansions >= r.two_pass >= r.relevant, (seed, site, kind)
    assert measured >= 6 * len(placements)


@pytest.mark.parametrize("name", ["lpastar", "dstar_lite"])
def test_equal_cost_routes_start_no_waves_on_open_ground(name: str) -> None:
    # On open ground every cell has many equal-cost routes to the root, whose float
    # sums differ by an ulp. Compared exactly, a replan there took such an ulp for a
    # change and re-expanded thousands of cells whose distance had not changed (8.7x
    # the 2-pass floor for LPA*, 3.1x for D* Lite on this grid); compared within
    # COST_EPS it expands what the change requires and no more.
    astar = load_registry().get("astar")
    problem = Problem(Grid.empty(96, 96), (3, 5), (92, 90))
    case = GridCase("open", 256, (problem,))
    maps = DistanceMaps(problem.grid)
    worst = 0.0
    for site in sample_sites(1, "open", 1, 8, [NEAR_TARGET, MID, NEAR_ROOT]):
        for kind in (ACROSS, BESIDE):
            r = run_site(
                _planner(name), case, site, kind,
                root_is_goal=ROOT_IS_GOAL[name], oracle=maps, astar=astar,
            )  # fmt: skip
            assert not isinstance(r, Skip)
            worst = max(worst, r.replan_expansions / max(r.two_pass, 1))
    assert worst <= 1.25


def test_heuristic_map_euclidean() -> None:
    h = heuristic_map((3, 4), (0, 0), Heuristic.EUCLIDEAN)
    assert h[2, 3] == pytest.approx(math.hypot(3, 2))


# -- sites ------------------------------------------------------------------------------


def test_sites_are_seeded_and_stay_in_their_windows() -> None:
    placements = [NEAR_TARGET, MID, NEAR_ROOT, MOVE_SENSE]
    a = sample_sites(7, "grid A", 2, 3, placements)
    assert a == sample_sites(7, "grid A", 2, 3, placements)
    assert a != sample_sites(8, "grid A", 2, 3, placements)
    assert a != sample_sites(7, "grid B", 2, 3, placements)
    assert len(a) == 2 * 3 * len(placements)
    for s in a:
        lo, hi = WINDOWS[s.placement]
        assert lo <= s.fraction <= hi and s.side in (1, -1)
    # A placement draws from its own stream: dropping one keeps the others' sites.
    fewer = sample_sites(7, "grid A", 2, 3, [NEAR_TARGET, MID, NEAR_ROOT])
    assert fewer == [s for s in a if s.placement != MOVE_SENSE]
    assert len({s.fraction for s in a}) == len(a)  # not the same site repeated


def test_placements_are_named_for_the_planner() -> None:
    assert placement_label(NEAR_TARGET, root_is_goal=True) == "near robot (target)"
    assert placement_label(NEAR_ROOT, root_is_goal=True) == "near goal (root)"
    assert placement_label(NEAR_TARGET, root_is_goal=False) == "near goal (target)"
    assert placement_label(NEAR_ROOT, root_is_goal=False) == "near start (root)"


def test_random_cases_are_seeded() -> None:
    a = grid_cases(2, seed=3, maps=())
    b = grid_cases(2, seed=3, maps=())
    assert [c.size_class for c in a] == [256, 512]
    for x, y in zip(a, b, strict=True):
        assert [(p.start, p.goal) for p in x.problems] == [(p.start, p.goal) for p in y.problems]
        assert x.problems[0].grid == y.problems[0].grid
        assert len({p.grid for p in x.problems}) == 1  # one grid, several problems
        assert x.problems[0].grid.density == pytest.approx(0.25, abs=0.01)


@pytest.mark.movingai
def test_movingai_case_takes_long_scenarios(movingai: Path) -> None:
    name = "cities/Berlin_0_256.map"
    (case,) = [c for c in grid_cases(3, seed=1, maps=[name], root=movingai) if "Berlin" in c.label]
    assert case.size_class == 256 and len(case.problems) == 3
    grid = read_movingai_map(movingai / name)
    lengths = sorted(s.optimal_length for s in read_scenarios(movingai / (name + ".scen"), grid))
    tenth = lengths[-len(lengths) // 10]
    for p in case.problems:
        d = distances(grid.blocked, p.start)
        assert d[p.goal[1], p.goal[0]] >= tenth - 1e-3  # among the longest tenth


# -- one site, checked ------------------------------------------------------------------


@pytest.mark.parametrize("kind", [ACROSS, BESIDE])
@pytest.mark.parametrize("name", ["dstar", "dstar_lite", "lpastar"])
def test_run_site_checks_costs_and_respects_the_floor(name: str, kind: str) -> None:
    small = _small_case()
    astar = load_registry().get("astar")
    placements = [NEAR_TARGET, MID, NEAR_ROOT] + ([MOVE_SENSE] if ROOT_IS_GOAL[name] else [])
    measured = 0
    for site in sample_sites(5, small.label, 1, 2, placements):
        r = run_site(
            _planner(name), small, site, kind,
            root_is_goal=ROOT_IS_GOAL[name], oracle=DistanceMaps(small.problems[0].grid),
            astar=astar,
        )  # fmt: skip
        if isinstance(r, Skip):
            continue
        measured += 1
        assert r.cells >= 1 and r.scratch_expansions > 0 and r.astar_expansions > 0
        assert r.relevant >= (1 if kind == ACROSS and site.placement != MOVE_SENSE else 0)
    assert measured >= len(placements)


@pytest.mark.parametrize("name", ["dstar", "dstar_lite", "lpastar"])
def test_sites_that_cut_the_goal_off_or_fit_no_change_are_skipped(name: str) -> None:
    # A one-cell-wide corridor: blocking the path cuts the goal off; nothing is beside.
    grid = grid_from_rows([".........."])
    case = GridCase("corridor", 256, (Problem(grid, (0, 0), (9, 0)),))
    site = SiteSpec(0, MID, 0.5, 1)
    maps = DistanceMaps(grid)
    astar = load_registry().get("astar")
    root_is_goal = ROOT_IS_GOAL[name]
    cut, none = (
        run_site(
            _planner(name), case, site, k, root_is_goal=root_is_goal, oracle=maps, astar=astar
        )
        for k in (ACROSS, BESIDE)
    )
    assert isinstance(cut, Skip) and cut.reason == CUT_OFF
    assert isinstance(none, Skip) and none.reason == NO_CELLS
    (row_cut, row_none) = summary_rows([], [cut, none])
    assert row_cut[4] == "0+1" and CUT_OFF in row_cut[5]
    assert row_none[4] == "0+1" and NO_CELLS in row_none[5]


def _small_case(seed: int = 11, size: int = 40) -> GridCase:
    rng = np.random.default_rng(seed)
    while True:
        blocked = rng.random((size, size)) < 0.2
        blocked[1, 1] = blocked[size - 2, size - 2] = False
        grid = Grid(blocked)
        if np.isfinite(distances(blocked, (1, 1))[size - 2, size - 2]):
            return GridCase(f"small {seed}", 256, (Problem(grid, (1, 1), (size - 2, size - 2)),))


# -- targets ----------------------------------------------------------------------------


def _result(
    ratio: float, cap: float, size: int = 512, kind: str = ACROSS, two_pass_cap: float = 0.0
) -> SiteResult:
    scratch = 10_000
    return SiteResult(
        grid="g",
        size_class=size,
        planner="dstar_lite",
        placement="mid path",
        kind=kind,
        cells=3,
        scratch_expansions=scratch,
        replan_expansions=round(scratch / ratio),
        astar_expansions=scratch,
        relevant=round(scratch / cap),
        band=0,
        two_pass=round(scratch / (two_pass_cap or cap)),
        scratch_ms=1.0,
        replan_ms=0.1,
    )


def test_target_lines_pass_fail_and_the_floor() -> None:
    results = [
        *(_result(r, 100.0, kind=ACROSS) for r in (20.0, 30.0, 5.0)),  # median 20: pass
        *(_result(r, 6.0, kind=BESIDE) for r in (2.0, 3.0, 4.0)),  # floor rules it out
        *(_result(r, 50.0, size=256) for r in (2.0, 8.0, 40.0)),  # attainable, missed
    ]
    lines = target_lines(results)
    assert len(lines) == 3
    by_head = {line.text.split(":")[0] + ":" + line.text.split(":")[1]: line for line in lines}
    line = by_head["[PASS] 512: dstar_lite mid path, across"]
    assert line.passed and line.allows and not line.every_site  # p10 is below 10x
    assert "median 20.0x" in line.text and "at 67% of 3 sites" in line.text
    assert "reached at 2 of those 3" in line.text
    line = by_head["[FAIL] 512: dstar_lite mid path, beside"]
    assert not line.passed and not line.allows and "ruled out by the floor" in line.text
    assert "floor cap median 6.0x" in line.text and "attainable at 0% of sites" in line.text
    line = by_head["[FAIL] 256: dstar_lite mid path, across"]
    assert not line.passed and line.allows and "attainable, not reached" in line.text
    assert not line.two_pass_bound  # its 2-pass floor (= relevant here) allows 10x
    text = verdict(lines)
    assert "NOT MET" in text and "1 of 3 targets pass on the median (0 also" in text
    assert "1 fail where the floor" in text and "1 fail although" in text
    # A planner at its 2-pass floor at every site, that floor capping it below 10x:
    bound = [_result(r, 50.0, two_pass_cap=8.0) for r in (4.0, 5.0, 6.0)]
    (line,) = target_lines(bound)
    assert line.two_pass_bound and "not for a search that expands raised cells twice" in line.text
    assert "1 of them held below it by the planner's own 2-pass floor" in verdict([line])
    robust = target_lines([_result(r, 100.0) for r in (20.0, 30.0, 40.0)])
    assert robust[0].every_site
    assert "MET: 1 of 1 targets pass on the median (1 also" in verdict(robust)


def test_main_runs_end_to_end_on_random_grids(capsys: pytest.CaptureFixture[str]) -> None:
    # The smallest real run: one problem, one site per placement, one planner.
    assert main(["--problems", "1", "--sites", "1", "--maps", "none", "--planners",
                 "lpastar", "--no-static"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert out.count("[PASS]") + out.count("[FAIL]") == 2 * 3 * 2  # sizes x placements x kinds
    assert "Replan target (>= 10x" in out and "near start (root)" in out

"""Reports: claims as predicates over aggregates (decided on made-up numbers whose
answer is known), and the files a report writes for a real sweep."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from testkit.sweeps import sweep_into

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.executors import LocalExecutor
from gridpilot.benchmarks.report import CLAIMS, Aggregates, Stat, check_claims, write_report

PAPER = ["dstar", "dstar_lite", "lpastar", "lrtastar", "rtaastar", "arastar"]


def _agg(preset: str, varied: str, table: dict[str, dict[str, dict[Any, float]]]) -> Aggregates:
    xs = sorted({x for by_p in table.values() for series in by_p.values() for x in series})
    data = {
        m: {p: {x: Stat(v, v, v, v, 10) for x, v in s.items()} for p, s in by_p.items()}
        for m, by_p in table.items()
    }
    planners = sorted({p for by_p in table.values() for p in by_p})
    return Aggregates(1, preset, varied, xs, planners, data, {}, {x: {} for x in xs})


def _claim(text_start: str) -> Any:
    [c] = [c for c in CLAIMS if c.text.startswith(text_start)]
    return c


def test_crossover_claim_decided_by_the_numbers() -> None:
    claim = _claim("ARA* is fastest below distance 140")
    times = {p: {20.0: 5.0, 100.0: 5.0, 140.0: 5.0, 260.0: 5.0} for p in PAPER}
    times["arastar"] = {20.0: 1.0, 100.0: 2.0, 140.0: 9.0, 260.0: 9.0}
    times["rtaastar"] = {20.0: 3.0, 100.0: 3.0, 140.0: 2.0, 260.0: 2.0}
    holds, detail = claim.check(_agg("paper-distance", "sg_distance", {"solving_time_ms": times}))
    assert holds is True and "fastest ARA*" in detail and "fastest RTAA*" in detail
    times["arastar"][140.0] = 1.0  # ARA* still fastest at 140: the claim fails there
    holds, detail = claim.check(_agg("paper-distance", "sg_distance", {"solving_time_ms": times}))
    assert holds is False and "fails at 140.0" in detail


def test_lowest_cost_claim_accepts_ties_and_rejects_a_cheaper_rival() -> None:
    claim = _claim("D* Lite gives the lowest path cost at every density")
    cost = {p: {0.1: 100.0, 0.3: 120.0} for p in PAPER}
    cost["lrtastar"] = {0.1: 140.0, 0.3: 190.0}
    assert claim.check(_agg("paper-density", "density", {"path_cost": cost}))[0] is True
    cost["lpastar"] = {0.1: 99.0, 0.3: 120.0}
    holds, detail = claim.check(_agg("paper-density", "density", {"path_cost": cost}))
    assert holds is False and "fails at 0.1" in detail


def test_claims_without_their_planner_are_not_checked() -> None:
    only_astar = _agg("paper-density", "density", {"solving_time_ms": {"astar": {0.1: 1.0}}})
    verdicts = check_claims([only_astar], CLAIMS)
    density = [v for v in verdicts if v["preset"] == "paper-density"]
    assert density and all(v["holds"] is None for v in density)
    others = [v for v in verdicts if v["preset"] != "paper-density"]
    assert all(v["detail"] == "preset not in the report's sweeps" for v in others)


def test_every_claim_names_a_paper_preset() -> None:
    from gridpilot.benchmarks.presets import PAPER_PRESETS

    assert len(CLAIMS) >= 20
    assert {c.preset for c in CLAIMS} == set(PAPER_PRESETS)


@pytest.mark.slow
def test_report_files_for_a_sweep(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'r.sqlite3'}"
    summary = sweep_into(url, LocalExecutor(2), preset="smoke")
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as session:
            out = write_report(session, [summary.sweep_id], tmp_path / "rep")
    finally:
        engine.dispose()
    names = sorted(p.name for p in (tmp_path / "rep").iterdir())
    for metric in ("solving_time_ms", "memory_kb", "path_cost"):
        assert f"smoke-{metric}.png" in names and f"smoke-{metric}.svg" in names
    assert {"README.md", "table.md", "claims.md"} <= set(names)
    table = (tmp_path / "rep" / "table.md").read_text()
    assert table.count("| astar |") == 2 and table.count("| dijkstra |") == 2  # two settings
    assert (tmp_path / "rep" / "smoke-path_cost.png").read_bytes()[:4] == b"\x89PNG"
    assert len(out["claims"]) == len(CLAIMS)


def test_spread_is_quartiles_inside_the_data() -> None:
    from gridpilot.benchmarks.report.aggregate import stat_of

    s = stat_of([0.1, 0.2, 0.2, 0.3, 50.0])
    assert 0.1 <= s.p25 <= s.median <= s.p75 <= 50.0 and s.n == 5
    assert s.mean > s.p75  # one outlier: the mean leaves the band, the quartiles do not
    assert stat_of([2.0]) == (2.0, 2.0, 2.0, 2.0, 1)


def test_figures_for_maps_draw_no_lines_and_wide_ranges_go_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from matplotlib.figure import Figure

    from gridpilot.benchmarks.report import figures

    drawn: list[Any] = []
    real = Figure.add_subplot

    def spy(self: Figure, *a: Any, **k: Any) -> Any:
        ax = real(self, *a, **k)
        drawn.append(ax)
        return ax

    times = {"astar": {"a.map": 1.0, "b.map": 2.0}, "lrtastar": {"a.map": 300.0, "b.map": 900.0}}
    agg = _agg("movingai", "map", {"solving_time_ms": times})
    monkeypatch.setattr(Figure, "add_subplot", spy)
    figures.plot_metric(agg, "solving_time_ms", "Solving time (ms)", tmp_path, "m")
    (ax,) = drawn
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "Map"
    assert all(line.get_linestyle() == "None" for line in ax.get_lines())  # dots, no joins
    assert (tmp_path / "m-solving_time_ms.png").read_bytes()[:4] == b"\x89PNG"


def test_leaderboard_ranks_per_setting_and_marks_the_paper_pick() -> None:
    from gridpilot.benchmarks.report import leaderboard

    times = {"arastar": {"m": 3.0}, "rtaastar": {"m": 1.0}, "astar": {"m": 2.0}}
    agg = _agg("x", "map", {"solving_time_ms": times})
    agg.per_setting["m"] = {"sg_euclidean": 200.0}  # >= D: the paper picks RTAA*
    rows = leaderboard(agg, "solving_time_ms")
    assert [(r["rank"], r["planner"], r["pick"]) for r in rows] == [
        (1, "rtaastar", True),
        (2, "astar", False),
        (3, "arastar", False),
    ]
    with pytest.raises(ValueError, match="unknown metric"):
        leaderboard(agg, "speed")

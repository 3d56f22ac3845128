"""The dynamic benchmark: seeded presets, a resumable sweep into the episodes table,
the targets' arithmetic, and the dynamic selector's fit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.episodes import done_episode_keys, insert_episode, list_episodes
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.dynamic import cases, run_sweep
from gridpilot.benchmarks.dynamic.__main__ import main
from gridpilot.benchmarks.dynamic.summary import setting_table, targets
from gridpilot.plugins.errors import InputError
from gridpilot.plugins.registry import default_registry
from gridpilot.selector.dynamic import DEFAULT_DYNAMIC_RULE, DynamicPriority, fit_dynamic


def test_presets_are_seeded_and_complete() -> None:
    a = cases("dynamic-unknown", movingai=None, reduced=True)
    b = cases("dynamic-unknown", movingai=None, reduced=True)
    assert [c.key for c in a] == [c.key for c in b]
    assert {c.setting["radius"] for c in a} == {1, 3, 7}
    changes = cases("dynamic-changes", movingai=None, reduced=True)
    assert {c.setting["k"] for c in changes} == {1, 5, 20}
    assert all(c.spec.changes.every == 5 for c in changes)
    full = cases("dynamic-unknown", movingai=None)
    assert {(c.setting["size"], c.setting["density"]) for c in full} == {
        (s, d) for s in (128, 256) for d in (0.1, 0.2, 0.25, 0.35)
    }
    with pytest.raises(ValueError, match="unknown dynamic preset"):
        cases("dynamic-nope", movingai=None)


def test_sweep_resumes_without_duplicates(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'e.sqlite3'}")
    upgrade(engine)
    registry = default_registry()
    few = [c for c in cases("dynamic-unknown", movingai=None, reduced=True)
           if c.setting["size"] == 128][:2]  # fmt: skip
    with make_session_factory(engine)() as session:

        def sink(row: dict[str, Any]) -> None:
            assert insert_episode(session, values=row)
            session.commit()

        made = run_sweep("dynamic-unknown", few, ["dstar_lite"], registry, sink=sink,
                         progress=False)  # fmt: skip
        assert made == 2
        done = done_episode_keys(session, preset="dynamic-unknown")
        again = run_sweep("dynamic-unknown", few, ["dstar_lite", "rtaastar"], registry,
                          sink=sink, done=done, progress=False)  # fmt: skip
        assert again == 2  # only the new planner's episodes
        rows = list_episodes(session, preset="dynamic-unknown")
        assert len(rows) == 4 and all(r["status"] == "reached" for r in rows)
        assert not insert_episode(session, values=rows[0])  # the unique key holds
    table = setting_table(rows, ["radius"])
    assert {t["planner"] for t in table} == {"dstar_lite", "rtaastar"}


def _row(case: str, planner: str, total: float, worst: float, ratio: float) -> dict[str, Any]:
    return {"case_key": case, "instance": case, "planner": planner, "status": "reached",
            "setting": {"kind": "unknown", "size": 256, "density": 0.25, "radius": 3},
            "total_planning_ms": total, "max_move_planning_ms": worst,
            "max_later_move_ms": worst / 2, "cost_ratio": ratio}  # fmt: skip


def test_targets_pair_by_case() -> None:
    rows = [_row("a", "astar", 100, 10, 1.1), _row("a", "dstar_lite", 5, 1, 1.1),
            _row("b", "astar", 100, 10, 1.1), _row("b", "dstar_lite", 20, 1, 1.1),
            _row("a", "rtaastar", 9, 0.3, 1.3)]  # fmt: skip
    found = {t["target"]: t for t in targets(rows)}
    lite = found["dstar_lite total planning time >= 10x less than repeated A*"]
    assert lite["met"] and "12.50x over 2 cases" in lite["measured"]
    assert "call floor" not in lite["measured"]  # no floor given, no bound
    assert found["rtaastar (lookahead 250) max move time <= 0.2 ms, median episode"]["met"]
    assert found["rtaastar (lookahead 250) max move time <= 0.2 ms, every episode"]["met"]


def test_total_time_target_bounds_the_ratio_by_the_call_floor() -> None:
    # Case a: A* took 100 ms; D* Lite's first move took 4 ms and it replanned 11
    # times, so even at a 1 ms floor per later replan it needs 4 + 10 = 14 ms (7.1x).
    # Case b: 2 ms first move, 1 replan: at most 100 / 2 = 50x.
    rows = [_row("a", "astar", 100, 10, 1.1),
            {**_row("a", "dstar_lite", 20, 4, 1.1), "first_move_ms": 4.0, "replans": 11},
            _row("b", "astar", 100, 10, 1.1),
            {**_row("b", "dstar_lite", 20, 2, 1.1), "first_move_ms": 2.0, "replans": 1},
            {**_row("c", "dstar_lite", 20, 2, 1.1), "first_move_ms": None,
             "replans": 1}]  # fmt: skip
    found = {t["target"]: t for t in targets(rows, {"dstar_lite": 1.0})}
    lite = found["dstar_lite total planning time >= 10x less than repeated A*"]
    assert "at most 28.6x (median; 1 of 2 cases reach 10x)" in lite["measured"]
    assert "1000.0 µs" in lite["measured"]


def test_realtime_target_is_judged_on_the_median_and_on_every_episode() -> None:
    rows = [{**_row(c, "rtaastar", 9, 0.6, 1.3), "max_later_move_ms": t}
            for c, t in (("a", 0.1), ("b", 0.15), ("c", 0.5))]  # fmt: skip
    found = {t["target"]: t for t in targets(rows)}
    assert found["rtaastar (lookahead 250) max move time <= 0.2 ms, median episode"]["met"]
    every = found["rtaastar (lookahead 250) max move time <= 0.2 ms, every episode"]
    assert not every["met"] and "worst 0.500 ms" in every["measured"]


def test_fit_dynamic_ranks_complete_planners_only() -> None:
    rows = [_row("a", "astar", 100, 10, 1.0), _row("a", "dstar_lite", 5, 2, 1.1),
            _row("b", "astar", 100, 10, 1.0), _row("b", "dstar_lite", 6, 2, 1.1),
            _row("a", "rtaastar", 1, 0.1, 1.5),
            {**_row("b", "rtaastar", 1, 0.1, 1.5), "status": "gave_up"}]  # fmt: skip
    rule = fit_dynamic(rows, source="test")
    assert rule.ranking[DynamicPriority.TOTAL_PLANNING_TIME] == ("dstar_lite", "astar")
    assert rule.ranking[DynamicPriority.PATH_COST][0] == "astar"
    with pytest.raises(InputError):
        fit_dynamic([], source="none")
    decision = rule.select(None, "reaction_time")  # type: ignore[arg-type]
    assert decision.planner == "dstar_lite" and decision.alternatives == ("astar",)
    assert DEFAULT_DYNAMIC_RULE.select(None, "total_planning_time").planner  # type: ignore[arg-type]
    with pytest.raises(InputError, match="reaction_time"):
        rule.select(None, "memory")  # type: ignore[arg-type]


def test_query_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    url = f"sqlite:///{tmp_path / 'q.sqlite3'}"
    assert main(["--database", url, "query", "--json"]) == 0
    assert capsys.readouterr().out.strip() == "[]"


def test_summary_and_report_tables_share_their_cells() -> None:
    from gridpilot.benchmarks.dynamic.report import _md_table
    from gridpilot.benchmarks.dynamic.summary import table_cells

    row = {
        "planner": "dstar_lite", "radius": 3, "reached": 2, "episodes": 3, "total_ms": 1.234,
        "max_move_ms": 0.5, "worst_max_move_ms": 0.75, "max_later_move_ms": 0.25,
        "cost_ratio": None,
    }  # fmt: skip
    cells = ["dstar_lite", "3", "2/3", "1.23", "0.500", "0.750", "0.250", "-"]
    assert table_cells(row, ["radius"]) == cells
    assert _md_table([row], ["radius"])[2] == "| " + " | ".join(cells) + " |"
    assert table_cells({**row, "cost_ratio": 1.0456}, ["radius"])[-1] == "1.046"

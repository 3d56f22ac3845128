"""Presets: the paper's settings, the stated choices, the listing, the budget."""

from __future__ import annotations

import json

import pytest

from gridpilot.benchmarks.presets import (
    PAPER_PLANNERS,
    PAPER_PRESETS,
    estimate_seconds,
    get_preset,
    presets,
)
from gridpilot.plugins.grid import Heuristic
from gridpilot.service.cli import main


@pytest.mark.parametrize("name", PAPER_PRESETS)
def test_paper_presets_use_the_papers_settings(name: str) -> None:
    p = get_preset(name)
    assert p.repeats == 100 and p.heuristic is Heuristic.EUCLIDEAN
    assert p.planners == PAPER_PLANNERS
    assert (
        dict(p.planner_settings["lrtastar"])
        == dict(p.planner_settings["rtaastar"])
        == {"lookahead": 250}
    )
    assert dict(p.planner_settings["arastar"]) == {"initial_epsilon": 2.5}
    assert p.rationale  # every preset says what it chose where the paper is silent
    if p.settings[0].generator == "random":
        assert p.instances_per_setting == 10


def test_paper_fixed_values_and_sweeps() -> None:
    distance = get_preset("paper-distance")
    assert {s.params["size"] for s in distance.settings} == {300}
    assert {s.params["density"] for s in distance.settings} == {0.25}
    assert 140.0 in [s.value for s in distance.settings]
    density = get_preset("paper-density")
    assert {s.params["distance"] for s in density.settings} == {140.0}
    assert {0.2, 0.25, 0.35} <= {s.value for s in density.settings}
    size = get_preset("paper-grid-size")
    assert [s.value for s in size.settings][-1] == 300 and size.settings[-1].params[
        "distance"
    ] == 140.0
    walls = get_preset("paper-walls")
    assert [(s.params["walls"], s.params["wall_length"]) for s in walls.settings] == [
        (w, 16) for w in range(1, 7)
    ]
    length = get_preset("paper-wall-length")
    assert [s.params["wall_length"] for s in length.settings] == [16, 18, 20, 22, 24, 26, 28]


def test_full_paper_experiment_fits_the_budget_at_measured_speeds() -> None:
    # Measured on this 2-core machine under load (README): ~1.0 s per planner run of
    # 102 calls, i.e. ~10 ms per call including the harness's overhead.
    minutes = (
        estimate_seconds(PAPER_PRESETS, ms_per_call=8.0, workers=2, overhead_ms_per_run=200) / 60
    )
    assert minutes <= 15.0, minutes


def test_smoke_is_small() -> None:
    smoke = get_preset("smoke")
    assert smoke.count_instances() * len(smoke.planners) * smoke.repeats <= 50


def test_presets_command_lists_every_preset(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "presets", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert set(listed) == set(presets())
    assert listed["paper-distance"]["settings"][0]["size"] == 300
    assert main(["bench", "presets"]) == 0
    text = capsys.readouterr().out
    assert "full paper experiment" in text and "rationale:" in text


def test_db_upgrade_command(tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    from pathlib import Path

    url = f"sqlite:///{Path(str(tmp_path)) / 'u.sqlite3'}"
    assert main(["db", "upgrade", "--db", url]) == 0
    from gridpilot.benchmarks.db.migrate import head_revision

    assert f"database at revision {head_revision()} (was None)" in capsys.readouterr().out
    assert main(["db", "upgrade", "--db", url]) == 0
    assert "(up to date)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--preset", "nope"], "unknown preset 'nope'"),
        (["--resume", "77"], "no sweep 77"),
        (["--preset", "smoke", "--planners", "zzz"], "unknown planner 'zzz'"),
        ([], "needs one of --preset NAME, --preset-file FILE, --maps DIR or --resume SWEEP_ID"),
    ],
    ids=["unknown-preset", "unknown-sweep", "unknown-planner", "nothing-to-run"],
)
def test_bench_run_rejects_bad_requests(
    argv: list[str], message: str, tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    from pathlib import Path

    url = f"sqlite:///{Path(str(tmp_path)) / 'e.sqlite3'}"
    assert main(["bench", "run", "--db", url, *argv]) == 2
    assert message in capsys.readouterr().err

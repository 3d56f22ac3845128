"""Preset files: every built-in preset round-trips through TOML, and a file runs."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from gridpilot.benchmarks.preset_files import (
    PresetFileError,
    preset_from_dict,
    preset_to_dict,
    read_preset_file,
)
from gridpilot.benchmarks.presets import presets
from gridpilot.service.cli import main

SWEEP = """
name = "my-density"
varied = "density"
instances_per_setting = 1
repeats = 1
planners = ["astar", "lrtastar"]
references = []

[planner_settings.lrtastar]
lookahead = 40

[[settings]]
label = "d0.1"
value = 0.1
generator = "random"
size = 20
density = 0.1
distance = 10.0

[[settings]]
label = "d0.2"
value = 0.2
generator = "random"
size = 20
density = 0.2
distance = 10.0
"""


@pytest.mark.parametrize("name", sorted(presets()))
def test_builtin_presets_round_trip_through_toml(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["bench", "presets", "--show", name]) == 0
    data = tomllib.loads(capsys.readouterr().out)
    assert preset_to_dict(preset_from_dict(data)) == preset_to_dict(presets()[name])


def test_a_preset_file_runs_a_sweep_with_its_planner_settings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "my.toml"
    path.write_text(SWEEP)
    db = f"sqlite:///{tmp_path / 'p.sqlite3'}"
    assert main(["bench", "run", "--preset-file", str(path), "--workers", "1", "--db", db]) == 0
    assert "sweep 1 (my-density): 4 runs planned" in capsys.readouterr().out
    assert main(["bench", "sweeps", "--format", "json", "--db", db]) == 0
    capsys.readouterr()
    assert (
        main(["bench", "results", "--format", "csv", "--where", "planner=lrtastar", "--db", db])
        == 0
    )
    rows = capsys.readouterr().out.strip().splitlines()[1:]
    assert len(rows) == 2


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('generator = "random"', 'generator = "noise"', 1), "generator 'noise' is not one of"),
        (("distance = 10.0", "", 1), "settings[0]: missing distance"),
        (("repeats = 1", "repeat = 1", 1), "unknown key 'repeat'"),
    ],
    ids=["bad-generator", "missing-input", "unknown-key"],
)
def test_bad_preset_files_say_what_to_fix(
    tmp_path: Path, edit: tuple[str, str, int], message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(SWEEP.replace(*edit))
    with pytest.raises(PresetFileError, match=re.escape(message)):
        read_preset_file(path)

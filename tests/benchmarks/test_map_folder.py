"""``gridpilot bench run --maps DIR``: every map of a folder becomes a setting."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gridpilot.benchmarks.generators import Instance
from gridpilot.benchmarks.map_folder import folder_instances, map_files
from gridpilot.plugins.grid import Heuristic
from gridpilot.service.cli import main

TEXT_MAP = "....#...\n..#.#...\n..#.....\n........\n"


def test_random_pairs_on_a_map_without_scenarios_are_connected_and_spread(
    tmp_path: Path,
) -> None:
    (tmp_path / "room.txt").write_text(TEXT_MAP)
    made = [
        i for i in folder_instances(tmp_path, "room.txt", 4, seed=3) if isinstance(i, Instance)
    ]
    assert len(made) == 4 and len({(i.start, i.goal) for i in made}) == 4
    dists = [Heuristic.EUCLIDEAN.distance(i.start, i.goal) for i in made]
    assert dists == sorted(dists) and dists[-1] > dists[0]
    assert all(i.optimal_cost is not None for i in made)
    again = [
        i for i in folder_instances(tmp_path, "room.txt", 4, seed=3) if isinstance(i, Instance)
    ]
    assert [i.key for i in again] == [i.key for i in made]


@pytest.mark.movingai
def test_bench_run_maps_puts_rows_for_both_maps_and_csv_lists_them(
    movingai: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "maps"
    folder.mkdir()
    for name in ("dao/arena.map", "dao/arena.map.scen", "da2/ht_chantry.map"):
        shutil.copy(movingai / name, folder)
    assert map_files(folder) == ["arena.map", "ht_chantry.map"]
    db = f"sqlite:///{tmp_path / 'm.sqlite3'}"
    run = ["bench", "run", "--maps", str(folder), "--per-map", "2", "--planners", "astar"]
    assert main([*run, "--repeats", "1", "--workers", "1", "--db", db]) == 0
    capsys.readouterr()
    assert main(["bench", "results", "--format", "csv", "--db", db]) == 0
    header, *rows = capsys.readouterr().out.strip().splitlines()
    setting = header.split(",").index("setting")
    assert (
        sorted(r.split(",")[setting] for r in rows) == ["arena.map"] * 2 + ["ht_chantry.map"] * 2
    )


def test_bench_run_maps_on_an_empty_folder_fails_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = f"sqlite:///{tmp_path / 'e.sqlite3'}"
    assert main(["bench", "run", "--maps", str(tmp_path), "--db", db]) == 2
    assert f"{tmp_path.resolve()} holds no map file" in capsys.readouterr().err

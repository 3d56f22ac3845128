"""Reading grids and scenarios; the bad-input catalogue with line and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gridpilot.plugins.errors import GridFormatError, GridTooLargeError, InputError
from gridpilot.plugins.formats import (
    Scenario,
    grid_from_rows,
    grid_to_movingai,
    load_grid_file,
    parse_movingai_map,
    parse_scenarios,
    read_movingai_map,
    read_scenarios,
    spread_over_buckets,
)
from gridpilot.plugins.grid import Grid

MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n.@T.\nGSWO\n"


def test_text_rows_accept_both_blocked_characters() -> None:
    grid = grid_from_rows(["..#", "@..", ".\r"[:1] + "..\r"])
    assert grid.blocked.tolist() == [[0, 0, 1], [1, 0, 0], [0, 0, 0]]


def test_movingai_terrain_characters() -> None:
    grid = parse_movingai_map(MAP)
    assert (grid.width, grid.height) == (4, 3)
    # . G S passable; @ O T W blocked
    assert grid.blocked.tolist() == [[0, 0, 0, 0], [0, 1, 1, 0], [0, 0, 1, 1]]


def test_movingai_crlf_is_the_same_map() -> None:
    assert parse_movingai_map(MAP.replace("\n", "\r\n")) == parse_movingai_map(MAP)


def test_movingai_write_read_round_trip() -> None:
    grid = Grid(np.random.default_rng(3).random((7, 5)) < 0.3)
    assert parse_movingai_map(grid_to_movingai(grid)) == grid


def test_load_grid_file_tells_the_formats_apart(tmp_path: Path) -> None:
    rows = tmp_path / "rows.txt"
    rows.write_text("..#\n...\n\n")
    movingai = tmp_path / "m.map"
    movingai.write_text(MAP)
    assert load_grid_file(rows).blocked.tolist() == [[0, 0, 1], [0, 0, 0]]
    assert load_grid_file(movingai) == read_movingai_map(movingai)


# --- the bad-input catalogue: typed error, what is wrong, and where ---


def test_ragged_rows_name_line_and_column() -> None:
    with pytest.raises(GridFormatError) as info:
        grid_from_rows(["....", "....", "..."])
    err = info.value
    assert (err.line, err.column) == (3, 4)
    assert "line 3, column 4" in str(err) and "3 cells" in str(err) and "4" in str(err)


def test_ragged_movingai_row_against_the_header_width() -> None:
    text = MAP.replace(".@T.", ".@T..")
    with pytest.raises(GridFormatError) as info:
        parse_movingai_map(text)
    assert info.value.line == 6 and "header's width" in str(info.value)


@pytest.mark.parametrize(
    ("rows", "line", "column", "char"),
    [(["..", ".x"], 2, 2, "x"), (["?.", ".."], 1, 1, "?"), (["..", "..", "T."], 3, 1, "T")],
    ids=["letter", "punctuation", "movingai-char-in-text-rows"],
)
def test_unknown_text_characters(rows: list[str], line: int, column: int, char: str) -> None:
    with pytest.raises(GridFormatError) as info:
        grid_from_rows(rows)
    assert (info.value.line, info.value.column) == (line, column)
    assert repr(char) in str(info.value) and "use one of" in str(info.value)


def test_unknown_movingai_character() -> None:
    with pytest.raises(GridFormatError) as info:
        parse_movingai_map(MAP.replace("GSWO", "GS#O"))
    assert (info.value.line, info.value.column) == (7, 3)
    assert "'#'" in str(info.value)


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("typo octile\nheight 3\nwidth 4\nmap\n", 1, "unexpected header line"),
        ("type octile\nheight three\nwidth 4\nmap\n....\n", 2, "integers"),
        ("type octile\nheight 3\nwidth 4\n....\n", 4, "unexpected header line"),
        (MAP.replace("height 3", "height 4"), 8, "says height 4 but the map has 3 rows"),
        (MAP.replace("height 3", "height 2"), 7, "says height 2 but the map has 3 rows"),
    ],
    ids=["bad-keyword", "non-integer", "no-map-line", "too-few-rows", "too-many-rows"],
)
def test_wrong_movingai_header(text: str, line: int, fragment: str) -> None:
    with pytest.raises(GridFormatError) as info:
        parse_movingai_map(text)
    assert info.value.line == line
    assert fragment in str(info.value)


def test_missing_movingai_header() -> None:
    with pytest.raises(GridFormatError, match="missing MovingAI header"):
        parse_movingai_map("type octile\n")


@pytest.mark.parametrize(
    "source",
    [[], [""], "type octile\nheight 0\nwidth 4\nmap\n"],
    ids=["no-rows", "empty-row", "zero-header"],
)
def test_zero_size(source: list[str] | str) -> None:
    with pytest.raises(GridFormatError):
        if isinstance(source, str):
            parse_movingai_map(source)
        else:
            grid_from_rows(source)


def test_cell_limit_is_checked_before_the_body_is_read() -> None:
    # A header claiming a huge map fails on the limit, not on the (absent) rows.
    with pytest.raises(GridTooLargeError) as info:
        parse_movingai_map("type octile\nheight 100000\nwidth 100000\nmap\n", max_cells=10**6)
    assert isinstance(info.value, InputError) and "max-cells" in str(info.value)
    with pytest.raises(GridTooLargeError):
        grid_from_rows(["....", "...."], max_cells=7)
    assert grid_from_rows(["....", "...."], max_cells=8).cells == 8


# --- scenarios ---

SCEN_V1 = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t0\t3\n1\tm.map\t4\t3\t0\t0\t3\t2\t4.41421\n"


def test_scenarios_parse_with_line_numbers() -> None:
    rows = parse_scenarios(SCEN_V1, width=4, height=3)
    assert [(s.line, s.bucket, s.start, s.goal) for s in rows] == [
        (2, 0, (0, 0), (3, 0)),
        (3, 1, (0, 0), (3, 2)),
    ]
    assert rows[1].optimal_length == pytest.approx(4.41421)


def test_scenario_tolerance_follows_the_printed_precision() -> None:
    v1 = Scenario(2, 0, (0, 0), (1, 1), 1058.67, "1")
    assert v1.agrees(1058.6745) and not v1.agrees(1058.9)
    old = Scenario(2, 0, (0, 0), (1, 1), 1.41, "1.0")  # version 1.0 rounds to 2 decimals
    assert old.agrees(2**0.5) and not old.agrees(1.42)
    assert Scenario(2, 0, (0, 0), (0, 0), 0.0, "1").agrees(0.0)


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("0\tm\t4\t3\t0\t0\t1\t1\t1\n", 1, "starts with 'version"),
        ("version 2\n", 1, "unsupported scenario version"),
        ("version 1\n0\tm\t4\t3\t0\t0\t1\t1\n", 2, "8 fields, expected 9"),
        ("version 1\n0\tm\t4\t3\t0\tx\t1\t1\t1\n", 2, "must be numbers"),
        ("version 1\n\n0\tm\t5\t3\t0\t0\t1\t1\t1\n", 3, "5x3 map but the map is 4x3"),
    ],
    ids=["no-version", "bad-version", "short-row", "not-a-number", "wrong-map-size"],
)
def test_bad_scenarios(text: str, line: int, fragment: str) -> None:
    with pytest.raises(GridFormatError) as info:
        parse_scenarios(text, width=4, height=3)
    assert info.value.line == line and fragment in str(info.value)


def test_read_scenarios_checks_against_the_grid(tmp_path: Path) -> None:
    path = tmp_path / "m.map.scen"
    path.write_text(SCEN_V1.replace("\n", "\r\n"))
    assert len(read_scenarios(path, Grid.empty(4, 3))) == 2
    with pytest.raises(GridFormatError):
        read_scenarios(path, Grid.empty(5, 3))


def test_spread_over_buckets_covers_the_whole_file() -> None:
    rows = [Scenario(i + 2, i // 10, (0, 0), (1, 1), float(i), "1") for i in range(100)]
    picked = spread_over_buckets(rows, 10)
    assert len(picked) == 10 and {s.bucket for s in picked} == set(range(10))
    assert spread_over_buckets(rows, None) == rows and spread_over_buckets(rows, 500) == rows


def test_real_movingai_files_parse(movingai: Path) -> None:
    for path in sorted(movingai.rglob("*.map")):
        grid = read_movingai_map(path)
        scenarios = read_scenarios(path.with_name(path.name + ".scen"), grid)
        assert scenarios, path
        assert all(grid.in_bounds(s.start) and grid.in_bounds(s.goal) for s in scenarios)

"""The grid model: construction, immutability, bit packing, heuristics, size limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridpilot.plugins.errors import GridFormatError, GridTooLargeError, InputError
from gridpilot.plugins.grid import SQRT2, Grid, Heuristic, Movement


@pytest.fixture
def small() -> Grid:
    return Grid(np.array([[0, 1, 0], [0, 0, 0]], dtype=bool))


def test_coordinates_are_x_column_y_row(small: Grid) -> None:
    assert (small.width, small.height, small.cells) == (3, 2, 6)
    assert not small.is_free((1, 0))  # x=1, y=0 is the blocked cell
    assert small.is_free((0, 1)) and small.is_free((2, 1))
    assert small.density == pytest.approx(1 / 6)


def test_out_of_bounds_cells_are_neither_in_bounds_nor_free(small: Grid) -> None:
    for cell in [(-1, 0), (3, 0), (0, 2), (0, -1)]:
        assert not small.in_bounds(cell)
        assert not small.is_free(cell)


def test_grid_is_immutable_and_does_not_alias_the_callers_array() -> None:
    array = np.zeros((2, 2), dtype=bool)
    grid = Grid(array)
    array[0, 0] = True
    assert grid.is_free((0, 0))
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True
    changed = grid.with_cells({(1, 0): True})
    assert grid.is_free((1, 0)) and not changed.is_free((1, 0))


def test_equal_content_means_equal_hash(small: Grid) -> None:
    same = Grid(small.blocked.copy())
    assert same == small and hash(same) == hash(small)
    assert small.with_cells({(0, 0): True}) != small
    # Same bits, different shape: not the same grid.
    assert Grid(np.zeros((2, 3), bool)).content_hash != Grid(np.zeros((3, 2), bool)).content_hash


def test_from_array_treats_nonzero_as_blocked() -> None:
    grid = Grid.from_array(np.array([[0, 2], [-1, 0]]))
    assert grid.blocked.tolist() == [[False, True], [True, False]]
    assert grid.blocked.dtype == np.bool_ and grid.blocked.flags.c_contiguous


@pytest.mark.parametrize(
    "array",
    [np.zeros((0, 3)), np.zeros((3, 0)), np.zeros(4), np.zeros((2, 2, 2))],
    ids=["no-rows", "no-columns", "1-d", "3-d"],
)
def test_from_array_rejects_degenerate_shapes(array: np.ndarray) -> None:
    with pytest.raises(GridFormatError):
        Grid.from_array(array)


def test_from_array_enforces_the_cell_limit() -> None:
    with pytest.raises(GridTooLargeError) as info:
        Grid.from_array(np.zeros((10, 11)), max_cells=100)
    assert isinstance(info.value, InputError)
    assert (info.value.cells, info.value.limit) == (110, 100)
    assert "110 cells" in str(info.value) and "100" in str(info.value)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_bits_round_trip(width: int, height: int, seed: int) -> None:
    blocked = np.random.default_rng(seed).random((height, width)) < 0.4
    grid = Grid(blocked)
    assert Grid.from_bits(width, height, grid.to_bits()) == grid


def test_from_bits_rejects_bad_payloads() -> None:
    with pytest.raises(GridFormatError, match="base64"):
        Grid.from_bits(2, 2, "not base64!")
    with pytest.raises(GridFormatError, match="needs 1"):
        Grid.from_bits(2, 2, "AAAA")  # 3 bytes for a 4-cell grid
    with pytest.raises(GridTooLargeError):
        Grid.from_bits(100, 100, "", max_cells=99)


def test_rows_round_trip(small: Grid) -> None:
    assert small.to_rows() == [".#.", "..."]


@pytest.mark.parametrize(
    ("a", "b", "octile", "euclidean"),
    [((0, 0), (3, 0), 3.0, 3.0), ((0, 0), (3, 3), 3 * SQRT2, 3 * SQRT2),
     ((1, 2), (4, 8), 3 * SQRT2 + 3, math.hypot(3, 6)), ((5, 5), (5, 5), 0.0, 0.0)],
)  # fmt: skip
def test_heuristics(
    a: tuple[int, int], b: tuple[int, int], octile: float, euclidean: float
) -> None:
    assert Heuristic.OCTILE.distance(a, b) == pytest.approx(octile)
    assert Heuristic.EUCLIDEAN.distance(a, b) == pytest.approx(euclidean)
    assert Heuristic.EUCLIDEAN.distance(a, b) <= Heuristic.OCTILE.distance(a, b) + 1e-12


def test_movement_models_are_named() -> None:
    assert Movement("8-connected") is Movement.OCTILE
    assert {m.value for m in Movement} == {
        "8-connected",
        "8-connected-corner-cutting",
        "4-connected",
    }

"""The search space's movement modes: which standard table a space uses, and the
direction tables the specialised kernels read instead of the side offsets."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.kernels.space import (
    COST_EPS,
    MODE_CUTTING,
    MODE_FOUR,
    MODE_OCTILE,
    SQRT2,
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    SearchSpace,
    costs_differ,
    movement_mode,
)

MODES = {Movement.FOUR: MODE_FOUR, Movement.OCTILE: MODE_OCTILE}
MODES[Movement.OCTILE_CORNER_CUTTING] = MODE_CUTTING


def _space(movement: Movement, width: int = 5) -> SearchSpace:
    grid = Grid(np.zeros((4, width), dtype=bool))
    return SearchSpace.from_problem(Problem(grid, (0, 0), (0, 1), movement))


@pytest.mark.parametrize("width", [1, 5, 17])
@pytest.mark.parametrize("movement", list(Movement), ids=str)
def test_mode_names_the_movement(movement: Movement, width: int) -> None:
    assert movement_mode(_space(movement, width)) == MODES[movement]


@pytest.mark.parametrize("movement", list(Movement), ids=str)
def test_direction_tables_match_the_neighbour_table(movement: Movement) -> None:
    space = _space(movement)
    n = space.offsets.shape[0]
    assert np.array_equal(space.offsets, STEP_DY[:n] * space.wp + STEP_DX[:n])
    for k in range(4, n):
        # The straight neighbours a diagonal passes between are the bits of its sides.
        passes = {j for j in range(4) if STRAIGHT_SIDES[k] >> j & 1}
        assert passes == {
            j for j in range(4) if (STEP_DX[j], STEP_DY[j]) in {(STEP_DX[k], 0), (0, STEP_DY[k])}
        }
        if movement is Movement.OCTILE:
            assert {space.side_a[k], space.side_b[k]} == {int(space.offsets[j]) for j in passes}
    assert not STRAIGHT_SIDES[:4].any()


def test_a_table_in_another_order_is_refused() -> None:
    space = _space(Movement.OCTILE)
    order = [1, 0, 2, 3, 4, 5, 6, 7]
    swapped = dataclasses.replace(
        space,
        offsets=space.offsets[order],
        costs=space.costs[order],
        side_a=space.side_a[order],
        side_b=space.side_b[order],
    )
    with pytest.raises(ValueError, match="standard neighbour table"):
        movement_mode(swapped)


def test_costs_differ_within_the_tolerance_only() -> None:
    routes = (1.0 + SQRT2) + SQRT2, (SQRT2 + SQRT2) + 1.0  # one cost, two float sums
    assert routes[0] != routes[1]
    assert not costs_differ(*routes)
    assert costs_differ(2.0 + SQRT2, 3.0 + SQRT2)
    assert costs_differ(1.0, 1.0 + 3 * COST_EPS)
    assert not costs_differ(math.inf, math.inf)
    assert costs_differ(math.inf, 1e9)

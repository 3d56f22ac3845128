"""Problem features: exact values on hand-made grids, the supercover against an
independent exact-fraction walk, and the measured cost."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.selector.features import (
    BASE_FEATURES,
    FEATURE_NAMES,
    compute_features,
    segment_profile,
)


def oracle_profile(
    blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> tuple[int, int, int]:
    """Steps along the segment between cell centres, from its exact crossing events."""
    (x0, y0), (x1, y1) = start, goal
    adx, ady = abs(x1 - x0), abs(y1 - y0)
    events: dict[Fraction, set[str]] = {}
    for k in range(1, adx + 1):
        events.setdefault(Fraction(2 * k - 1, 2 * adx), set()).add("x")
    for j in range(1, ady + 1):
        events.setdefault(Fraction(2 * j - 1, 2 * ady), set()).add("y")
    sx = 1 if x1 > x0 else -1
    sy = 1 if y1 > y0 else -1
    x, y = x0, y0
    seq = [bool(blocked[y, x])]
    for t in sorted(events):
        if events[t] == {"x", "y"}:  # through a corner: both side cells, one step
            seq.append(bool(blocked[y, x + sx] or blocked[y + sy, x]))
        if "x" in events[t]:
            x += sx
        if "y" in events[t]:
            y += sy
        seq.append(bool(blocked[y, x]))
    assert (x, y) == (x1, y1)
    runs = sum(1 for i, b in enumerate(seq) if b and (i == 0 or not seq[i - 1]))
    return len(seq), sum(seq), runs


def test_empty_grid() -> None:
    f = compute_features(Problem(Grid.empty(10, 5), (0, 0), (9, 4)))
    assert (f.width, f.height, f.cells, f.density) == (10, 5, 50, 0.0)
    assert f.sg_distance_euclidean == pytest.approx(math.hypot(9, 4))
    assert f.sg_distance_octile == pytest.approx(5 + 4 * math.sqrt(2))
    assert f.segment_blocked_fraction == 0.0 and f.segment_wall_runs == 0
    assert f.start_component_fraction is None
    assert set(f.as_dict()) == set(BASE_FEATURES)
    assert f.compute_ms > 0.0


def test_walls_crossed_and_component() -> None:
    rows = np.zeros((7, 9), dtype=bool)
    rows[2, 0:8] = True  # wall from the left, gap at x = 8
    rows[4, 1:9] = True  # wall from the right, gap at x = 0
    f = compute_features(Problem(Grid.from_array(rows), (4, 0), (4, 6)), components=True)
    assert f.segment_cells == 7
    assert f.segment_wall_runs == 2
    assert f.segment_blocked_fraction == pytest.approx(2 / 7)
    assert f.density == pytest.approx(16 / 63)
    assert f.start_component_fraction == 1.0
    assert set(f.as_dict()) == set(FEATURE_NAMES)


def test_component_fraction_sees_the_movement_rule() -> None:
    # Two free cells touching only at a corner: reachable only when corners are cut.
    rows = np.array([[False, True], [True, False]])
    grid = Grid.from_array(rows)
    strict = compute_features(Problem(grid, (0, 0), (1, 1)), components=True)
    cutting = compute_features(
        Problem(grid, (0, 0), (1, 1), movement=Movement.OCTILE_CORNER_CUTTING), components=True
    )
    assert strict.start_component_fraction == 0.5
    assert cutting.start_component_fraction == 1.0
    # The segment passes the corner: one step, blocked since either side cell is.
    assert segment_profile(rows, (0, 0), (1, 1)) == (3, 1, 1)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 12),
    st.integers(1, 12),
    st.data(),
)
def test_segment_matches_exact_walk(w: int, h: int, data: st.DataObject) -> None:
    seed = data.draw(st.integers(0, 2**31))
    blocked = np.random.default_rng(seed).random((h, w)) < 0.4
    cell = st.tuples(st.integers(0, w - 1), st.integers(0, h - 1))
    start, goal = data.draw(cell), data.draw(cell)
    assert segment_profile(blocked, start, goal) == oracle_profile(blocked, start, goal)
    # Symmetric: the walk back crosses the same cells.
    assert segment_profile(blocked, goal, start) == oracle_profile(blocked, goal, start)

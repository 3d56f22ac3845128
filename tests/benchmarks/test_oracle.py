"""The shared oracle's shortcut: blocking cells in a built move graph equals rebuilding it."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from gridpilot.benchmarks.oracle import block_cells, move_graph
from gridpilot.plugins.grid import Movement


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    width=st.integers(2, 12),
    height=st.integers(2, 12),
    count=st.integers(1, 6),
    movement=st.sampled_from(list(Movement)),
)
def test_block_cells_equals_a_rebuilt_graph(
    seed: int, width: int, height: int, count: int, movement: Movement
) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((height, width)) < 0.25
    cells = [(int(rng.integers(width)), int(rng.integers(height))) for _ in range(count)]
    after = blocked.copy()
    for x, y in cells:
        after[y, x] = True
    shortcut = block_cells(move_graph(blocked, movement), width, cells, movement)
    rebuilt = move_graph(after, movement)
    # Same finite edges (the shortcut keeps dropped moves as inf weights) ...
    finite = shortcut.copy()
    finite.data[~np.isfinite(finite.data)] = 0.0
    finite.eliminate_zeros()
    assert (finite != rebuilt).nnz == 0
    # ... and the same distances from every cell.
    np.testing.assert_array_equal(dijkstra(shortcut), dijkstra(rebuilt))

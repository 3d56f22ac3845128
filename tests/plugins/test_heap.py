"""The indexed heap against a dictionary model: order, slot table and absent items."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gridpilot.plugins.kernels.heap import (
    ABSENT,
    heap_arrays,
    heap_lower,
    heap_pop,
    heap_push,
    heap_remove,
)

OPS = st.lists(
    st.tuples(st.sampled_from(["push", "push", "lower", "pop", "remove"]), st.integers(0, 29),
              st.integers(0, 4), st.integers(0, 2)),
    max_size=120,
)  # fmt: skip


@settings(max_examples=150, deadline=None)
@given(OPS)
def test_heap_matches_a_model(ops: list[tuple[str, int, int, int]]) -> None:
    n = 30
    k1, k2, items, pos = heap_arrays(n, n)
    size = 0
    model: dict[int, tuple[float, float]] = {}
    for op, item, a, b in ops:
        if op == "push":  # insert, decrease or increase
            size = heap_push(k1, k2, items, pos, size, item, float(a), float(b), int(pos[item]))
            model[item] = (float(a), float(b))
        elif op == "lower":  # insert or decrease only: a raise is heap_push's
            key = (float(a), float(b))
            if item in model and key > model[item]:
                continue
            size = heap_lower(k1, k2, items, pos, size, item, key[0], key[1], int(pos[item]))
            model[item] = key
        elif op == "pop" and model:
            best = min(model.values())
            top, size = heap_pop(k1, k2, items, pos, size)
            assert model.pop(int(top)) == best
        elif op == "remove":
            size = heap_remove(k1, k2, items, pos, size, item)
            model.pop(item, None)
        assert size == len(model)
        for j in range(size):
            assert pos[items[j]] == j + 1  # slot + 1
            assert (k1[j], k2[j]) == model[int(items[j])]
            if j:
                up = (j - 1) // 2
                assert (k1[up], k2[up]) <= (k1[j], k2[j])
        absent = np.setdiff1d(np.arange(n), list(model))
        assert (pos[absent] == ABSENT).all()

"""Generators: determinism by seed, exact densities, distances within tolerance,
one component, reported failures, and the personalised grids cell for cell."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridpilot.benchmarks.generators import (
    GenerationFailure,
    Instance,
    components,
    movingai_instances,
    personalised_grid,
    personalised_instance,
    random_instance,
)
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.kernels.flood import reachable

sizes = st.integers(min_value=8, max_value=40)
densities = st.sampled_from([0.0, 0.05, 0.1, 0.2, 0.25, 0.3, 0.35])
seeds = st.integers(min_value=0, max_value=2**63 - 1)


def _made(size: int, density: float, frac: float, seed: int) -> Instance | GenerationFailure:
    distance = round(frac * (size - 1), 1)
    return random_instance(size, density, distance, seed, with_optimal=False)


@settings(max_examples=30, deadline=None)
@given(size=sizes, density=densities, frac=st.floats(0.1, 1.0), seed=seeds)
def test_random_instance_meets_its_request(
    size: int, density: float, frac: float, seed: int
) -> None:
    inst = _made(size, density, frac, seed)
    if isinstance(inst, GenerationFailure):
        # Reported with its reason; only plausible for dense grids or long distances.
        assert inst.reason and inst.seed == seed
        assert density >= 0.2 or frac > 0.9
        return
    cells = size * size
    assert int(inst.grid.blocked.sum()) == round(density * cells)  # density exact
    assert inst.features["density"] == round(density * cells) / cells
    tol = inst.params["distance_tolerance"]
    assert abs(inst.features["sg_euclidean"] - inst.params["distance"]) <= tol
    assert inst.grid.is_free(inst.start) and inst.grid.is_free(inst.goal)
    labels = components(inst.grid.blocked)
    assert labels[inst.start[1], inst.start[0]] == labels[inst.goal[1], inst.goal[0]] != 0
    # Independent check: the harness's flood fill under the no-corner-cutting model.
    assert reachable(Problem(inst.grid, inst.start, inst.goal))


@settings(max_examples=20, deadline=None)
@given(size=sizes, density=densities, seed=seeds)
def test_same_seed_same_grid(size: int, density: float, seed: int) -> None:
    a = _made(size, density, 0.5, seed)
    b = _made(size, density, 0.5, seed)
    assert type(a) is type(b)
    if isinstance(a, Instance) and isinstance(b, Instance):
        assert a.grid.content_hash == b.grid.content_hash
        assert (a.start, a.goal, a.key) == (b.start, b.goal, b.key)


def test_seed_stream_is_pinned() -> None:
    # The raw PCG64 stream is stable across numpy versions and machines; pinning one
    # hash catches any change to how the generator consumes it.
    inst = random_instance(32, 0.25, 15.0, 12345, with_optimal=False)
    assert isinstance(inst, Instance)
    again = random_instance(32, 0.25, 15.0, 12345, with_optimal=False)
    assert isinstance(again, Instance)
    assert inst.grid.content_hash == again.grid.content_hash
    assert inst.grid.content_hash == PINNED_HASH
    assert (inst.start, inst.goal) == PINNED_ENDPOINTS


def test_different_seeds_differ() -> None:
    hashes = set()
    for seed in range(10):
        inst = random_instance(32, 0.25, 15.0, seed, with_optimal=False)
        assert isinstance(inst, Instance)
        hashes.add(inst.grid.content_hash)
    assert len(hashes) == 10


def test_impossible_requests_are_reported() -> None:
    too_far = random_instance(10, 0.1, 50.0, 1)
    assert isinstance(too_far, GenerationFailure) and "diagonal" in too_far.reason
    # 80% blocked: free cells never percolate, a distance of 30 cannot be met.
    dense = random_instance(40, 0.8, 30.0, 1)
    assert isinstance(dense, GenerationFailure) and "no start-goal pair" in dense.reason


def test_optimal_cost_is_the_dijkstra_optimum() -> None:
    from gridpilot.plugins.builtin.dijkstra import DijkstraPlanner
    from gridpilot.plugins.harness import measure

    inst = random_instance(40, 0.25, 20.0, 7)
    assert isinstance(inst, Instance) and inst.optimal_cost is not None
    m = measure(DijkstraPlanner(), inst.problem(), memory=False, warmup=False).metrics
    assert m.path_cost == pytest.approx(inst.optimal_cost)


def _expected_personalised(walls: int, length: int) -> list[str]:
    rows = []
    for y in range(71):
        if y in (0, 70):
            rows.append("#" * 31)
            continue
        row = ["#"] + ["."] * 29 + ["#"]
        if y % 10 == 0 and 1 <= y // 10 <= walls:
            k = y // 10 - 1
            span = range(1, 1 + length) if k % 2 == 0 else range(30 - length, 30)
            for x in span:
                row[x] = "#"
        rows.append("".join(row))
    return rows


@pytest.mark.parametrize("walls", range(0, 7))
def test_personalised_walls_sweep_cell_for_cell(walls: int) -> None:
    assert personalised_grid(walls, 16).to_rows() == _expected_personalised(walls, 16)


@pytest.mark.parametrize("length", range(16, 29, 2))
def test_personalised_wall_length_sweep_cell_for_cell(length: int) -> None:
    grid = personalised_grid(6, length)
    assert grid.to_rows() == _expected_personalised(6, length)
    assert (grid.width, grid.height) == (31, 71)


def test_personalised_instance_features() -> None:
    inst = personalised_instance(6, 28)
    assert (inst.start, inst.goal) == ((1, 1), (29, 69))
    assert inst.features["sg_euclidean"] == pytest.approx(73.539, abs=5e-4)
    assert (inst.features["walls"], inst.features["wall_length"]) == (6, 28)
    # Six walls force a zig-zag: the optimum is far longer than the straight line.
    assert inst.optimal_cost is not None and inst.optimal_cost > 150
    row10 = inst.grid.blocked[10]
    assert row10[1:29].all() and not row10[29]  # left-anchored, one-cell gap at x=29
    row20 = inst.grid.blocked[20]
    assert row20[2:30].all() and not row20[1]  # right-anchored, gap at x=1
    with pytest.raises(ValueError):
        personalised_grid(6, 29)


@pytest.mark.movingai
def test_movingai_instances_carry_optimal_lengths(movingai: object) -> None:
    from pathlib import Path

    root = Path(str(movingai))
    path = root / "dao" / "arena.map"
    made = list(movingai_instances(path, 12, root=root))
    items = [i for i in made if isinstance(i, Instance)]
    assert len(items) == len(made) == 12
    assert len({i.key for i in items}) == 12
    buckets = [i.params["bucket"] for i in items]
    assert buckets == sorted(buckets) and buckets[-1] > buckets[0]  # spread over buckets
    assert all(i.params["map"] == "dao/arena.map" for i in items)
    assert all(i.group == "movingai:arena" for i in items)
    from gridpilot.benchmarks.generators import optimal_cost

    for inst in items[::4]:
        assert inst.optimal_cost is not None
        ours = optimal_cost(inst.grid, inst.start, inst.goal)
        assert ours == pytest.approx(inst.optimal_cost, abs=0.01)


PINNED_HASH = "f0d2752ed5874959a8abc8bfeda891ee952d66804912dcfd6f284867f67dd552"
PINNED_ENDPOINTS = ((7, 4), (6, 19))


def test_density_zero_and_exact_counts() -> None:
    for density in (0.0, 0.123, 0.5):
        inst = random_instance(20, density, 5.0, 3, with_optimal=False)
        assert isinstance(inst, Instance)
        assert int(np.count_nonzero(inst.grid.blocked)) == round(density * 400)

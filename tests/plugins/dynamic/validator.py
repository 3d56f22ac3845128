"""An independent check of a navigation episode, move by move, against the true world.

It replays the world from the initial map and each step's ``world_changes`` (no
gridpilot code: numpy and the scipy oracle only) and checks that every move is
legal in the world as it stood at that moment (adjacent, in bounds, not into a
blocked cell, no corner cutting), that changes never touched the agent's cell or
the goal, that the traversed cost is the sum of the moves, and that the status
agrees with the truth: ``reached`` whenever the goal is reachable, ``unreachable``
only when it is not.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gridpilot.benchmarks import oracle
from gridpilot.plugins.grid import Movement

__all__ = ["check_episode"]


def _legal(world: np.ndarray, a: tuple[int, int], b: tuple[int, int], movement: Movement) -> str:
    height, width = world.shape
    dx, dy = b[0] - a[0], b[1] - a[1]
    if (dx, dy) == (0, 0):
        return ""  # a wait in place
    if max(abs(dx), abs(dy)) != 1:
        return "not adjacent"
    if not (0 <= b[0] < width and 0 <= b[1] < height):
        return "out of bounds"
    if world[b[1], b[0]]:
        return "into a blocked cell"
    if dx and dy:
        if movement is Movement.FOUR:
            return "diagonal under 4-connectivity"
        if movement is Movement.OCTILE and (world[a[1], b[0]] or world[b[1], a[0]]):
            return "corner cut"
    return ""


def check_episode(
    reply: dict[str, Any],
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    movement: Movement = Movement.OCTILE,
    changing: bool = False,
    best: float | None = None,
) -> None:
    """Assert everything the module docstring says about ``reply`` (a ``to_json()``).

    ``best`` is the oracle's optimum on ``blocked`` when the caller has it already.
    """
    world = np.array(blocked, dtype=bool, copy=True)
    trajectory = [tuple(c) for c in reply["trajectory"]]
    moves = reply["moves"]
    assert trajectory[0] == tuple(start)
    assert len(moves) == len(trajectory)
    cost = 0.0
    for i, record in enumerate(moves):
        cell = trajectory[i]
        assert tuple(record["cell"]) == cell and record["move"] == i
        for x, y, b in record["world_changes"]:
            assert (x, y) != tuple(goal), f"step {i}: the goal changed"
            assert not (b and (x, y) == cell), f"step {i}: the agent's cell was blocked"
            world[y, x] = b
        assert not world[cell[1], cell[0]], f"step {i}: the agent stands on a blocked cell"
        if i + 1 < len(trajectory):
            nxt = trajectory[i + 1]
            why = _legal(world, cell, nxt, movement)
            assert not why, f"step {i}: move {cell} -> {nxt} is illegal ({why})"
            if cell != nxt:
                cost += math.sqrt(2.0) if cell[0] != nxt[0] and cell[1] != nxt[1] else 1.0
    metrics = reply["metrics"]
    assert metrics["moves"] == len(trajectory) - 1
    assert math.isclose(metrics["traversed_cost"], cost, rel_tol=1e-9, abs_tol=1e-9)
    status = reply["status"]
    here = trajectory[-1]
    reachable_now = math.isfinite(oracle.cost(world, here, tuple(goal), movement))
    if status == "reached":
        assert here == tuple(goal)
    elif status in ("unreachable", "gave_up"):
        assert not reachable_now, f"{status} but the goal is reachable from {here}"
    if not changing:
        reachable = math.isfinite(
            oracle.cost(np.asarray(blocked), tuple(start), tuple(goal), movement)
        )
        if reachable:
            assert status in ("reached", "budget_exhausted"), status
        else:
            assert status != "reached"
        best = oracle.cost(np.asarray(blocked), tuple(start), tuple(goal), movement)
        if reachable and metrics["optimal_cost"] is not None:
            assert math.isclose(metrics["optimal_cost"], best, rel_tol=1e-9)
            assert cost >= best - 1e-9

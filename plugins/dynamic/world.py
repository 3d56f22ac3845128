"""The true world, the agent's belief about it, its sensors and the change processes.

The truth is a mutable copy of the map that the change process edits; the belief is
what the agent thinks: in unknown terrain every cell it has not observed counts as
free (the freespace assumption) unless a prior map says otherwise, and an observed
cell holds its true state as of the last observation. Cells the prior calls blocked
but the agent has not seen stay *unverified*: :meth:`Belief.unverified_obstacles`
lists them, so a verdict "unreachable" is only given once they are ruled out.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import CellChange
from gridpilot.plugins.dynamic.spec import ChangeRate, Event, Sensor
from gridpilot.plugins.errors import BadEpisodeError
from gridpilot.plugins.grid import Cell, Grid

__all__ = ["Belief", "EventScript", "RandomToggles", "World", "visible_cells"]


class World:
    """The true map as it stands now (``blocked[y, x]``, mutable)."""

    def __init__(self, grid: Grid) -> None:
        self.blocked: NDArray[np.bool_] = grid.blocked.copy()

    @property
    def width(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def height(self) -> int:
        return int(self.blocked.shape[0])

    def apply(self, changes: Sequence[CellChange]) -> list[CellChange]:
        """Set the cells; returns the changes that altered a cell."""
        done = []
        for change in changes:
            x, y = change.cell
            if bool(self.blocked[y, x]) != change.blocked:
                self.blocked[y, x] = change.blocked
                done.append(change)
        return done

    def grid(self) -> Grid:
        return Grid(self.blocked)


def visible_cells(
    blocked: NDArray[np.bool_], cell: Cell, radius: int, sensor: Sensor
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """``(xs, ys)`` of the cells the sensor sees from ``cell`` (``cell`` included).

    Line of sight: a cell is seen when no blocked cell lies strictly between the
    centres on the straight segment (sampled at every half cell of the longer axis,
    so the 8 neighbours are always seen and a wall hides what is behind it).
    """
    height, width = blocked.shape
    x0, y0 = cell
    x_lo, x_hi = max(0, x0 - radius), min(width - 1, x0 + radius)
    y_lo, y_hi = max(0, y0 - radius), min(height - 1, y0 + radius)
    ys, xs = np.mgrid[y_lo : y_hi + 1, x_lo : x_hi + 1]
    xs, ys = xs.ravel().astype(np.int64), ys.ravel().astype(np.int64)
    if sensor is Sensor.CHEBYSHEV:
        return xs, ys
    dx, dy = xs - x0, ys - y0
    steps = 2 * np.maximum(np.abs(dx), np.abs(dy))
    seen = np.ones(xs.shape[0], dtype=np.bool_)
    longest = int(steps.max()) if steps.size else 0
    for i in range(1, longest):
        inner = i < steps  # strictly between the two centres
        t = np.where(inner, i / np.maximum(steps, 1), 0.0)
        px = np.floor(x0 + 0.5 + t * dx).astype(np.int64)
        py = np.floor(y0 + 0.5 + t * dy).astype(np.int64)
        hit = inner & blocked[py, px] & ~((px == xs) & (py == ys))
        seen &= ~hit
    return xs[seen], ys[seen]


class Belief:
    """What the agent believes: ``blocked[y, x]`` and which cells it has observed."""

    def __init__(self, width: int, height: int, prior: Grid | None = None) -> None:
        if prior is None:
            self.blocked: NDArray[np.bool_] = np.zeros((height, width), dtype=np.bool_)
        else:
            self.blocked = prior.blocked.copy()
        self.known = np.zeros((height, width), dtype=np.bool_)

    @classmethod
    def of_truth(cls, world: World) -> Belief:
        """A belief that knows the whole map (the known-map kinds)."""
        belief = cls(world.width, world.height)
        belief.blocked[:] = world.blocked
        belief.known[:] = True
        return belief

    def observe(self, world: World, cell: Cell, radius: int, sensor: Sensor) -> list[CellChange]:
        """Sense from ``cell``; returns the cells whose believed state changed."""
        xs, ys = visible_cells(world.blocked, cell, radius, sensor)
        truth = world.blocked[ys, xs]
        differ = self.blocked[ys, xs] != truth
        self.known[ys, xs] = True
        self.blocked[ys, xs] = truth
        return [
            CellChange((int(x), int(y)), bool(b))
            for x, y, b in zip(xs[differ], ys[differ], truth[differ], strict=True)
        ]

    def tell(self, changes: Sequence[CellChange]) -> list[CellChange]:
        """Take world changes as told (known-map kinds); returns those that were news."""
        news = []
        for change in changes:
            x, y = change.cell
            if bool(self.blocked[y, x]) != change.blocked:
                self.blocked[y, x] = change.blocked
                news.append(change)
        return news

    def unverified_obstacles(self) -> list[CellChange]:
        """Freeing every prior obstacle not yet observed (the optimistic belief)."""
        ys, xs = np.nonzero(self.blocked & ~self.known)
        return [CellChange((int(x), int(y)), False) for x, y in zip(xs, ys, strict=True)]

    def grid(self) -> Grid:
        return Grid(self.blocked)


class RandomToggles:
    """Every ``rate.every`` moves, ``rate.cells`` cells near the agent's path toggle.

    "Near" is within Chebyshev distance 1 of the cells of the agent's current path
    (or of the agent, when it has none); never the agent's cell or the goal. Seeded.
    """

    def __init__(self, rate: ChangeRate, seed: int, goal: Cell) -> None:
        self._rate = rate
        self._rng = np.random.default_rng(seed)
        self._goal = goal

    def changes(
        self, move: int, world: World, agent: Cell, path: Sequence[Cell]
    ) -> list[CellChange]:
        if move == 0 or move % self._rate.every:
            return []
        near: set[Cell] = set()
        for x, y in list(path) or [agent]:
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    c = (x + dx, y + dy)
                    if 0 <= c[0] < world.width and 0 <= c[1] < world.height:
                        near.add(c)
        near -= {agent, self._goal}
        pool = sorted(near)
        if not pool:
            return []
        picks = self._rng.choice(len(pool), size=min(self._rate.cells, len(pool)), replace=False)
        return [
            CellChange(pool[i], not bool(world.blocked[pool[i][1], pool[i][0]]))
            for i in sorted(int(p) for p in picks)
        ]

    def exhausted(self, move: int) -> bool:
        """Whether the world can no longer change (never, for random toggles)."""
        return False


class EventScript:
    """Scripted events; one that would block the agent's own cell waits till it leaves."""

    def __init__(self, events: Sequence[Event], world: World, goal: Cell) -> None:
        for event in events:
            if not (0 <= event.x < world.width and 0 <= event.y < world.height):
                raise BadEpisodeError(
                    f"event at move {event.move}: cell ({event.x}, {event.y}) is outside "
                    f"the {world.width}x{world.height} map"
                )
            if (event.x, event.y) == goal:
                raise BadEpisodeError(
                    f"event at move {event.move}: cell ({event.x}, {event.y}) is the goal, "
                    "which events may not change"
                )
        self._pending = sorted(events, key=lambda e: e.move)

    def changes(
        self, move: int, world: World, agent: Cell, path: Sequence[Cell]
    ) -> list[CellChange]:
        due = [e for e in self._pending if e.move <= move]
        fire = [e for e in due if not (e.blocked and (e.x, e.y) == agent)]
        self._pending = [e for e in self._pending if e not in fire]
        return [CellChange((e.x, e.y), e.blocked) for e in fire]

    def exhausted(self, move: int) -> bool:
        """No event is left to fire: the world is final."""
        return not self._pending

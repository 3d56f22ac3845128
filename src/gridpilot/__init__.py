"""gridpilot: choose, run and measure heuristic search planners on 2-D grids.

The Python facade, for a script or a notebook::

    import gridpilot

    grid = gridpilot.load_map("arena.map")
    result = gridpilot.plan(grid, (1, 1), (30, 40), priority="solving_time")
    result.planner, result.path, result.metrics["path_cost"], result.to_json()

``plan`` returns the :class:`~gridpilot.selector.planning.PlanReport` that the
service serialises for ``POST /v1/plan``, and raises the same typed errors
(:mod:`gridpilot.plugins.errors`). The parts live in the subpackages:
``gridpilot.plugins`` (the planner contract, grids, the built-in planners),
``gridpilot.selector``, ``gridpilot.benchmarks``, ``gridpilot.service`` and
``gridpilot.migrations``.

This module imports them only when a function is called, so that importing any
subpackage stays as cheap as importing that subpackage.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gridpilot.plugins.grid import Grid
    from gridpilot.plugins.registry import Registry
    from gridpilot.selector.planning import PlanReport

__all__ = ["__version__", "load_map", "plan"]

__version__ = "0.1.0"

_registry: Registry | None = None


def load_map(path: str | Path) -> Grid:
    """A grid from a MovingAI ``.map`` file or a text-rows file (``.`` free, ``#``/``@``
    blocked); :class:`~gridpilot.plugins.errors.GridFormatError` names the bad line."""
    from gridpilot.plugins.formats import load_grid_file

    return load_grid_file(path)


def plan(
    grid: Grid,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    planner: str | None = None,
    priority: str | None = None,
    params: Mapping[str, Any] | None = None,
    movement: str = "8-connected",
    heuristic: str = "octile",
    time_limit_ms: float | None = None,
    max_expansions: int | None = None,
    measure_memory: bool = False,
) -> PlanReport:
    """Plan from ``start`` to ``goal`` (``(x, y)`` cells) with a named ``planner`` or the
    planner the selector picks for ``priority`` (``path_cost``, ``memory`` or
    ``solving_time``). ``movement`` is ``8-connected`` (no corner cutting, the default),
    ``8-connected-corner-cutting`` or ``4-connected``; ``heuristic`` is ``octile`` or
    ``euclidean``. The planner runs once; ``measure_memory`` adds a run of its own
    for ``memory_kb``. Installed plugins are found as the service finds them."""
    from gridpilot.plugins.contract import Budget, Problem
    from gridpilot.plugins.grid import Heuristic, Movement
    from gridpilot.selector.planning import plan_problem

    problem = Problem(
        grid,
        (int(start[0]), int(start[1])),
        (int(goal[0]), int(goal[1])),
        Movement(movement),
        Heuristic(heuristic),
    )
    budget = Budget(time_limit_ms=time_limit_ms, max_expansions=max_expansions)
    return plan_problem(
        _planners(),
        problem,
        planner=planner,
        priority=priority,
        params=params,
        budget=budget,
        memory=measure_memory,
    )


def _planners() -> Registry:
    global _registry
    if _registry is None:
        from gridpilot.plugins.registry import load_registry

        _registry = load_registry()
    return _registry

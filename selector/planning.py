"""A plan from a problem: the selector's pick (or a named planner), one measured run,
and the reply every interface gives (the Python facade, the CLI's ``--json``, HTTP).

The decision is made here, the run is the harness's :func:`plan_once`, and
:class:`PlanReport` is the one shape of the answer, so the three interfaces cannot
drift apart.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.errors import GridpilotError, InputError
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement
from gridpilot.plugins.harness import PlanOutcome, plan_many, plan_once
from gridpilot.plugins.registry import Registry
from gridpilot.selector.calibrated import CalibratedSelector, CalibrationModel
from gridpilot.selector.paper import Decision, PaperSelector, Priority, Selector

__all__ = [
    "SHIPPED",
    "PlanReport",
    "default_selector",
    "plan_batch",
    "plan_problem",
    "selection_json",
    "selector_named",
    "shipped_calibration",
]


#: Name of the shipped calibration, as replies state which selector decided.
SHIPPED = "shipped-default"


@functools.cache
def shipped_calibration() -> CalibrationModel:
    """The calibration that ships with the package (``default_calibration.json``),
    fitted on the paper presets and the MovingAI sample maps; its provenance is in
    the file next to the model."""
    text = resources.files("gridpilot.selector").joinpath("default_calibration.json").read_text()
    return CalibrationModel.from_json(json.loads(text)["model"])


def default_selector() -> Selector:
    """The selector used where no calibration is active: the shipped calibration.

    The paper's Algorithm 1 stays available by name (:func:`selector_named`).
    """
    return CalibratedSelector(shipped_calibration(), SHIPPED)


def selector_named(name: str) -> Selector:
    """``"default"`` (the shipped calibration) or ``"paper"`` (the paper's rule)."""
    if name == "paper":
        return PaperSelector()
    if name == "default":
        return default_selector()
    raise InputError(f"unknown selector {name!r}; choose default or paper")


def selection_json(decision: Decision | None) -> dict[str, Any]:
    """How the planner was chosen, as every reply states it (``None``: named by the caller)."""
    if decision is None:
        return {
            "method": "explicit",
            "selector": None,
            "priority": None,
            "rule": None,
            "features": {},
            "thresholds": {},
            "alternatives": [],
        }
    return {
        "method": "selector",
        "selector": decision.selector,
        "priority": str(decision.priority),
        "rule": decision.rule,
        "features": dict(decision.features),
        "thresholds": dict(decision.thresholds),
        "alternatives": list(decision.alternatives),
    }


@dataclass(frozen=True, slots=True)
class PlanReport:
    """A plan's answer: the planner that ran, how it was chosen, its path and metrics.

    Attributes
    ----------
    planner
        The planner that ran.
    status
        ``found``, ``no_path`` or ``budget_exhausted``.
    path
        ``(k, 2)`` int32 array of ``(x, y)`` cells, start first; empty without a path.
    metrics
        The measured figures (``path_cost``, ``solving_time_ms``, ``memory_kb``, ...).
    decision
        The selector's decision, ``None`` when the caller named the planner.
    measured
        How each figure was obtained (metric name -> method, in words).
    """

    planner: str
    status: Status
    path: NDArray[np.int32]
    metrics: Mapping[str, Any]
    decision: Decision | None = None
    measured: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, planner: str, outcome: PlanOutcome, decision: Decision | None) -> PlanReport:
        return cls(
            planner, outcome.status, outcome.path, outcome.metrics, decision, outcome.measured
        )

    @property
    def path_cost(self) -> float | None:
        cost: float | None = self.metrics.get("path_cost")
        return cost

    def to_json(self, *, path_as_array: bool = False) -> dict[str, Any]:
        """The JSON-ready reply (``status``, ``planner``, ``path``, ``metrics``,
        ``measured``, ``selection``).

        ``path_as_array`` keeps the path a numpy array, for an encoder that writes
        arrays itself (orjson's ``OPT_SERIALIZE_NUMPY``): no per-cell Python objects.
        """
        return {
            "status": str(self.status),
            "planner": self.planner,
            "path": self.path if path_as_array else self.path.tolist(),
            "metrics": dict(self.metrics),
            "measured": dict(self.measured),
            "selection": selection_json(self.decision),
        }


def plan_problem(
    registry: Registry,
    problem: Problem,
    *,
    planner: str | None = None,
    priority: Priority | str | None = None,
    params: Mapping[str, Any] | None = None,
    budget: Budget | None = None,
    selector: Selector | None = None,
    memory: bool = False,
) -> PlanReport:
    """Choose (or take) the planner, run it once and measure it.

    Exactly one of ``planner`` and ``priority`` is given. Input errors
    (:class:`~gridpilot.plugins.errors.InputError` and its subclasses: a blocked
    start, an unknown planner, bad parameters, ...) are raised before any search.
    """
    if (planner is None) == (priority is None):
        raise InputError("give exactly one of planner= (a name) or priority= (for the selector)")
    problem.check()
    decision = None
    if priority is not None:
        decision = (selector or default_selector()).select(problem, Priority(priority))
        planner = decision.planner
    assert planner is not None
    chosen = registry.get(planner)
    parsed = chosen.parse_params(dict(params or {}))
    outcome = plan_once(chosen, problem, parsed, budget or Budget(), memory=memory)
    return PlanReport.of(chosen.name, outcome, decision)


def plan_batch(
    registry: Registry,
    grid: Grid,
    queries: Sequence[tuple[Cell, Cell]],
    *,
    planner: str | None = None,
    priority: Priority | str | None = None,
    params: Mapping[str, Any] | None = None,
    budget: Budget | None = None,
    selector: Selector | None = None,
    movement: Movement = Movement.OCTILE,
    heuristic: Heuristic = Heuristic.OCTILE,
) -> list[PlanReport | GridpilotError]:
    """Many ``(start, goal)`` queries on one grid, in order: a report each, or the typed
    error of a query that cannot be planned (it fails alone). Params are parsed once
    per planner, and each planner's queries run as one batch through the harness's
    :func:`~gridpilot.plugins.harness.plan_many` (the path of the service's batch
    route)."""
    if (planner is None) == (priority is None):
        raise InputError("give exactly one of planner= (a name) or priority= (for the selector)")
    chosen_selector = selector or default_selector()
    out: list[PlanReport | GridpilotError | None] = [None] * len(queries)
    groups: dict[str, list[tuple[int, Problem, Decision | None]]] = {}
    for i, (start, goal) in enumerate(queries):
        problem = Problem(grid, start, goal, movement, heuristic)
        try:
            problem.check()
            decision = None
            name = planner
            if priority is not None:
                decision = chosen_selector.select(problem, Priority(priority))
                name = decision.planner
            assert name is not None
        except GridpilotError as exc:
            out[i] = exc
            continue
        groups.setdefault(name, []).append((i, problem, decision))
    for name, members in groups.items():
        try:
            chosen = registry.get(name)
            parsed = chosen.parse_params(dict(params or {}))
        except GridpilotError as exc:
            for i, _, _ in members:
                out[i] = exc
            continue
        outcomes = plan_many(chosen, [m[1] for m in members], parsed, budget or Budget())
        for (i, _, decision), outcome in zip(members, outcomes, strict=True):
            out[i] = (
                outcome
                if isinstance(outcome, GridpilotError)
                else PlanReport.of(name, outcome, decision)
            )
    return [r for r in out if r is not None]

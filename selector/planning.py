"""A plan from a problem: the selector's pick (or a named planner), one measured run,
and the reply every interface gives (the Python facade, the CLI's ``--json``, HTTP).

The decision is made here, the run is the harness's :func:`plan_once`, and
:class:`PlanReport` is the one shape of the answer, so the three interfaces cannot
drift apart.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.errors import InputError
from gridpilot.plugins.harness import PlanOutcome, plan_once
from gridpilot.plugins.registry import Registry
from gridpilot.selector.paper import Decision, PaperSelector, Priority, Selector

__all__ = ["PlanReport", "default_selector", "plan_problem", "selection_json"]


def default_selector() -> Selector:
    """The selector used where no calibration is active."""
    return PaperSelector()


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

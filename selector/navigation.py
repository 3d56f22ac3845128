"""A navigation episode from a request: the dynamic selector's pick (or a named
planner), one episode, and the reply every interface gives (CLI ``--json``, HTTP).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.dynamic import EpisodeResult, EpisodeSpec, run_episode
from gridpilot.plugins.errors import InputError
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.registry import Registry
from gridpilot.selector.dynamic import DEFAULT_DYNAMIC_RULE, DynamicDecision, DynamicRule
from gridpilot.selector.planning import selection_json

__all__ = ["NavigationReport", "navigate_problem"]


@dataclass(frozen=True, slots=True)
class NavigationReport:
    """An episode and how its planner was chosen; :meth:`to_json` is the navigation reply."""

    episode: EpisodeResult
    decision: DynamicDecision | None

    def to_json(self) -> dict[str, Any]:
        reply = self.episode.to_json()
        selection = selection_json(None) if self.decision is None else self.decision.to_json()
        return {
            "status": reply["status"],
            "planner": reply["planner"],
            "selection": selection,
            **{k: v for k, v in reply.items() if k not in ("status", "planner")},
        }


def navigate_problem(
    registry: Registry,
    problem: Problem,
    spec: EpisodeSpec,
    *,
    planner: str | None = None,
    priority: str | None = None,
    params: Mapping[str, Any] | None = None,
    prior: Grid | None = None,
    budget: Budget | None = None,
    memory: bool = False,
    rule: DynamicRule | None = None,
) -> NavigationReport:
    """Choose (or take) the planner and run one episode on ``problem`` (the truth).

    Exactly one of ``planner`` and ``priority`` (``reaction_time``,
    ``total_planning_time`` or ``path_cost``) is given; input errors are raised before
    the episode starts.
    """
    if (planner is None) == (priority is None):
        raise InputError("give exactly one of planner= (a name) or priority= (for the selector)")
    problem.check()
    decision = None
    if priority is not None:
        decision = (rule or DEFAULT_DYNAMIC_RULE).select(problem, priority)
        planner = decision.planner
    assert planner is not None
    chosen = registry.get(planner)
    parsed = chosen.parse_params(dict(params or {}))
    episode = run_episode(
        chosen, problem, spec, params=parsed, prior=prior, budget=budget or Budget(), memory=memory
    )
    return NavigationReport(episode, decision)

"""ARA*: Anytime Repairing A* (Likhachev, Gordon, Thrun 2003)."""

from __future__ import annotations

from typing import ClassVar, Self

import pydantic

from gridpilot.plugins.capabilities import Capabilities, Execution, ParamRole, role
from gridpilot.plugins.contract import Budget, Family, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.kernels.arastar import MAX_PASSES, plan_arastar

__all__ = ["MAX_PASSES", "ARAStarParams", "ARAStarPlanner"]


class ARAStarParams(PlannerParams):
    """ARA*'s epsilon schedule; the initial epsilon plays the weight role."""

    initial_epsilon: float = pydantic.Field(
        2.5,
        ge=1.0,
        le=1000.0,
        description="weight of the first pass (the paper's 2.5)",
        json_schema_extra=role(ParamRole.WEIGHT),
    )
    epsilon_decrement: float = pydantic.Field(
        0.5, gt=0.0, le=1000.0, description="epsilon falls by this much between passes"
    )
    final_epsilon: float = pydantic.Field(
        1.0,
        ge=1.0,
        le=1000.0,
        description="weight of the last pass; 1.0 ends optimal",
        json_schema_extra=role(ParamRole.FINAL_EPSILON),
    )

    @pydantic.model_validator(mode="after")
    def _final_not_above_initial(self) -> Self:
        if self.final_epsilon > self.initial_epsilon:
            raise ValueError("final_epsilon must not exceed initial_epsilon")
        # A schedule that cannot reach final_epsilon in MAX_PASSES steps (or whose
        # step is lost to rounding: 1000 - 1e-300 == 1000) would repeat one pass
        # until the deadline, piling up identical solutions.
        span = self.initial_epsilon - self.final_epsilon
        if span > 0 and (
            self.initial_epsilon - self.epsilon_decrement >= self.initial_epsilon
            or span / self.epsilon_decrement > MAX_PASSES - 1
        ):
            raise ValueError(
                f"epsilon_decrement {self.epsilon_decrement:g} takes more than "
                f"{MAX_PASSES} passes from {self.initial_epsilon:g} to "
                f"{self.final_epsilon:g}; use a decrement of at least "
                f"{span / (MAX_PASSES - 1):.3g}"
            )
        return self


class ARAStarPlanner(Planner[ARAStarParams]):
    """ARA*: a series of weighted-A* passes with falling epsilon that reuse each other.

    Each pass (ImprovePath) expands a state at most once; states whose g improves
    after their expansion wait in INCONS for the next pass. Every pass's path is
    reported as a :class:`~gridpilot.plugins.contract.Solution`; the search stops after the
    pass at ``final_epsilon``, when the proven bound reaches ``final_epsilon``, or
    when the budget ends (then the best path so far is returned, status ``found``;
    ``budget_exhausted`` only if no pass completed).

    ``extras['bound']`` is the proven suboptimality bound of the returned path,
    ``min(epsilon, g(goal) / min over OPEN ∪ INCONS of (g + h))`` (at least 1),
    ``extras['epsilon']`` the epsilon of its pass and ``extras['passes']`` the
    number of completed passes.

    Parameters
    ----------
    initial_epsilon
        Weight of the first pass (the paper's 2.5).
    epsilon_decrement
        Epsilon falls by this much between passes, never below ``final_epsilon``.
    final_epsilon
        Weight of the last pass; 1.0 makes the last solution optimal.
    """

    name: ClassVar[str] = "arastar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.ANYTIME
    description: ClassVar[str] = (
        "ARA*: anytime weighted A* with falling epsilon, reusing work between passes"
    )
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)

    Params = ARAStarParams

    def plan(self, problem: Problem, params: ARAStarParams, budget: Budget) -> PlanResult:
        return plan_arastar(
            self,
            problem,
            budget,
            initial_epsilon=params.initial_epsilon,
            epsilon_decrement=params.epsilon_decrement,
            final_epsilon=params.final_epsilon,
        )

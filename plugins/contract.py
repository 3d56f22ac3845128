"""The planner contract: what a planner receives, what it returns, what it must be.

A planner is a :class:`Planner` subclass registered under the entry-point group
``gridpilot.planners`` with its :attr:`Planner.name` as the entry-point name.
"""

from __future__ import annotations

import functools
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, ClassVar, Generic, Protocol

import numpy as np
import pydantic
from numpy.typing import NDArray
from typing_extensions import TypeVar

from gridpilot.plugins.capabilities import Capabilities, by_field
from gridpilot.plugins.errors import (
    BadParametersError,
    BlockedEndpointError,
    BudgetExceededError,
    GridpilotError,
    OutOfBoundsError,
    UnsupportedChangeError,
)
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement

__all__ = [
    "ENTRY_POINT_GROUP",
    "Budget",
    "Capabilities",
    "CellChange",
    "Family",
    "PlanResult",
    "Planner",
    "PlannerParams",
    "PlannerSession",
    "Problem",
    "Solution",
    "Status",
    "Timed",
]

ENTRY_POINT_GROUP = "gridpilot.planners"
EMPTY_PATH: NDArray[np.int64] = np.zeros((0, 2), dtype=np.int64)
EMPTY_PATH.flags.writeable = False


class Family(StrEnum):
    """What a planner guarantees; the conformance suite checks each family's promise."""

    OPTIMAL = "optimal"  #: cost equals the optimum
    BOUNDED_SUBOPTIMAL = "bounded-suboptimal"  #: cost <= bound * optimum
    UNBOUNDED = "unbounded"  #: legal paths, no cost guarantee (greedy best-first)
    ANYTIME = "anytime"  #: improving solutions, each within its epsilon
    REAL_TIME = "real-time"  #: bounded lookahead per move; path is the trajectory
    INCREMENTAL = "incremental"  #: optimal, and replans by reusing search state


class Status(StrEnum):
    """How a plan ended."""

    FOUND = "found"
    NO_PATH = "no_path"  #: the start's whole reachable region holds no goal
    BUDGET_EXHAUSTED = "budget_exhausted"  #: time or expansion limit ran out first


@dataclass(frozen=True, slots=True)
class Problem:
    """A query: reach ``goal`` from ``start`` on ``grid`` under ``movement``."""

    grid: Grid
    start: Cell
    goal: Cell
    movement: Movement = Movement.OCTILE
    heuristic: Heuristic = Heuristic.OCTILE
    #: Set by the first :meth:`check` that passes: a problem and its grid are immutable,
    #: so the service, the harness and the planner may each call it, and it runs once.
    _checked: bool = field(init=False, repr=False, compare=False, default=False)

    def check(self) -> None:
        """Raise :class:`OutOfBoundsError` or :class:`BlockedEndpointError` if unusable."""
        if self._checked:
            return
        grid = self.grid
        width, height = grid.width, grid.height
        for which, (x, y) in (("start", self.start), ("goal", self.goal)):
            if not (0 <= x < width and 0 <= y < height):
                raise OutOfBoundsError(which, (x, y), width, height)
            if grid.blocked[y, x]:
                raise BlockedEndpointError(which, (x, y), nearest=grid.nearest_free((x, y)))
        object.__setattr__(self, "_checked", True)


@dataclass(frozen=True, slots=True)
class Budget:
    """Limits on one ``plan()`` call; ``None`` means unlimited.

    ``cancelled`` is polled between slices of work; returning ``True`` stops the
    planner, which then reports :attr:`Status.BUDGET_EXHAUSTED`.
    """

    time_limit_ms: float | None = None
    max_expansions: int | None = None
    cancelled: Callable[[], bool] | None = None

    def deadline_ns(self) -> int | None:
        """Absolute ``perf_counter_ns`` deadline, counted from now."""
        if self.time_limit_ms is None:
            return None
        return time.perf_counter_ns() + int(self.time_limit_ms * 1e6)


@dataclass(frozen=True, slots=True)
class Solution:
    """One solution of an anytime planner."""

    epsilon: float
    cost: float
    elapsed_ms: float
    expansions: int


@dataclass(frozen=True, slots=True)
class PlanResult:
    """What a planner returns. The harness re-checks the path and recomputes its cost.

    ``path`` is a ``(k, 2)`` int array of ``(x, y)`` cells from start to goal; empty
    unless ``status`` is ``FOUND`` (a real-time planner that ran out of budget may
    return the trajectory executed so far). ``extras`` holds family-specific figures
    (e.g. ``bound`` for ARA*, ``max_iteration_ms`` for real-time planners).
    """

    status: Status
    path: NDArray[np.int64] = field(default_factory=lambda: EMPTY_PATH)
    expansions: int = 0
    generated: int = 0
    touched: int = 0
    peak_open: int = 0
    lookahead_iterations: int = 0
    replans: int = 0
    solutions: tuple[Solution, ...] = ()
    extras: Mapping[str, float] = field(default_factory=dict)
    #: Bytes of the working arrays this call used, by the planner's own accounting
    #: (exact for a compiled kernel's numpy arrays); ``None``: it keeps no account,
    #: and the harness measures memory with tracemalloc in a run of its own.
    memory_bytes: int | None = None


@dataclass(frozen=True, slots=True)
class Timed:
    """One answer of :meth:`Planner.plan_many`: the result and the wall time behind it."""

    result: PlanResult
    elapsed_ms: float
    clock: str = "the one plan() call that produced this path"  #: what was timed, in words


@dataclass(frozen=True, slots=True)
class CellChange:
    """Set ``cell`` to blocked (``True``) or free (``False``)."""

    cell: Cell
    blocked: bool


class PlannerSession(Protocol):
    """Search state kept between replans by an incremental planner."""

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = Budget(),
    ) -> PlanResult:
        """Apply cell changes (and a moved start, if supported), replan, reuse state."""
        ...

    @property
    def problem(self) -> Problem:
        """The problem as it stands after the changes applied so far."""
        ...


class PlannerParams(pydantic.BaseModel):
    """Base of every ``Params`` model: frozen, unknown keys rejected."""

    model_config = pydantic.ConfigDict(frozen=True, extra="forbid")


@functools.cache
def _defaults(model: type[PlannerParams]) -> Any:
    # A frozen Params model's defaults, made once: one instance serves every request
    # that gives no parameters.
    return model()


#: A planner's Params model; unparameterized ``Planner`` means ``Planner[Any]``.
P = TypeVar("P", bound=PlannerParams, default=Any)


class Planner(ABC, Generic[P]):
    """Base of every planner, generic in its Params model: ``Planner[MyParams]``.

    Subclasses set the class attributes (``Params = MyParams`` among them) and
    implement :meth:`plan`, whose ``params`` then type-checks as ``MyParams``. One
    instance serves concurrent calls: search state lives in the call (or in a
    session).
    """

    name: ClassVar[str]  #: short lower-case id, equal to the entry-point name
    version: ClassVar[str] = "0"
    family: ClassVar[Family]
    description: ClassVar[str] = ""
    #: What it can do (movements, heuristics, sessions, execution), see
    #: :mod:`gridpilot.plugins.capabilities`; the default claims no sessions and asks
    #: for a worker process.
    capabilities: ClassVar[Capabilities] = Capabilities()
    #: The parameter model; a ClassVar cannot hold a type variable, so the default
    #: (no parameters) is assigned below the class.
    Params: type[P]

    def parse_params(self, raw: Mapping[str, Any] | None = None) -> P:
        """Validate raw parameters, raising :class:`BadParametersError` with field errors.

        A key is a field name or a role the model declares (``weight`` reaches ARA*'s
        ``initial_epsilon``, see :func:`~gridpilot.plugins.capabilities.by_field`).
        """
        try:
            if not raw and self.Params.model_config.get("frozen"):
                defaults: P = _defaults(self.Params)
                return defaults
            return self.Params.model_validate(by_field(self.Params, raw or {}))
        except pydantic.ValidationError as exc:
            errors = exc.errors(include_url=False, include_context=False, include_input=False)
            raise BadParametersError(self.name, [dict(e) for e in errors]) from None

    def check_problem(self, problem: Problem) -> None:
        """The input checks ``plan()`` owes before any search: declared capabilities, endpoints."""
        self.capabilities.check(self.name, problem.movement, problem.heuristic)
        problem.check()

    @abstractmethod
    def plan(self, problem: Problem, params: P, budget: Budget) -> PlanResult:
        """Solve ``problem``; must call :meth:`check_problem` before any search."""

    def plan_many(
        self, problems: Sequence[Problem], params: P, budget: Budget, deadline_ns: int | None
    ) -> list[Timed | GridpilotError]:
        """Solve each problem with a ``budget`` of its own, in order, all by ``deadline_ns``
        (absolute ``perf_counter_ns``; ``None``: no bound). A query's typed error takes
        its place; one the deadline stops or never reaches is a ``BudgetExceededError``.
        This default times one :meth:`plan` call per query; a planner with a compiled
        batch path overrides it.
        """
        out: list[Timed | GridpilotError] = []
        for problem in problems:
            mine = budget
            if deadline_ns is not None:
                left_ms = (deadline_ns - time.perf_counter_ns()) / 1e6
                if left_ms <= 0:
                    out.append(BudgetExceededError(LATE))
                    continue
                if budget.time_limit_ms is None or left_ms < budget.time_limit_ms:
                    mine = Budget(left_ms, budget.max_expansions, budget.cancelled)
            t0 = time.perf_counter_ns()
            try:
                result = self.plan(problem, params, mine)
            except GridpilotError as exc:
                out.append(exc)
                continue
            t1 = time.perf_counter_ns()
            cut = mine is not budget and deadline_ns is not None and t1 >= deadline_ns
            if cut and isinstance(result, PlanResult) and result.status is Status.BUDGET_EXHAUSTED:
                out.append(BudgetExceededError(LATE))  # stopped by the batch's bound
            else:
                out.append(Timed(result, (t1 - t0) / 1e6))
        return out

    def open_session(self, problem: Problem, params: P) -> PlannerSession:
        """Start a session; planners whose ``capabilities.session`` is not ``none`` do."""
        raise UnsupportedChangeError(
            self.name, "it opens no sessions (capabilities.session is 'none')"
        )


Planner.Params = PlannerParams  # type: ignore[misc]  # the no-parameter default

#: The error of a batch query that its batch's deadline stopped or never reached.
LATE = (
    "the batch's overall time limit passed before this query finished; send fewer "
    "queries per request or a larger time limit"
)

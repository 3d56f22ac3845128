"""Running a planner for the suite: options, a guarded ``plan()`` call, validated costs.

Everything the checks know about a planner comes from its declarations
(``family``, ``capabilities``, the roles on its ``Params``); :class:`SuiteOptions`
only says which family checks run and how hard the suite tries.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NoReturn

from gridpilot.plugins.capabilities import ParamRole, SessionKind, param_roles
from gridpilot.plugins.conformance.cases import Case, solvable_cases
from gridpilot.plugins.contract import Budget, Family, Planner, PlanResult, Problem
from gridpilot.plugins.grid import Heuristic, Movement
from gridpilot.plugins.harness import validate_path

__all__ = [
    "TOLERANCE",
    "SuiteOptions",
    "Tripwire",
    "call",
    "close",
    "declared_heuristics",
    "declared_movements",
    "fail",
    "options_for",
    "params",
    "role_value",
    "solve_all",
    "validated_cost",
]

TOLERANCE = 1e-9


@dataclass(frozen=True)
class SuiteOptions:
    """Which family checks run and how the suite runs them.

    Derived from the planner's declarations by :func:`options_for`; every field can
    be overridden there (or through ``parametrize_with_checks``).

    Parameters
    ----------
    family
        The family whose guarantee is checked.
    optimal, bounded, anytime, real_time, sessions
        Which guarantee checks run: from ``family``, and ``sessions`` from
        ``capabilities.session``; an override can only switch one off for a test.
    params
        Raw parameters (through ``parse_params``) for every run.
    random_cases
        Seeded random grids per movement model, on top of the hand-made ones.
    seed
        Seed of the random grids.
    call_timeout_s
        A single ``plan`` call that takes longer fails its check.
    time_slack_ms
        Allowance over a tiny ``time_limit_ms`` before a planner is "not prompt".
    """

    family: Family
    optimal: bool = False
    bounded: bool = False
    anytime: bool = False
    real_time: bool = False
    sessions: bool = False
    params: Mapping[str, Any] = field(default_factory=dict)
    random_cases: int = 16
    seed: int = 1968
    call_timeout_s: float = 60.0
    time_slack_ms: float = 200.0


_FAMILY_FLAGS: dict[Family, dict[str, bool]] = {
    Family.OPTIMAL: {"optimal": True},
    Family.INCREMENTAL: {"optimal": True},
    Family.BOUNDED_SUBOPTIMAL: {"bounded": True},
    Family.UNBOUNDED: {},
    Family.ANYTIME: {"anytime": True},
    Family.REAL_TIME: {"real_time": True},
}


def options_for(planner: Planner | type[Planner], **overrides: Any) -> SuiteOptions:
    """Suite options from ``planner``'s declarations, then ``overrides`` on top."""
    family = Family(overrides.pop("family", planner.family))
    flags: dict[str, Any] = dict(_FAMILY_FLAGS[family])
    flags["sessions"] = planner.capabilities.session is not SessionKind.NONE
    return dataclasses.replace(SuiteOptions(family=family, **flags), **overrides)


def fail(message: str) -> NoReturn:
    raise AssertionError(message)


def params(planner: Planner, opts: SuiteOptions, **extra: Any) -> Any:
    """The planner's validated parameters: the suite's options, then ``extra``."""
    return planner.parse_params({**opts.params, **extra})


def role_value(planner: Planner, values: Any, kind: ParamRole) -> float | None:
    """The value of the field that declares role ``kind`` (``None`` if none does)."""
    name = param_roles(planner.Params).get(kind)
    return None if name is None else float(getattr(values, name))


def declared_movements(planner: Planner) -> tuple[Movement, ...]:
    """The declared movement models, in :class:`Movement` order."""
    return tuple(m for m in Movement if m in planner.capabilities.movements)


def declared_heuristics(planner: Planner) -> tuple[Heuristic, ...]:
    """The declared heuristics, in :class:`Heuristic` order."""
    return tuple(h for h in Heuristic if h in planner.capabilities.heuristics)


def call(
    planner: Planner, problem: Problem, values: Any, budget: Budget, opts: SuiteOptions, what: str
) -> PlanResult:
    """``plan()`` in a daemon thread, so a planner that never returns fails instead of hanging."""
    box: list[Any] = []

    def run() -> None:
        try:
            box.append(planner.plan(problem, values, budget))
        except BaseException as exc:  # re-raised in the caller's thread
            box.append(exc)

    thread = threading.Thread(target=run, daemon=True, name=f"conformance-{planner.name}")
    thread.start()
    thread.join(opts.call_timeout_s)
    if thread.is_alive():
        fail(f"{what}: plan() did not return within {opts.call_timeout_s:g} s")
    outcome: object = box[0]
    if isinstance(outcome, BaseException):
        raise outcome
    if not isinstance(outcome, PlanResult):
        raise AssertionError(f"{what}: plan() returned {type(outcome).__name__}, not a PlanResult")
    return outcome


def validated_cost(case: Case, result: PlanResult, planner: Planner) -> float:
    """Validated cost; AssertionError naming the case when the path is illegal."""
    try:
        return validate_path(case.problem, result, planner=planner.name)
    except Exception as exc:
        raise AssertionError(f"{case.name}: {exc}") from exc


def close(a: float, b: float) -> bool:
    return abs(a - b) <= TOLERANCE * max(1.0, abs(b))


def solve_all(
    planner: Planner, opts: SuiteOptions, values: Any | None = None
) -> list[tuple[Case, PlanResult]]:
    """Every solvable case under every declared movement model, answered."""
    values = params(planner, opts) if values is None else values
    cases = solvable_cases(
        declared_movements(planner) or (Movement.OCTILE,),
        declared_heuristics(planner) or (Heuristic.OCTILE,),
        random_cases=opts.random_cases,
        seed=opts.seed,
    )
    return [(c, call(planner, c.problem, values, Budget(), opts, c.name)) for c in cases]


class Tripwire:
    """A ``Budget.cancelled`` that records whether a search polled it."""

    def __init__(self) -> None:
        self.polled = False

    def __call__(self) -> bool:
        self.polled = True
        return False

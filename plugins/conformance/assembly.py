"""Which checks a planner gets, read from its declarations, and the pytest entry.

Every planner gets the common checks and the declaration checks; its family adds
the guarantee check, a session kind other than ``none`` adds the session check,
and its execution mode picks ``execution_thread`` or ``execution_process``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import pytest

from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.conformance import common, declarations, families
from gridpilot.plugins.conformance.runner import SuiteOptions, options_for
from gridpilot.plugins.contract import Planner

__all__ = ["Check", "check_names", "checks_for", "parametrize_with_checks"]

CheckFunction = Callable[[Planner, SuiteOptions], None]

_COMMON: tuple[tuple[str, CheckFunction], ...] = (
    ("metadata", common.check_metadata),
    ("params_defaults", common.check_params_defaults),
    ("params_rejected", common.check_params_rejected),
    ("declared_movements", declarations.check_declared_movements),
    ("declared_heuristics", declarations.check_declared_heuristics),
    ("declared_sessions", declarations.check_declared_sessions),
    ("declared_param_roles", declarations.check_declared_param_roles),
    ("result_types", common.check_result_types),
    ("legal_paths", common.check_legal_paths),
    ("endpoints", common.check_endpoints),
    ("start_is_goal", common.check_start_is_goal),
    ("no_path_walled_off", common.check_no_path_walled_off),
    ("no_path_closed_room", common.check_no_path_closed_room),
    ("out_of_bounds_endpoints", common.check_out_of_bounds_endpoints),
    ("blocked_endpoints", common.check_blocked_endpoints),
    ("budget_max_expansions", common.check_budget_max_expansions),
    ("budget_time_limit", common.check_budget_time_limit),
    ("concurrent_calls", common.check_concurrent_calls),
)
_EXECUTION: dict[Execution, tuple[str, CheckFunction]] = {
    Execution.THREAD: ("execution_thread", declarations.check_execution_thread),
    Execution.PROCESS: ("execution_process", declarations.check_execution_process),
}
_FAMILY: tuple[tuple[str, str, CheckFunction], ...] = (
    ("optimal", "optimal_cost", families.check_optimal_cost),
    ("bounded", "bounded_cost", families.check_bounded_cost),
    ("anytime", "anytime_solutions", families.check_anytime_solutions),
    ("real_time", "real_time_trajectory", families.check_real_time_trajectory),
    ("sessions", "incremental_sessions", families.check_incremental_sessions),
)


@dataclass(frozen=True)
class Check:
    """One named conformance check, bound to its suite options; call it with a planner."""

    name: str
    options: SuiteOptions
    function: CheckFunction = field(repr=False)

    def __call__(self, planner: Planner) -> None:
        self.function(planner, self.options)


def checks_for(planner: Planner | type[Planner], **overrides: Any) -> list[Check]:
    """The checks that apply to ``planner`` (see :class:`SuiteOptions` for ``overrides``)."""
    opts = options_for(planner, **overrides)
    checks = [Check(name, opts, fn) for name, fn in _COMMON]
    name, fn = _EXECUTION[planner.capabilities.execution]
    checks.append(Check(name, opts, fn))
    checks += [Check(name, opts, fn) for flag, name, fn in _FAMILY if getattr(opts, flag)]
    return checks


def check_names(planner: Planner | type[Planner], **overrides: Any) -> list[str]:
    """Names of the checks :func:`checks_for` would run."""
    return [c.name for c in checks_for(planner, **overrides)]


def parametrize_with_checks(
    planners: Sequence[Planner | type[Planner]], **overrides: Any
) -> pytest.MarkDecorator:
    """A ``pytest.mark.parametrize`` over ``(planner, check)`` for every planner and check.

    Parameters
    ----------
    planners
        Planner instances or classes (a class is instantiated once).
    **overrides
        :class:`SuiteOptions` fields, e.g. ``params=``, ``random_cases=``.

    Test ids read ``<planner name>-<check name>``.
    """
    cases = []
    for entry in planners:
        planner = entry() if isinstance(entry, type) else entry
        for check in checks_for(planner, **overrides):
            cases.append(pytest.param(planner, check, id=f"{planner.name}-{check.name}"))
    return pytest.mark.parametrize(("planner", "check"), cases)

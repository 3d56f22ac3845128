"""The planner conformance suite: any planner checked against the contract with pytest.

A plugin author runs it in a few lines::

    from gridpilot.plugins.conformance import parametrize_with_checks
    from my_plugin import MyPlanner

    @parametrize_with_checks([MyPlanner])
    def test_conformance(planner, check):
        check(planner)

Each check is a separately reported test, ``test_conformance[<name>-<check>]``; the
decorator also works on a test class. Which checks run is read from the planner's
declarations (``family``, ``capabilities``, the roles on ``Params``), never probed:
see :mod:`~gridpilot.plugins.conformance.assembly`, and ``docs/plugins.md`` for the
list. pytest is imported only here and nothing in ``plugins`` imports this package,
so pytest is no runtime dependency of gridpilot.

Modules: :mod:`.reference` (an independent Dijkstra), :mod:`.cases` (the grids),
:mod:`.runner` (options and guarded calls), :mod:`.common` (checks for every
planner), :mod:`.declarations` (a planner does what it declares),
:mod:`.families` (each family's guarantee), :mod:`.assembly` (the entry).
"""

from __future__ import annotations

from gridpilot.plugins.conformance.assembly import (
    Check,
    check_names,
    checks_for,
    parametrize_with_checks,
)
from gridpilot.plugins.conformance.cases import Case
from gridpilot.plugins.conformance.reference import reference_cost
from gridpilot.plugins.conformance.runner import SuiteOptions, options_for

__all__ = [
    "Case",
    "Check",
    "SuiteOptions",
    "check_names",
    "checks_for",
    "options_for",
    "parametrize_with_checks",
    "reference_cost",
]

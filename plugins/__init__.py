"""gridpilot's planner layer: the grid model, the planner contract, the registry,
the measuring harness, the conformance suite and the built-in planners.

Nothing here knows HTTP, SQL or the selector.
"""

from gridpilot.plugins.contract import (
    ENTRY_POINT_GROUP,
    Budget,
    CellChange,
    Family,
    Planner,
    PlannerSession,
    PlanResult,
    Problem,
    Solution,
    Status,
)
from gridpilot.plugins.errors import (
    BadParametersError,
    BlockedEndpointError,
    BudgetExceededError,
    EndpointError,
    GridFormatError,
    GridpilotError,
    GridTooLargeError,
    InputError,
    OutOfBoundsError,
    PlannerFault,
    PluginLoadError,
    UnknownPlannerError,
)
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement

__all__ = [
    "ENTRY_POINT_GROUP",
    "BadParametersError",
    "BlockedEndpointError",
    "Budget",
    "BudgetExceededError",
    "Cell",
    "CellChange",
    "EndpointError",
    "Family",
    "Grid",
    "GridFormatError",
    "GridTooLargeError",
    "GridpilotError",
    "Heuristic",
    "InputError",
    "Movement",
    "OutOfBoundsError",
    "PlanResult",
    "Planner",
    "PlannerFault",
    "PlannerSession",
    "PluginLoadError",
    "Problem",
    "Solution",
    "Status",
    "UnknownPlannerError",
]

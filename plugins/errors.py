"""Every failure gridpilot can report, one class per failure mode.

::

    GridpilotError
    ├── InputError                  the caller asked for something malformed
    │   ├── GridFormatError         a grid or scenario text does not parse (line, column)
    │   ├── GridTooLargeError       more cells than the configured limit
    │   ├── EndpointError           start or goal unusable
    │   │   ├── OutOfBoundsError    outside the grid
    │   │   ├── BlockedEndpointError  on a blocked cell
    │   │   └── EndpointChangeError  a session's cell change would block or free the start or goal
    │   ├── UnsupportedChangeError  a session cannot apply this kind of change (LPA*: moved start)
    │   ├── PatchOutOfBoundsError   a map patch does not fit inside the map
    │   ├── BadEpisodeError         a navigation episode's settings or events file are unusable
    │   ├── BadParametersError      planner parameters fail their model
    │   ├── UnsupportedMovementError  the planner does not handle this movement model
    │   └── UnknownPlannerError     no installed planner has that name
    ├── PluginLoadError             a plugin failed to import or breaks the contract
    ├── PlannerFault                a planner returned something illegal
    └── BudgetExceededError         work overran its budget and was stopped from outside

"No path exists" is not an error: it is ``Status.NO_PATH`` with its metrics.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = [
    "BadEpisodeError",
    "BadParametersError",
    "BlockedEndpointError",
    "BudgetExceededError",
    "EndpointChangeError",
    "EndpointError",
    "GridFormatError",
    "GridTooLargeError",
    "GridpilotError",
    "InputError",
    "OutOfBoundsError",
    "PatchOutOfBoundsError",
    "PlannerFault",
    "PluginLoadError",
    "UnknownPlannerError",
    "UnsupportedChangeError",
    "UnsupportedMovementError",
]


class GridpilotError(Exception):
    """Base of every error gridpilot raises on purpose."""


class InputError(GridpilotError):
    """The request is malformed; the message says what to change."""


class GridFormatError(InputError):
    """A grid, map or scenario text does not parse.

    ``line`` and ``column`` are 1-based positions in the source text, when known.
    """

    def __init__(self, message: str, *, line: int | None = None, column: int | None = None):
        where = ""
        if line is not None:
            where = f"line {line}" + (f", column {column}" if column is not None else "")
            message = f"{where}: {message}"
        super().__init__(message)
        self.line = line
        self.column = column


class GridTooLargeError(InputError):
    """The grid has more cells than the configured limit."""

    def __init__(self, cells: int, limit: int):
        super().__init__(
            f"grid has {cells} cells, over the limit of {limit}; "
            "send a smaller grid or raise the max-cells setting"
        )
        self.cells = cells
        self.limit = limit


class EndpointError(InputError):
    """The start or the goal cannot be used."""

    def __init__(self, message: str, *, which: str, cell: tuple[int, int]):
        super().__init__(message)
        self.which = which
        self.cell = cell


class OutOfBoundsError(EndpointError):
    """Start or goal lies outside the grid."""

    def __init__(self, which: str, cell: tuple[int, int], width: int, height: int):
        super().__init__(
            f"{which} {cell} is outside the {width}x{height} grid; "
            f"x must be in 0..{width - 1} and y in 0..{height - 1}",
            which=which,
            cell=cell,
        )


class BlockedEndpointError(EndpointError):
    """Start or goal lies on a blocked cell."""

    def __init__(self, which: str, cell: tuple[int, int]):
        super().__init__(
            f"{which} {cell} is on a blocked cell; choose a free cell", which=which, cell=cell
        )


class EndpointChangeError(EndpointError):
    """A session's cell change falls on the current start or goal."""

    def __init__(self, which: str, cell: tuple[int, int]):
        super().__init__(
            f"cell change at {cell} falls on the {which}; an incremental session never "
            f"blocks or frees its own {which}: move it first or open a new session",
            which=which,
            cell=cell,
        )


class UnsupportedChangeError(InputError):
    """A session was asked for a change its planner does not support."""

    def __init__(self, planner: str, message: str):
        super().__init__(f"planner {planner!r}: {message}")
        self.planner = planner


class PatchOutOfBoundsError(InputError):
    """A map patch reaches outside the map it is pasted on."""

    def __init__(self, corner: tuple[int, int], size: tuple[int, int], width: int, height: int):
        w, h = size
        super().__init__(
            f"a {w}x{h} patch at {corner} does not fit the {width}x{height} map; its top-left "
            f"corner must be in 0..{width - w} x 0..{height - h}"
        )
        self.corner = corner
        self.size = size


class BadEpisodeError(InputError):
    """A navigation episode cannot run as asked (events file, change on the goal, ...)."""


class BadParametersError(InputError):
    """Planner parameters fail validation; ``errors`` holds pydantic's field errors."""

    def __init__(self, planner: str, errors: Sequence[dict[str, Any]]):
        details = "; ".join(
            f"{'.'.join(str(p) for p in e.get('loc', ())) or '(params)'}: {e.get('msg', '')}"
            for e in errors
        )
        super().__init__(f"bad parameters for planner {planner!r}: {details}")
        self.planner = planner
        self.errors = list(errors)


class UnsupportedMovementError(InputError):
    """The planner does not handle the problem's movement model; ``supported`` lists its own."""

    def __init__(self, planner: str, movement: str, supported: Sequence[str]):
        super().__init__(
            f"planner {planner!r} does not support movement {movement!r}; "
            f"it supports: {', '.join(supported)}"
        )
        self.planner = planner
        self.movement = movement
        self.supported = list(supported)


class UnknownPlannerError(InputError):
    """No installed planner has this name; ``installed`` lists those that exist."""

    def __init__(self, name: str, installed: Sequence[str]):
        super().__init__(
            f"unknown planner {name!r}; installed planners: {', '.join(sorted(installed))}"
        )
        self.name = name
        self.installed = sorted(installed)


class PluginLoadError(GridpilotError):
    """A plugin could not be loaded (import failure, bad object, name clash)."""


class PlannerFault(GridpilotError):
    """A planner broke the contract, e.g. returned an illegal path."""

    def __init__(self, planner: str, message: str):
        super().__init__(f"planner {planner!r} is faulty: {message}")
        self.planner = planner


class BudgetExceededError(GridpilotError):
    """Work overran its budget and had to be stopped from outside."""

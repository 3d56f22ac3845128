"""What a planner declares it can do, read by the host and checked by the conformance
suite: never guessed from the class's methods or its parameter names.

Each planner class sets :attr:`Planner.capabilities` once; parameter roles are named
on the fields of its ``Params`` model (``pydantic.Field(json_schema_extra=role(...))``),
so benchmarks and the selector find "the lookahead" or "the initial epsilon" of any
planner without a table of other modules' names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import pydantic

from gridpilot.plugins.errors import UnsupportedHeuristicError, UnsupportedMovementError
from gridpilot.plugins.grid import Heuristic, Movement

__all__ = [
    "Capabilities",
    "Execution",
    "ParamRole",
    "SessionKind",
    "by_field",
    "param_roles",
    "role",
]


class SessionKind(StrEnum):
    """Whether a planner opens sessions that keep search state between replans."""

    NONE = "none"  #: one-shot only
    FIXED_START = "fixed-start"  #: cells may change; the start may not move (LPA*)
    MOVING_START = "moving-start"  #: cells may change and the start may move (D* Lite)


class Execution(StrEnum):
    """Where the service may run ``plan()``."""

    #: In a thread of the service process: ``plan()`` releases the GIL for its long
    #: work (compiled kernels with ``nogil``) and polls its budget between slices.
    THREAD = "thread"
    #: In a worker process that can be killed: ``plan()`` may hold the GIL for long
    #: (pure-Python code), the safe choice for a plugin that does not know.
    PROCESS = "process"


class ParamRole(StrEnum):
    """What a parameter means to the host, whatever the planner calls it."""

    #: Most expansions of one lookahead; required of real-time planners.
    LOOKAHEAD = "lookahead"
    #: Heuristic inflation: a bounded-suboptimal planner's bound (required of it),
    #: or an anytime planner's first-pass weight (ARA*'s initial epsilon).
    WEIGHT = "weight"
    #: Weight at which an anytime planner stops (1.0: its last solution is optimal).
    FINAL_EPSILON = "final_epsilon"


_ROLE_KEY = "gridpilot_role"


def role(kind: ParamRole) -> dict[str, Any]:
    """``json_schema_extra`` naming a ``Params`` field's role."""
    return {_ROLE_KEY: str(kind)}


def param_roles(params: type[pydantic.BaseModel]) -> dict[ParamRole, str]:
    """Role -> field name, as declared on the ``Params`` model's fields.

    Raises
    ------
    ValueError
        A field names an unknown role, or two fields claim the same role.
    """
    roles: dict[ParamRole, str] = {}
    for name, info in params.model_fields.items():
        extra = info.json_schema_extra
        if not (isinstance(extra, dict) and _ROLE_KEY in extra):
            continue
        try:
            kind = ParamRole(str(extra[_ROLE_KEY]))
        except ValueError:
            known = ", ".join(str(r) for r in ParamRole)
            raise ValueError(
                f"field {name!r} names unknown role {extra[_ROLE_KEY]!r} ({known})"
            ) from None
        if kind in roles:
            raise ValueError(f"fields {roles[kind]!r} and {name!r} both claim role {str(kind)!r}")
        roles[kind] = name
    return roles


def by_field(params: type[pydantic.BaseModel], raw: Mapping[str, Any]) -> dict[str, Any]:
    """``raw`` with declared role names (``weight``, ``lookahead``, ...) turned into the
    names of the fields that play them; a field's own name always wins."""
    fields = params.model_fields
    roles = {str(r): f for r, f in param_roles(params).items()}
    return {k if k in fields else roles.get(k, k): v for k, v in raw.items()}


@dataclass(frozen=True, slots=True)
class Capabilities:
    """A planner's declared capabilities.

    Attributes
    ----------
    movements
        Movement models ``plan()`` handles; any other raises
        :class:`~gridpilot.plugins.errors.UnsupportedMovementError` before any search
        (:meth:`check` does it).
    heuristics
        Heuristics it handles; any other raises
        :class:`~gridpilot.plugins.errors.UnsupportedHeuristicError`, likewise.
    session
        Whether and how it opens sessions (``open_session``).
    execution
        Where the service may run it.
    """

    movements: frozenset[Movement] = frozenset(Movement)
    heuristics: frozenset[Heuristic] = frozenset(Heuristic)
    session: SessionKind = SessionKind.NONE
    execution: Execution = Execution.PROCESS

    def check(self, planner: str, movement: Movement, heuristic: Heuristic) -> None:
        """Raise the typed error for a movement model or heuristic not declared here."""
        if movement not in self.movements:
            supported = sorted(str(m) for m in self.movements)
            raise UnsupportedMovementError(planner, str(movement), supported)
        if heuristic not in self.heuristics:
            supported = sorted(str(h) for h in self.heuristics)
            raise UnsupportedHeuristicError(planner, str(heuristic), supported)

    def to_json(self) -> dict[str, Any]:
        """The declaration as JSON (``gridpilot planners --json``, ``GET /v1/planners``)."""
        return {
            "movements": sorted(str(m) for m in self.movements),
            "heuristics": sorted(str(h) for h in self.heuristics),
            "session": str(self.session),
            "execution": str(self.execution),
        }

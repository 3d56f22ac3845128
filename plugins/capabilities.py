"""What a planner declares it can do, read by the host and checked by the conformance
suite: never guessed from the class's methods or its parameter names.

Each planner class sets :attr:`Planner.capabilities` once; parameter roles are named
on the fields of its ``Params`` model (``pydantic.Field(json_schema_extra=role(...))``),
so benchmarks and the selector find "the lookahead" or "the initial epsilon" of any
planner without a table of other modules' names.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import pydantic

from gridpilot.plugins.grid import Heuristic, Movement

__all__ = ["Capabilities", "Execution", "ParamRole", "SessionKind", "param_roles", "role"]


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

    LOOKAHEAD = "lookahead"  #: expansions per lookahead (real-time search)
    INITIAL_EPSILON = "initial_epsilon"  #: weight of an anytime planner's first pass
    FINAL_EPSILON = "final_epsilon"  #: weight at which an anytime planner stops
    WEIGHT = "weight"  #: heuristic inflation of a bounded-suboptimal planner (its bound)


_ROLE_KEY = "gridpilot_role"


def role(kind: ParamRole) -> dict[str, Any]:
    """``json_schema_extra`` naming a ``Params`` field's role."""
    return {_ROLE_KEY: str(kind)}


def param_roles(params: type[pydantic.BaseModel]) -> dict[ParamRole, str]:
    """Role -> field name, as declared on the ``Params`` model's fields."""
    roles: dict[ParamRole, str] = {}
    for name, info in params.model_fields.items():
        extra = info.json_schema_extra
        if isinstance(extra, dict) and _ROLE_KEY in extra:
            roles[ParamRole(str(extra[_ROLE_KEY]))] = name
    return roles


@dataclass(frozen=True, slots=True)
class Capabilities:
    """A planner's declared capabilities.

    Attributes
    ----------
    movements
        Movement models ``plan()`` handles; any other raises
        :class:`~gridpilot.plugins.errors.UnsupportedMovementError` before any search.
    heuristics
        Heuristics it handles, likewise.
    session
        Whether and how it opens sessions (``open_session``).
    execution
        Where the service may run it.
    """

    movements: frozenset[Movement] = frozenset(Movement)
    heuristics: frozenset[Heuristic] = frozenset(Heuristic)
    session: SessionKind = SessionKind.NONE
    execution: Execution = Execution.PROCESS

    def to_json(self) -> dict[str, Any]:
        return {
            "movements": sorted(str(m) for m in self.movements),
            "heuristics": sorted(str(h) for h in self.heuristics),
            "session": str(self.session),
            "execution": str(self.execution),
        }

"""What an episode is: its kind, sensor, change process and limits (the navigation
request's ``episode`` object), and the scripted-events file format.

An events file holds one event a line, ``MOVE X Y blocked|free`` (or ``1``/``0``),
``#`` starting a comment; the event happens just before the agent senses at step
``MOVE`` (the agent's position after ``MOVE`` moves).
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path

import pydantic

from gridpilot.plugins.errors import BadEpisodeError

__all__ = ["ChangeRate", "EpisodeKind", "EpisodeSpec", "Event", "Sensor", "parse_events"]


class EpisodeKind(StrEnum):
    """The three kinds of episode."""

    UNKNOWN = "unknown"  #: the agent discovers the map with its sensor (freespace assumption)
    CHANGES = "changes"  #: the agent knows the map; cells near its path toggle, seeded
    EVENTS = "events"  #: the agent knows the map; scripted events change it


class Sensor(StrEnum):
    """Which cells the agent observes from where it stands."""

    CHEBYSHEV = "chebyshev"  #: every cell within Chebyshev distance ``sensor_radius``
    LINE_OF_SIGHT = "line_of_sight"  #: those of them whose line of sight is unblocked


class _Model(pydantic.BaseModel):
    model_config = pydantic.ConfigDict(frozen=True, extra="forbid")


class ChangeRate(_Model):
    """Every ``every`` moves, ``cells`` cells near the agent's path toggle."""

    cells: int = pydantic.Field(5, ge=1, le=10_000, description="cells toggled each time")
    every: int = pydantic.Field(5, ge=1, le=1_000_000, description="moves between changes")


class Event(_Model):
    """A scripted change: cell ``(x, y)`` becomes ``blocked`` just before step ``move``."""

    move: int = pydantic.Field(ge=0, description="the step just before which it happens")
    x: int = pydantic.Field(ge=0, description="column of the cell")
    y: int = pydantic.Field(ge=0, description="row of the cell")
    blocked: bool = pydantic.Field(description="true: the cell becomes blocked; false: free")


class EpisodeSpec(_Model):
    """One episode's settings, as the ``episode`` object of a navigation request.

    Attributes
    ----------
    kind
        :class:`EpisodeKind`.
    sensor_radius, sensor
        What the agent observes at each step (unknown terrain); in the known-map
        kinds every world change is told to the agent as it happens.
    changes
        The change rate of a ``changes`` episode.
    events
        The scripted events of an ``events`` episode.
    seed
        Seeds the change process.
    max_moves
        Moves after which the episode ends ``budget_exhausted``.
    replan_every_move
        One-shot planners plan from scratch at every move instead of only when an
        observation invalidates their path.
    wait_moves
        In a changing world, moves the agent waits in place for the goal to become
        reachable again before it gives up.
    """

    kind: EpisodeKind = pydantic.Field(EpisodeKind.UNKNOWN, description="the kind of episode")
    sensor_radius: int = pydantic.Field(3, ge=1, le=1000, description="sensor range in cells")
    sensor: Sensor = pydantic.Field(Sensor.CHEBYSHEV, description="which cells it observes")
    changes: ChangeRate = pydantic.Field(ChangeRate(), description="a changes episode's rate")
    events: tuple[Event, ...] = pydantic.Field((), description="an events episode's events")
    seed: int = pydantic.Field(0, description="seeds the change process")
    max_moves: int = pydantic.Field(
        10_000, ge=1, le=10_000_000, description="moves after which it ends budget_exhausted"
    )
    replan_every_move: bool = pydantic.Field(
        False, description="one-shot planners plan from scratch at every move"
    )
    wait_moves: int = pydantic.Field(
        0, ge=0, le=1_000_000, description="moves to wait for a blocked goal before giving up"
    )


_BLOCKED = {"blocked": True, "1": True, "true": True, "free": False, "0": False, "false": False}


def parse_events(text: str, *, source: str | Path = "events") -> tuple[Event, ...]:
    """Parse an events file (see the module docstring); raises :class:`BadEpisodeError`."""
    events = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        try:
            if len(parts) != 4 or parts[3].lower() not in _BLOCKED:
                raise ValueError
            move, x, y = (int(p) for p in parts[:3])
            events.append(Event(move=move, x=x, y=y, blocked=_BLOCKED[parts[3].lower()]))
        except (ValueError, pydantic.ValidationError):
            raise BadEpisodeError(
                f"{source}, line {number}: expected 'MOVE X Y blocked|free' with "
                f"non-negative integers, got {raw.strip()!r}"
            ) from None
    return tuple(sorted(events, key=lambda e: e.move))
